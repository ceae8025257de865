//! quick-xml events into a small element tree that keeps where each element and
//! attribute starts, so that a reader can point at the text a wrong value came from.

use std::fmt;

use quick_xml::events::attributes::{AttrError, Attribute as RawAttribute};
use quick_xml::events::{BytesStart, Event};
use quick_xml::name::ResolveResult;
use quick_xml::{NsReader, Reader, XmlVersion};

use super::line_column;

/// One element: its name, attributes and child elements. Character data inside an
/// element is not kept: neither FMI nor SSP carries values there.
#[derive(Clone, Debug, PartialEq)]
pub struct Element {
    /// The namespace URI of the name, when read with [`parse_namespaced`].
    pub namespace: Option<String>,
    /// The local name when read with [`parse_namespaced`], else the name as written
    /// (`ssd:System`).
    pub name: String,
    pub attributes: Vec<Attribute>,
    pub children: Vec<Element>,
    /// Byte offset of the `<` that opens the element.
    pub pos: usize,
}

/// One attribute, its value unescaped and normalized as XML 1.0 requires.
#[derive(Clone, Debug, PartialEq)]
pub struct Attribute {
    /// The namespace URI of a prefixed name, when read with [`parse_namespaced`].
    pub namespace: Option<String>,
    /// Named like [`Element::name`].
    pub name: String,
    pub value: String,
    /// Byte offset of the attribute's name.
    pub pos: usize,
}

impl Element {
    /// The attribute with this name.
    pub fn attribute(&self, name: &str) -> Option<&Attribute> {
        self.attributes.iter().find(|a| a.name == name)
    }

    /// The value of the attribute with this name.
    pub fn attr(&self, name: &str) -> Option<&str> {
        self.attribute(name).map(|a| a.value.as_str())
    }

    /// The byte offset of the attribute with this name, or of the element without it:
    /// where a message about the attribute points.
    pub fn attr_pos(&self, name: &str) -> usize {
        self.attribute(name).map_or(self.pos, |a| a.pos)
    }

    /// The child elements with this name, in document order.
    pub fn children_named<'a>(&'a self, name: &'a str) -> impl Iterator<Item = &'a Element> {
        self.children.iter().filter(move |c| c.name == name)
    }

    /// Whether this element is `name` of namespace `namespace`.
    pub fn is(&self, namespace: &str, name: &str) -> bool {
        self.namespace.as_deref() == Some(namespace) && self.name == name
    }

    /// The child elements that are `name` of namespace `namespace`, in document order.
    pub fn children_in<'a>(
        &'a self,
        namespace: &'a str,
        name: &'a str,
    ) -> impl Iterator<Item = &'a Element> {
        self.children.iter().filter(move |c| c.is(namespace, name))
    }

    /// The first child element that is `name` of namespace `namespace`.
    pub fn child_in(&self, namespace: &str, name: &str) -> Option<&Element> {
        self.children.iter().find(|c| c.is(namespace, name))
    }
}

/// Why a text is not a well-formed XML document, and where.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Error {
    /// Byte offset in the text.
    pub pos: usize,
    /// 1-based, as [`line_column`] gives them.
    pub line: usize,
    pub column: usize,
    pub kind: ErrorKind,
}

/// What is wrong; its `Display` is the message without the position.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum ErrorKind {
    /// quick-xml's message: a tag, comment or reference that is not well-formed.
    Syntax(String),
    /// An attribute without `=`, quotes or value, or given twice.
    MalformedAttribute {
        element: String,
        message: String,
    },
    /// An attribute value that cannot be unescaped.
    AttributeValue {
        element: String,
        attribute: String,
        message: String,
    },
    /// A name's prefix is bound to no namespace ([`parse_namespaced`] only).
    UndeclaredPrefix(String),
    /// A second top-level element.
    ElementAfterRoot(String),
    /// Non-whitespace text before or after the root element.
    TextOutsideRoot,
    /// The text ends inside this element, opened at this line and column.
    Unclosed {
        element: String,
        line: usize,
        column: usize,
    },
    NoRoot,
}

impl fmt::Display for ErrorKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Syntax(message) => f.write_str(message),
            Self::MalformedAttribute { element, message } => {
                write!(f, "in element <{element}>: {message}")
            }
            Self::AttributeValue {
                element,
                attribute,
                message,
            } => write!(f, "attribute \"{attribute}\" of <{element}>: {message}"),
            Self::UndeclaredPrefix(prefix) => {
                write!(f, "namespace prefix '{prefix}' is not declared")
            }
            Self::ElementAfterRoot(element) => {
                write!(f, "element <{element}> after the end of the root element")
            }
            Self::TextOutsideRoot => f.write_str("text outside the root element"),
            Self::Unclosed {
                element,
                line,
                column,
            } => write!(
                f,
                "unexpected end of input: element <{element}> opened at line {line}, column {column} is not closed"
            ),
            Self::NoRoot => f.write_str("no root element"),
        }
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "line {}, column {}: {}",
            self.line, self.column, self.kind
        )
    }
}

impl std::error::Error for Error {}

/// Reads a whole document into its root element, names as written, namespaces not
/// resolved (`xmlns` attributes are kept like any other).
pub fn parse(src: &str) -> Result<Element, Error> {
    Parser {
        src,
        reader: Events::Plain(Reader::from_str(src)),
    }
    .root()
}

/// [`parse`] with namespaces resolved: names are local names with their namespace
/// URI, `xmlns` attributes are dropped, and an undeclared prefix is an error.
pub fn parse_namespaced(src: &str) -> Result<Element, Error> {
    Parser {
        src,
        reader: Events::Namespaced(NsReader::from_str(src)),
    }
    .root()
}

/// A plain reader stays apart from the namespace-aware one: the latter also refuses
/// namespace declarations XML without namespaces allows.
enum Events<'i> {
    Plain(Reader<&'i [u8]>),
    Namespaced(NsReader<&'i [u8]>),
}

struct Parser<'i> {
    src: &'i str,
    reader: Events<'i>,
}

fn to_usize(pos: u64) -> usize {
    usize::try_from(pos).unwrap_or(usize::MAX)
}

/// The namespace URI of a resolved name; an undeclared prefix is the error.
fn namespace(ns: ResolveResult<'_>) -> Result<Option<String>, ErrorKind> {
    match ns {
        ResolveResult::Bound(n) => Ok(Some(n.as_ref().to_owned())),
        ResolveResult::Unbound => Ok(None),
        ResolveResult::Unknown(prefix) => Err(ErrorKind::UndeclaredPrefix(prefix)),
    }
}

/// Byte offsets of the attributes of the tag at `tag_pos`, in order. quick-xml has
/// already checked the syntax, so each attribute is `ws* key ws* = ws* quote ... quote`.
fn attr_positions(src: &str, tag_pos: usize, name: &str, count: usize) -> Vec<usize> {
    let bytes = src.as_bytes();
    let mut cursor = tag_pos + 1 + name.len();
    let mut out = Vec::with_capacity(count);
    let skip_ws = |mut i: usize| {
        while bytes.get(i).is_some_and(u8::is_ascii_whitespace) {
            i += 1;
        }
        i
    };
    for _ in 0..count {
        cursor = skip_ws(cursor);
        out.push(cursor);
        while bytes
            .get(cursor)
            .is_some_and(|&b| b != b'=' && !b.is_ascii_whitespace())
        {
            cursor += 1;
        }
        cursor = skip_ws(cursor);
        cursor = skip_ws(cursor + 1);
        let quote = bytes.get(cursor).copied();
        cursor += 1;
        while bytes.get(cursor).is_some_and(|&b| Some(b) != quote) {
            cursor += 1;
        }
        cursor += 1;
    }
    out
}

impl<'i> Parser<'i> {
    fn error(&self, pos: usize, kind: ErrorKind) -> Error {
        let (line, column) = line_column(self.src, pos);
        Error {
            pos,
            line,
            column,
            kind,
        }
    }

    fn position(&self) -> usize {
        to_usize(match &self.reader {
            Events::Plain(r) => r.buffer_position(),
            Events::Namespaced(r) => r.buffer_position(),
        })
    }

    /// The next event, and the namespace of the element it opens.
    fn next(&mut self) -> Result<(Event<'i>, Option<String>), Error> {
        let pos = self.position();
        let (read, error_position) = match &mut self.reader {
            Events::Plain(r) => (r.read_event().map(|e| (e, Ok(None))), r.error_position()),
            Events::Namespaced(r) => {
                let read = r.read_resolved_event().map(|(ns, e)| (e, namespace(ns)));
                (read, r.error_position())
            }
        };
        match read {
            Ok((event, Ok(ns))) => Ok((event, ns)),
            Ok((_, Err(kind))) => Err(self.error(pos, kind)),
            Err(e) => Err(self.error(to_usize(error_position), ErrorKind::Syntax(e.to_string()))),
        }
    }

    /// The namespace and name an attribute key is known by; `None` for a namespace
    /// declaration, which [`parse_namespaced`] does not keep.
    fn attribute_name(
        &self,
        attr: &RawAttribute<'_>,
    ) -> Result<Option<(Option<String>, String)>, ErrorKind> {
        match &self.reader {
            Events::Plain(_) => Ok(Some((None, attr.key.as_ref().to_owned()))),
            Events::Namespaced(_) if attr.key.as_namespace_binding().is_some() => Ok(None),
            Events::Namespaced(r) => {
                let (ns, local) = r.resolver().resolve_attribute(attr.key);
                Ok(Some((namespace(ns)?, local.as_ref().to_owned())))
            }
        }
    }

    fn element(
        &self,
        start: &BytesStart<'_>,
        namespace: Option<String>,
        pos: usize,
    ) -> Result<Element, Error> {
        let written = start.name().as_ref().to_owned();
        let mut attributes: Vec<Attribute> = Vec::new();
        for (index, attr) in start.attributes().enumerate() {
            let attr = attr.map_err(|e| {
                // Attribute error offsets are relative to the byte after '<'.
                let rel = match &e {
                    AttrError::ExpectedEq(r)
                    | AttrError::ExpectedValue(r)
                    | AttrError::UnquotedValue(r)
                    | AttrError::ExpectedQuote(r, _)
                    | AttrError::Duplicated(r, _) => *r,
                };
                self.error(
                    pos + 1 + rel,
                    ErrorKind::MalformedAttribute {
                        element: written.clone(),
                        message: e.to_string(),
                    },
                )
            })?;
            let attr_pos = || {
                attr_positions(self.src, pos, &written, index + 1)
                    .last()
                    .copied()
                    .unwrap_or(pos)
            };
            let Some((namespace, name)) = self
                .attribute_name(&attr)
                .map_err(|kind| self.error(attr_pos(), kind))?
            else {
                continue;
            };
            match attr.normalized_value(XmlVersion::Implicit1_0) {
                Ok(value) => attributes.push(Attribute {
                    namespace,
                    name,
                    value: value.into_owned(),
                    // Filled in below, for all attributes in one pass.
                    pos: index,
                }),
                Err(e) => {
                    return Err(self.error(
                        attr_pos(),
                        ErrorKind::AttributeValue {
                            element: written.clone(),
                            attribute: attr.key.as_ref().to_owned(),
                            message: e.to_string(),
                        },
                    ));
                }
            }
        }
        let count = attributes.last().map_or(0, |a| a.pos + 1);
        let positions = attr_positions(self.src, pos, &written, count);
        for a in &mut attributes {
            a.pos = positions.get(a.pos).copied().unwrap_or(pos);
        }
        let name = match &self.reader {
            Events::Plain(_) => written,
            Events::Namespaced(_) => start.local_name().as_ref().to_owned(),
        };
        Ok(Element {
            namespace,
            name,
            attributes,
            children: Vec::new(),
            pos,
        })
    }

    /// The root element; anything but whitespace, comments and processing
    /// instructions around it is an error.
    fn root(mut self) -> Result<Element, Error> {
        let mut stack: Vec<Element> = Vec::new();
        let mut root: Option<Element> = None;
        loop {
            let pos = self.position();
            let (event, namespace) = self.next()?;
            match event {
                Event::Start(start) | Event::Empty(start) if root.is_some() && stack.is_empty() => {
                    return Err(self.error(
                        pos,
                        ErrorKind::ElementAfterRoot(start.name().as_ref().to_owned()),
                    ));
                }
                Event::Start(start) => stack.push(self.element(&start, namespace, pos)?),
                Event::Empty(start) => {
                    let element = self.element(&start, namespace, pos)?;
                    match stack.last_mut() {
                        Some(parent) => parent.children.push(element),
                        None => root = Some(element),
                    }
                }
                Event::End(_) => {
                    // quick-xml has already checked that the end tag matches.
                    if let Some(element) = stack.pop() {
                        match stack.last_mut() {
                            Some(parent) => parent.children.push(element),
                            None => root = Some(element),
                        }
                    }
                }
                Event::Text(text)
                    if stack.is_empty() && !text.xml10_content().trim().is_empty() =>
                {
                    let rest = self.src.get(pos..).unwrap_or_default();
                    let lead = rest.len() - rest.trim_start().len();
                    return Err(self.error(pos + lead, ErrorKind::TextOutsideRoot));
                }
                Event::CData(_) | Event::GeneralRef(_) if stack.is_empty() => {
                    return Err(self.error(pos, ErrorKind::TextOutsideRoot));
                }
                Event::Eof => {
                    if let Some(open) = stack.last() {
                        let (line, column) = line_column(self.src, open.pos);
                        let element = match &self.reader {
                            Events::Plain(_) => open.name.clone(),
                            Events::Namespaced(_) => written_name(self.src, open.pos),
                        };
                        return Err(self.error(
                            self.src.len(),
                            ErrorKind::Unclosed {
                                element,
                                line,
                                column,
                            },
                        ));
                    }
                    return root.ok_or_else(|| self.error(self.src.len(), ErrorKind::NoRoot));
                }
                _ => {}
            }
        }
    }
}

/// The name of the tag at `pos` as written, prefix included.
fn written_name(src: &str, pos: usize) -> String {
    src.get(pos + 1..)
        .unwrap_or_default()
        .split(|c: char| c.is_whitespace() || c == '>' || c == '/')
        .next()
        .unwrap_or_default()
        .to_owned()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn message(result: Result<Element, Error>) -> (usize, usize, String) {
        match result {
            Ok(e) => panic!("parsed: {e:?}"),
            Err(e) => (e.line, e.column, e.kind.to_string()),
        }
    }

    #[test]
    fn tree_with_positions() {
        let src = "<?xml version=\"1.0\"?>\n<root a=\"1\"  b = 'x &amp; y'>\n  <c/>\n  <d e=\"2\"><c/></d>\n</root>\n";
        let root = parse(src).unwrap();
        assert_eq!(root.name, "root");
        assert_eq!(root.namespace, None);
        assert_eq!(line_column(src, root.pos), (2, 1));
        assert_eq!(root.attr("a"), Some("1"));
        assert_eq!(root.attr("b"), Some("x & y"));
        assert_eq!(line_column(src, root.attr_pos("a")), (2, 7));
        assert_eq!(line_column(src, root.attr_pos("b")), (2, 14));
        assert_eq!(root.attr_pos("missing"), root.pos);
        assert_eq!(
            root.children
                .iter()
                .map(|c| c.name.as_str())
                .collect::<Vec<_>>(),
            ["c", "d"]
        );
        assert_eq!(root.children_named("c").count(), 1);
        let d = &root.children[1];
        assert_eq!(line_column(src, d.pos), (4, 3));
        assert_eq!(line_column(src, d.attr_pos("e")), (4, 6));
        assert_eq!(d.children_named("c").count(), 1);
    }

    #[test]
    fn attribute_values_are_normalized() {
        let root = parse("<r a=\"x\ty\r\nz\" b=\"&#x20AC;&lt;\"/>").unwrap();
        assert_eq!(root.attr("a"), Some("x y z"));
        assert_eq!(root.attr("b"), Some("€<"));
    }

    #[test]
    fn positions_count_characters_after_multibyte_text() {
        let src = "<r>\n  <!-- ünïcödé -->\u{3bb}<x é=\"1\" ü=\"2\"/></r>";
        let x = &parse(src).unwrap().children[0];
        assert_eq!(line_column(src, x.pos), (2, 20));
        assert_eq!(line_column(src, x.attr_pos("é")), (2, 23));
        assert_eq!(line_column(src, x.attr_pos("ü")), (2, 29));
    }

    #[test]
    fn crlf_line_ends() {
        let src = "<r>\r\n  <x a=\"1\"/>\r\n</r>\r\n";
        let x = &parse(src).unwrap().children[0];
        assert_eq!(line_column(src, x.pos), (2, 3));
        assert_eq!(line_column(src, x.attr_pos("a")), (2, 6));
    }

    #[test]
    fn plain_names_are_as_written() {
        let src = "<ssd:S xmlns:ssd=\"urn:s\" ssd:v=\"1\"><ssd:C/></ssd:S>";
        let root = parse(src).unwrap();
        assert_eq!(root.name, "ssd:S");
        assert_eq!(root.namespace, None);
        assert_eq!(root.attr("xmlns:ssd"), Some("urn:s"));
        assert_eq!(root.attr("ssd:v"), Some("1"));
        assert_eq!(root.children[0].name, "ssd:C");
    }

    #[test]
    fn namespaces_are_resolved() {
        let src = "<ssd:S xmlns:ssd=\"urn:s\" xmlns=\"urn:d\" xmlns:h=\"urn:h\" version=\"1.0\" h:x=\"2\">\n <ssd:C/><D/><h:E/>\n</ssd:S>";
        let root = parse_namespaced(src).unwrap();
        assert!(root.is("urn:s", "S"));
        assert_eq!(root.name, "S");
        // Namespace declarations are not attributes; unprefixed attributes have no
        // namespace, even under a default namespace.
        let names: Vec<_> = root
            .attributes
            .iter()
            .map(|a| (a.namespace.as_deref(), a.name.as_str()))
            .collect();
        assert_eq!(names, [(None, "version"), (Some("urn:h"), "x")]);
        assert_eq!(line_column(src, root.attr_pos("version")), (1, 56));
        assert_eq!(line_column(src, root.attr_pos("x")), (1, 70));
        assert!(root.child_in("urn:s", "C").is_some());
        assert!(root.child_in("urn:d", "D").is_some());
        assert_eq!(root.children_in("urn:h", "E").count(), 1);
        assert!(root.child_in("urn:s", "D").is_none());
        assert_eq!(line_column(src, root.children[1].pos), (2, 10));
    }

    #[test]
    fn an_undeclared_prefix_is_an_error_only_with_namespaces() {
        let src = "<r>\n  <q:x/>\n</r>";
        assert!(parse(src).is_ok());
        assert_eq!(
            message(parse_namespaced(src)),
            (2, 3, "namespace prefix 'q' is not declared".to_owned())
        );
        let src = "<r>\n  <x q:a=\"1\"/>\n</r>";
        assert_eq!(
            message(parse_namespaced(src)),
            (2, 6, "namespace prefix 'q' is not declared".to_owned())
        );
    }

    #[test]
    fn malformed_documents_are_located() {
        assert_eq!(message(parse("")), (1, 1, "no root element".to_owned()));
        assert_eq!(
            message(parse("<a>\n  <b>\n</a>")).2,
            message(parse_namespaced("<a>\n  <b>\n</a>")).2
        );
        assert_eq!(
            message(parse("<a>\n <b x=\"1\">\n")),
            (
                3,
                1,
                "unexpected end of input: element <b> opened at line 2, column 2 is not closed"
                    .to_owned()
            )
        );
        assert_eq!(
            message(parse_namespaced("<a xmlns:p=\"urn:p\">\n <p:b x=\"1\">\n")).2,
            "unexpected end of input: element <p:b> opened at line 2, column 2 is not closed"
        );
        assert_eq!(
            message(parse("<a/>\n<b/>")),
            (
                2,
                1,
                "element <b> after the end of the root element".to_owned()
            )
        );
        assert_eq!(
            message(parse("<a/>\n  junk")),
            (2, 3, "text outside the root element".to_owned())
        );
        assert_eq!(
            message(parse("<a/>&amp;")),
            (1, 5, "text outside the root element".to_owned())
        );
        let (line, column, text) = message(parse("<a x=\"1\" x=\"2\"/>"));
        assert_eq!((line, column), (1, 10));
        assert!(text.starts_with("in element <a>: "), "{text}");
        assert_eq!(message(parse("<a>\n <b x=\"&bogus;\"/></a>")).0, 2);
    }
}

//! The XML and text helpers the SSP and scenario readers use: a tree of elements
//! with namespaces and byte positions, xs:double and xs:boolean, and a byte offset
//! as line and column.
//!
//! `model-description` reads modelDescription.xml with the same toolkit. These
//! copies keep their own behaviour (this tree keeps no attribute positions, an
//! xs:double may be `+INF` here, an offset inside a character counts as the end of
//! the text here) and stay in this one module, so that they can be replaced by
//! that toolkit in one place.

use quick_xml::events::{BytesStart, Event};
use quick_xml::name::ResolveResult;
use quick_xml::{NsReader, XmlVersion};

/// An element, its attributes and its child elements (text is not kept).
#[derive(Clone, Debug)]
pub(crate) struct Node {
    /// Namespace URI, if the name has one.
    pub ns: Option<String>,
    /// Local name.
    pub name: String,
    /// `(local name, value)` of the attributes, namespace declarations left out.
    pub attrs: Vec<(String, String)>,
    pub children: Vec<Node>,
    /// Byte offset of the element's start in the text.
    pub pos: usize,
}

impl Node {
    pub(crate) fn is(&self, ns: &str, name: &str) -> bool {
        self.ns.as_deref() == Some(ns) && self.name == name
    }

    pub(crate) fn attr(&self, key: &str) -> Option<&str> {
        self.attrs
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v.as_str())
    }

    pub(crate) fn children<'a>(
        &'a self,
        ns: &'a str,
        name: &'a str,
    ) -> impl Iterator<Item = &'a Node> + 'a {
        self.children.iter().filter(move |c| c.is(ns, name))
    }

    pub(crate) fn child(&self, ns: &str, name: &str) -> Option<&Node> {
        self.children.iter().find(|c| c.is(ns, name))
    }
}

/// Why a text is not a tree: where and what.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(crate) struct XmlError {
    /// Byte offset of the problem.
    pub pos: usize,
    pub message: String,
}

impl XmlError {
    fn at(pos: usize, message: impl Into<String>) -> XmlError {
        XmlError {
            pos,
            message: message.into(),
        }
    }
}

/// The namespace URI of a resolved name; an undeclared prefix is the error.
fn namespace(ns: ResolveResult<'_>) -> std::result::Result<Option<String>, String> {
    match ns {
        ResolveResult::Bound(n) => Ok(Some(n.as_ref().to_owned())),
        ResolveResult::Unbound => Ok(None),
        ResolveResult::Unknown(prefix) => Err(prefix),
    }
}

fn node_from(
    reader: &NsReader<&[u8]>,
    ns: Option<String>,
    start: &BytesStart<'_>,
    pos: usize,
) -> Result<Node, XmlError> {
    let name = start.local_name().as_ref().to_owned();
    let mut attrs = Vec::new();
    for attr in start.attributes() {
        let attr = attr.map_err(|e| XmlError::at(pos, format!("in <{name}>: {e}")))?;
        let (_, local) = reader.resolver().resolve_attribute(attr.key);
        let key = local.as_ref().to_owned();
        if attr.key.as_ref().starts_with("xmlns") {
            continue;
        }
        let value = attr
            .normalized_value(XmlVersion::Implicit1_0)
            .map_err(|e| XmlError::at(pos, format!("attribute {key} of <{name}>: {e}")))?;
        attrs.push((key, value.into_owned()));
    }
    Ok(Node {
        ns,
        name,
        attrs,
        children: Vec::new(),
        pos,
    })
}

/// The root element of `text`, with its descendants.
pub(crate) fn parse_tree(text: &str) -> Result<Node, XmlError> {
    let mut reader = NsReader::from_str(text);
    let mut stack: Vec<Node> = Vec::new();
    loop {
        let pos = usize::try_from(reader.buffer_position()).unwrap_or(usize::MAX);
        let (ns, event) = match reader.read_resolved_event() {
            Ok((ns, event)) => (
                namespace(ns).map_err(|p| {
                    XmlError::at(pos, format!("namespace prefix '{p}' is not declared"))
                })?,
                event,
            ),
            Err(e) => {
                let at = usize::try_from(reader.error_position()).unwrap_or(pos);
                return Err(XmlError::at(at, format!("not well-formed XML: {e}")));
            }
        };
        match event {
            Event::Start(start) => {
                let node = node_from(&reader, ns, &start, pos)?;
                stack.push(node);
            }
            Event::Empty(start) => {
                let node = node_from(&reader, ns, &start, pos)?;
                match stack.last_mut() {
                    Some(parent) => parent.children.push(node),
                    None => return Ok(node),
                }
            }
            Event::End(_) => {
                if let Some(node) = stack.pop() {
                    match stack.last_mut() {
                        Some(parent) => parent.children.push(node),
                        None => return Ok(node),
                    }
                }
            }
            Event::Eof => {
                return Err(XmlError::at(
                    text.len(),
                    "no root element, or the root element is not closed",
                ))
            }
            _ => {}
        }
    }
}

/// An xs:double as text: shortest round-trip form, `INF`, `-INF`, `NaN`.
pub(crate) fn xs_double(x: f64) -> String {
    if x.is_nan() {
        "NaN".to_owned()
    } else if x == f64::INFINITY {
        "INF".to_owned()
    } else if x == f64::NEG_INFINITY {
        "-INF".to_owned()
    } else {
        format!("{x:?}")
    }
}

/// An xs:double from text: digits and signs, `INF`, `+INF`, `-INF`, `NaN`.
pub(crate) fn parse_xs_double(text: &str) -> Option<f64> {
    let t = text.trim();
    match t {
        "INF" | "+INF" => Some(f64::INFINITY),
        "-INF" => Some(f64::NEG_INFINITY),
        "NaN" => Some(f64::NAN),
        _ if t.chars().all(|c| c.is_ascii_digit() || "+-.eE".contains(c)) => t.parse().ok(),
        _ => None,
    }
}

/// An xs:boolean: `true`, `false`, `1` or `0`, exactly.
pub(crate) fn xs_boolean(text: &str) -> Option<bool> {
    match text {
        "true" | "1" => Some(true),
        "false" | "0" => Some(false),
        _ => None,
    }
}

/// Line and column (1-based, columns in characters) of a byte offset.
pub fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(text.len());
    let before = text.get(..offset).unwrap_or(text);
    let line = before.matches('\n').count() + 1;
    let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, column)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn xs_doubles_round_trip() {
        for x in [
            0.0,
            -0.0,
            1e-300,
            0.1,
            1e-4,
            123456789.125,
            f64::MAX,
            f64::MIN_POSITIVE,
        ] {
            assert_eq!(parse_xs_double(&xs_double(x)), Some(x), "{x}");
        }
        assert!(parse_xs_double("NaN").is_some_and(f64::is_nan));
        assert_eq!(parse_xs_double("inf"), None);
        assert_eq!(parse_xs_double("1,5"), None);
    }

    #[test]
    fn line_column_counts_characters() {
        let text = "a = 1\nbé = 2\n";
        assert_eq!(line_column(text, 0), (1, 1));
        let offset = text.find('2').unwrap();
        assert_eq!(line_column(text, offset), (2, 6));
    }

    #[test]
    fn xs_booleans_are_the_four_spellings() {
        for (text, value) in [
            ("true", Some(true)),
            ("1", Some(true)),
            ("false", Some(false)),
            ("0", Some(false)),
            ("TRUE", None),
            (" 1", None),
        ] {
            assert_eq!(xs_boolean(text), value, "{text:?}");
        }
    }
}

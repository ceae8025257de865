//! The XML toolkit every reader in the workspace shares: an element tree with source
//! positions, `xs:double` and `xs:boolean` text, and byte offsets as line and column.
//!
//! ```
//! use model_description::xml;
//!
//! let src = "<a x=\"1.5\">\n  <b y=\"+INF\"/>\n</a>";
//! let root = xml::parse(src)?;
//! let b = root.children_named("b").next().unwrap();
//! assert_eq!(b.attr("y").and_then(xml::parse_double), Some(f64::INFINITY));
//! assert_eq!(xml::line_column(src, b.pos), (2, 3));
//! # Ok::<(), xml::Error>(())
//! ```

mod position;
mod tree;
mod value;

pub use position::line_column;
pub use tree::{parse, parse_namespaced, Attribute, Element, Error, ErrorKind};
pub use value::{format_double, parse_boolean, parse_double};

//! Reading the SSP's XML files: elements of the SSP 1.0 and 2.0 namespaces by local name,
//! attributes, and each node's place in its file as an [`Origin`].

use std::path::Path;

use roxmltree::{Document, Node};
use scenario::{Origin, Sources};

use crate::error::SspError;

/// The namespaces of SSP 1.0 and 2.0 (`…/SSP1/SystemStructureDescription`, …).
const SSP_NAMESPACES: [&str; 2] = [
    "http://ssp-standard.org/SSP1/",
    "http://ssp-standard.org/SSP2/",
];
/// The most bytes one XML file of a package may hold.
const MAX_XML_BYTES: u64 = 16 << 20;

/// A file of the package, read and added to the config's sources.
pub struct XmlFile {
    pub file: usize,
    pub path: std::path::PathBuf,
    pub text: String,
}

/// Reads `path` and adds it to `sources` (for locations and the config hash).
pub fn read(path: &Path, sources: &mut Sources) -> Result<XmlFile, SspError> {
    let text = cosim::data_file::read_text(path, MAX_XML_BYTES).map_err(|e| SspError::Io {
        path: path.to_path_buf(),
        action: "read",
        source: std::io::Error::other(e.reason()),
    })?;
    let file = sources
        .add_file(path, text.clone())
        .map_err(|e| SspError::Xml {
            file: path.to_path_buf(),
            why: e.message,
        })?;
    Ok(XmlFile {
        file,
        path: path.to_path_buf(),
        text,
    })
}

impl XmlFile {
    pub fn parse(&self) -> Result<Document<'_>, SspError> {
        Document::parse(&self.text).map_err(|e| SspError::Xml {
            file: self.path.clone(),
            why: e.to_string(),
        })
    }
}

/// Whether `node` is the SSP element `local` (of any SSP namespace).
pub fn is(node: &Node, local: &str) -> bool {
    node.is_element() && node.tag_name().name() == local && is_ssp(node)
}

pub fn is_ssp(node: &Node) -> bool {
    node.tag_name()
        .namespace()
        .is_some_and(|ns| SSP_NAMESPACES.iter().any(|s| ns.starts_with(s)))
}

/// The element children of `node`.
pub fn elements<'a, 'input>(node: Node<'a, 'input>) -> impl Iterator<Item = Node<'a, 'input>> {
    node.children().filter(|c| c.is_element())
}

/// The SSP children `local` of `node`.
pub fn children<'a, 'input: 'a>(
    node: Node<'a, 'input>,
    local: &'a str,
) -> impl Iterator<Item = Node<'a, 'input>> + 'a {
    elements(node).filter(move |c| is(c, local))
}

pub fn child<'a, 'input: 'a>(node: Node<'a, 'input>, local: &'a str) -> Option<Node<'a, 'input>> {
    children(node, local).next()
}

pub fn origin(file: usize, node: &Node) -> Origin {
    Origin {
        file,
        offset: node.range().start,
    }
}

/// A required attribute.
pub fn required<'a>(file: usize, node: &Node<'a, '_>, name: &str) -> Result<&'a str, SspError> {
    node.attribute(name).ok_or_else(|| {
        SspError::at(
            origin(file, node),
            format!("<{}> has no '{name}'", node.tag_name().name()),
        )
    })
}

/// An attribute that is a number (`xs:double`), if present.
pub fn number(file: usize, node: &Node, name: &str) -> Result<Option<f64>, SspError> {
    node.attribute(name)
        .map(|text| {
            parse_double(text).ok_or_else(|| {
                SspError::at(
                    origin(file, node),
                    format!(
                        "<{}> {name}=\"{text}\" is not a number",
                        node.tag_name().name()
                    ),
                )
            })
        })
        .transpose()
}

/// An `xs:double` (`INF`, `-INF`, `NaN` included).
pub fn parse_double(text: &str) -> Option<f64> {
    match text.trim() {
        "INF" | "+INF" => Some(f64::INFINITY),
        "-INF" => Some(f64::NEG_INFINITY),
        "NaN" => Some(f64::NAN),
        t => t.parse().ok(),
    }
}

/// An attribute that is an `xs:boolean`, if present.
pub fn boolean(file: usize, node: &Node, name: &str) -> Result<Option<bool>, SspError> {
    node.attribute(name)
        .map(|text| match text.trim() {
            "true" | "1" => Ok(true),
            "false" | "0" => Ok(false),
            other => Err(SspError::at(
                origin(file, node),
                format!(
                    "<{}> {name}=\"{other}\" is not true or false",
                    node.tag_name().name()
                ),
            )),
        })
        .transpose()
}

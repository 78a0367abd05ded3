//! What a connection or a parameter mapping does to a value on its way: the SSP's
//! transformations, of which the bench takes the linear one (its signals are real
//! numbers).

use roxmltree::Node;

use crate::error::SspError;
use crate::xml::{self, elements, origin};

#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Transformation {
    None,
    Linear { factor: f64, offset: f64 },
}

/// The transformation among the children of `node` (a connection, a mapping entry), if
/// any; `what` names the parent for messages. Children in `ignored` are skipped.
pub fn of(
    file: usize,
    node: Node,
    what: &str,
    ignored: &[&str],
) -> Result<Transformation, SspError> {
    let mut transformation = Transformation::None;
    for t in elements(node) {
        match t.tag_name().name() {
            "LinearTransformation" => {
                transformation = Transformation::Linear {
                    factor: xml::number(file, &t, "factor")?.unwrap_or(1.0),
                    offset: xml::number(file, &t, "offset")?.unwrap_or(0.0),
                }
            }
            name if ignored.contains(&name) => {}
            other => {
                return Err(SspError::at(
                    origin(file, &t),
                    format!("<{other}> {what} is not supported (the bench's signals are real numbers: a LinearTransformation is)"),
                ))
            }
        }
    }
    Ok(transformation)
}

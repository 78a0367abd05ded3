//! What a connection or a parameter mapping does to a value on its way: the SSP's
//! transformations. The bench's signals are real numbers: an integer is carried as
//! itself, a boolean as 0 or 1, so a linear map and the integer and boolean mappings
//! act on them directly. An enumeration mapping names the items of the connectors'
//! types: parameter values carry the names, and on a connection the SSD's
//! `<ssd:Enumerations>` give each name its integer (flatten.rs).

use roxmltree::Node;

use crate::error::SspError;
use crate::xml::{self, elements, origin};

#[derive(Debug, Clone, PartialEq)]
pub enum Transformation {
    None,
    Linear {
        factor: f64,
        offset: f64,
    },
    /// `ssc:IntegerMappingTransformation` and `ssc:BooleanMappingTransformation`: each
    /// source value (an integer, or a boolean as 0 or 1) to its target.
    Map {
        kind: MapKind,
        entries: Vec<[f64; 2]>,
    },
    /// `ssc:EnumerationMappingTransformation`: item name to item name.
    EnumerationMap(Vec<(String, String)>),
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MapKind {
    Integer,
    Boolean,
}

impl MapKind {
    pub fn element(self) -> &'static str {
        match self {
            MapKind::Integer => "IntegerMappingTransformation",
            MapKind::Boolean => "BooleanMappingTransformation",
        }
    }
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
            "IntegerMappingTransformation" => {
                transformation = map(file, t, MapKind::Integer, |text| {
                    text.trim().parse::<i64>().ok().map(|i| i as f64)
                })?
            }
            "BooleanMappingTransformation" => {
                transformation = map(file, t, MapKind::Boolean, |text| match text.trim() {
                    "true" | "1" => Some(1.0),
                    "false" | "0" => Some(0.0),
                    _ => None,
                })?
            }
            "EnumerationMappingTransformation" => {
                let entries = entries(file, t)?
                    .into_iter()
                    .map(|(_, s, t)| (s.to_string(), t.to_string()))
                    .collect();
                transformation = Transformation::EnumerationMap(entries);
            }
            name if ignored.contains(&name) => {}
            other => {
                return Err(SspError::at(
                    origin(file, &t),
                    format!("<{other}> {what} is not supported (the bench knows the linear, integer, boolean and enumeration mapping transformations)"),
                ))
            }
        }
    }
    Ok(transformation)
}

/// The `<ssc:MapEntry source=".." target=".."/>` children of `node`: at least one, each
/// source once.
type Entry<'a, 'i> = (Node<'a, 'i>, &'a str, &'a str);

fn entries<'a, 'i>(file: usize, node: Node<'a, 'i>) -> Result<Vec<Entry<'a, 'i>>, SspError> {
    let mut found: Vec<Entry> = Vec::new();
    for e in elements(node) {
        if e.tag_name().name() != "MapEntry" {
            if e.tag_name().name() == "Annotations" {
                continue;
            }
            return Err(SspError::at(
                origin(file, &e),
                format!(
                    "<{}> in <{}> is not a <MapEntry>",
                    e.tag_name().name(),
                    node.tag_name().name()
                ),
            ));
        }
        let source = xml::required(file, &e, "source")?;
        let target = xml::required(file, &e, "target")?;
        if found.iter().any(|(_, s, _)| *s == source) {
            return Err(SspError::at(
                origin(file, &e),
                format!("the source value '{source}' is mapped twice"),
            ));
        }
        found.push((e, source, target));
    }
    if found.is_empty() {
        return Err(SspError::at(
            origin(file, &node),
            format!("<{}> has no <MapEntry>", node.tag_name().name()),
        ));
    }
    Ok(found)
}

fn map(
    file: usize,
    node: Node,
    kind: MapKind,
    value: impl Fn(&str) -> Option<f64>,
) -> Result<Transformation, SspError> {
    let mut out = Vec::new();
    for (e, source, target) in entries(file, node)? {
        let parse = |text: &str| {
            value(text).ok_or_else(|| {
                let what = match kind {
                    MapKind::Integer => "an integer",
                    MapKind::Boolean => "true or false",
                };
                SspError::at(
                    origin(file, &e),
                    format!("<MapEntry> value '{text}' is not {what}"),
                )
            })
        };
        let (s, t) = (parse(source)?, parse(target)?);
        // "1" and "true" are the same boolean: a source listed twice that way too.
        if out.iter().any(|[x, _]: &[f64; 2]| *x == s) {
            return Err(SspError::at(
                origin(file, &e),
                format!("the source value '{source}' is mapped twice"),
            ));
        }
        out.push([s, t]);
    }
    Ok(Transformation::Map { kind, entries: out })
}

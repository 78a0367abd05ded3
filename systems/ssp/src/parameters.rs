//! Parameter bindings: a parameter set (SSV) inline or in a file of the package, an
//! optional prefix, and an optional parameter mapping (SSM, inline or a file) that renames
//! and transforms values on their way to their targets.

use std::path::Path;

use roxmltree::Node;
use scenario::{Origin, Sources};

use crate::error::SspError;
use crate::package;
use crate::transformation::{self, Transformation};
use crate::xml::{self, child, children, elements, is, origin, required};

/// One `<ssd:ParameterBinding>`, its values read.
#[derive(Debug, Clone)]
pub struct Binding {
    pub at: Origin,
    /// Put before every parameter's name before it is resolved (`Engine.`).
    pub prefix: String,
    pub values: Vec<Parameter>,
    pub mapping: Vec<MappingEntry>,
    /// Where the values are, for messages: `parameters.ssv` or `inline`.
    pub from: String,
}

#[derive(Debug, Clone)]
pub struct Parameter {
    pub name: String,
    pub value: Value,
    pub at: Origin,
}

#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    Real { value: f64, unit: Option<String> },
    Integer(i64),
    Boolean(bool),
    String(String),
    Enumeration(String),
}

impl Value {
    /// The value's type, for messages: "a Boolean".
    pub fn kind(&self) -> &'static str {
        match self {
            Value::Real { .. } => "a Real",
            Value::Integer(_) => "an Integer",
            Value::Boolean(_) => "a Boolean",
            Value::String(_) => "a String",
            Value::Enumeration(_) => "an Enumeration",
        }
    }
}

#[derive(Debug, Clone)]
pub struct MappingEntry {
    pub source: String,
    pub target: String,
    pub transformation: Transformation,
    pub at: Origin,
}

const PARAMETER_SET: &str = "application/x-ssp-parameter-set";
const PARAMETER_MAPPING: &str = "application/x-ssp-parameter-mapping";

pub fn binding(
    root: &Path,
    file: usize,
    node: Node,
    sources: &mut Sources,
) -> Result<Binding, SspError> {
    let at = origin(file, &node);
    let kind = node.attribute("type").unwrap_or(PARAMETER_SET);
    if kind != PARAMETER_SET {
        return Err(SspError::at(
            at,
            format!("a parameter binding of type '{kind}' is not supported ({PARAMETER_SET} is)"),
        ));
    }
    refuse_component_base(file, &node)?;
    let inline = child(node, "ParameterValues").and_then(|v| child(v, "ParameterSet"));
    let (values, from) = match (node.attribute("source"), inline) {
        (Some(_), Some(set)) => {
            return Err(SspError::at(
                origin(file, &set),
                "a parameter binding has either a source or inline values, not both",
            ))
        }
        (Some(uri), None) => {
            let path = resolved(root, uri, at)?;
            let ssv = xml::read(&path, sources)?;
            let document = ssv.parse()?;
            let set = document.root_element();
            if !is(&set, "ParameterSet") {
                return Err(SspError::at(
                    origin(ssv.file, &set),
                    format!(
                        "'{uri}' holds <{}>, not an <ssv:ParameterSet>",
                        set.tag_name().name()
                    ),
                ));
            }
            (parameter_set(ssv.file, set)?, uri.to_string())
        }
        (None, Some(set)) => (parameter_set(file, set)?, "inline".to_string()),
        (None, None) => (Vec::new(), "inline".to_string()),
    };
    let mut mapping = Vec::new();
    for m in children(node, "ParameterMapping") {
        mapping.extend(parameter_mapping(root, file, m, sources)?);
    }
    Ok(Binding {
        at,
        prefix: node.attribute("prefix").unwrap_or("").to_string(),
        values,
        mapping,
        from,
    })
}

fn refuse_component_base(file: usize, node: &Node) -> Result<(), SspError> {
    match node.attribute("sourceBase") {
        None | Some("SSD") => Ok(()),
        Some(other) => Err(SspError::at(
            origin(file, node),
            format!("sourceBase=\"{other}\" (a file inside the component's FMU) is not supported: give the file in the SSP, against the SSD"),
        )),
    }
}

fn resolved(root: &Path, uri: &str, at: Origin) -> Result<std::path::PathBuf, SspError> {
    let path = package::resolve(root, uri).ok_or_else(|| {
        SspError::at(
            at,
            format!("'{uri}' is not a file of the package (a relative URI inside it)"),
        )
    })?;
    if !path.is_file() {
        return Err(SspError::at(at, format!("'{uri}' is not in the package")));
    }
    Ok(path)
}

/// The values of an `<ssv:ParameterSet>`.
fn parameter_set(file: usize, set: Node) -> Result<Vec<Parameter>, SspError> {
    let Some(list) = child(set, "Parameters") else {
        return Ok(Vec::new());
    };
    children(list, "Parameter")
        .map(|p| {
            let name = required(file, &p, "name")?.to_string();
            let typed = elements(p)
                .find(|t| xml::is_ssp(t) && t.tag_name().name() != "Annotations")
                .ok_or_else(|| {
                    SspError::at(origin(file, &p), format!("parameter '{name}' has no value"))
                })?;
            Ok(Parameter {
                value: value(file, &typed, &name)?,
                name,
                at: origin(file, &typed),
            })
        })
        .collect()
}

fn value(file: usize, typed: &Node, name: &str) -> Result<Value, SspError> {
    let text = required(file, typed, "value")?;
    let at = origin(file, typed);
    let wrong = |what: &str| {
        SspError::at(
            at,
            format!("parameter '{name}': value \"{text}\" is not {what}"),
        )
    };
    let ty = typed.tag_name().name();
    Ok(match ty {
        "Real" | "Float64" | "Float32" => Value::Real {
            value: xml::parse_double(text).ok_or_else(|| wrong("a number"))?,
            unit: typed.attribute("unit").map(str::to_string),
        },
        "Integer" | "Int8" | "UInt8" | "Int16" | "UInt16" | "Int32" | "UInt32" | "Int64"
        | "UInt64" => Value::Integer(text.trim().parse().map_err(|_| wrong("an integer"))?),
        "Boolean" => match text.trim() {
            "true" | "1" => Value::Boolean(true),
            "false" | "0" => Value::Boolean(false),
            _ => return Err(wrong("true or false")),
        },
        "String" => Value::String(text.to_string()),
        "Enumeration" => Value::Enumeration(text.to_string()),
        other => {
            return Err(SspError::at(
                at,
                format!("parameter '{name}': values of type {other} are not supported"),
            ))
        }
    })
}

fn parameter_mapping(
    root: &Path,
    file: usize,
    node: Node,
    sources: &mut Sources,
) -> Result<Vec<MappingEntry>, SspError> {
    let at = origin(file, &node);
    let kind = node.attribute("type").unwrap_or(PARAMETER_MAPPING);
    if kind != PARAMETER_MAPPING {
        return Err(SspError::at(
            at,
            format!(
                "a parameter mapping of type '{kind}' is not supported ({PARAMETER_MAPPING} is)"
            ),
        ));
    }
    refuse_component_base(file, &node)?;
    match (node.attribute("source"), child(node, "ParameterMapping")) {
        (Some(uri), _) => {
            let path = resolved(root, uri, at)?;
            let ssm = xml::read(&path, sources)?;
            let document = ssm.parse()?;
            let mapping = document.root_element();
            if !is(&mapping, "ParameterMapping") {
                return Err(SspError::at(
                    origin(ssm.file, &mapping),
                    format!(
                        "'{uri}' holds <{}>, not an <ssm:ParameterMapping>",
                        mapping.tag_name().name()
                    ),
                ));
            }
            entries(ssm.file, mapping)
        }
        (None, Some(mapping)) => entries(file, mapping),
        (None, None) => Ok(Vec::new()),
    }
}

fn entries(file: usize, mapping: Node) -> Result<Vec<MappingEntry>, SspError> {
    children(mapping, "MappingEntry")
        .map(|e| {
            let transformation =
                transformation::of(file, e, "in a parameter mapping", &["Annotations"])?;
            Ok(MappingEntry {
                source: required(file, &e, "source")?.to_string(),
                target: required(file, &e, "target")?.to_string(),
                transformation,
                at: origin(file, &e),
            })
        })
        .collect()
}

//! `modelDescription.xml` for FMI 2.0 and FMI 3.0 Co-Simulation, written by hand: small,
//! escaped, in a fixed order (the same description and settings give the same bytes).

use std::collections::BTreeSet;

use cosim::ModelDescription;

use crate::layout::{FmiCausality, FmiValue, FmiVariable};
pub use crate::number::number;
use crate::units;
use crate::FmiVersion;

/// Why a variable cannot be written into the description.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum XmlError {
    /// A unit symbol that is not made of the base units.
    #[error("{0}")]
    Unit(#[from] cosim::base_units::UnitError),
    #[error("'{variable}' = {value} does not fit an FMI 2 Integer")]
    NotAnFmi2Integer { variable: String, value: i64 },
}

/// Escapes text for an attribute value; control characters other than tab and newline
/// cannot appear in XML 1.0 and are dropped.
pub fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            '\n' => out.push_str("&#10;"),
            '\t' => out.push_str("&#9;"),
            c if (c as u32) < 0x20 => {}
            c => out.push(c),
        }
    }
    out
}

/// One start tag's attributes, written in the order given.
struct Attributes(String);

impl Attributes {
    fn new() -> Self {
        Attributes(String::new())
    }

    fn add(mut self, name: &str, value: &str) -> Self {
        self.0.push_str(&format!(" {name}=\"{}\"", escape(value)));
        self
    }

    fn add_if(self, condition: bool, name: &str, value: &str) -> Self {
        if condition {
            self.add(name, value)
        } else {
            self
        }
    }
}

/// What the header of the description says besides the variables.
pub struct Header<'a> {
    pub model_identifier: &'a str,
    pub token: &'a str,
    pub generation_tool: &'a str,
    /// `DefaultExperiment`: start time and communication step.
    pub start_time: f64,
    pub step_size: f64,
}

/// The document for `version`.
pub fn model_description(
    version: FmiVersion,
    description: &ModelDescription,
    variables: &[FmiVariable],
    header: &Header,
) -> Result<String, XmlError> {
    let mut out = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let token_attribute = match version {
        FmiVersion::V2 => "guid",
        FmiVersion::V3 => "instantiationToken",
    };
    let root = Attributes::new()
        .add("fmiVersion", version.as_str())
        .add("modelName", &description.kind)
        .add(token_attribute, header.token)
        .add("description", &description.summary)
        .add("generationTool", header.generation_tool)
        .add("variableNamingConvention", "flat");
    let root = match version {
        FmiVersion::V2 => root.add("numberOfEventIndicators", "0"),
        FmiVersion::V3 => root,
    };
    out.push_str(&format!("<fmiModelDescription{}>\n", root.0));
    let cs = Attributes::new()
        .add("modelIdentifier", header.model_identifier)
        .add("canHandleVariableCommunicationStepSize", "true");
    let cs = match version {
        FmiVersion::V2 => cs
            .add("canInterpolateInputs", "false")
            .add("canNotUseMemoryManagementFunctions", "true")
            .add("canGetAndSetFMUstate", "false")
            .add("canSerializeFMUstate", "false")
            .add("providesDirectionalDerivative", "false"),
        FmiVersion::V3 => cs
            .add("hasEventMode", "false")
            .add("canGetAndSetFMUState", "false")
            .add("canSerializeFMUState", "false")
            .add("providesDirectionalDerivatives", "false")
            .add("providesAdjointDerivatives", "false"),
    };
    out.push_str(&format!("  <CoSimulation{}/>\n", cs.0));
    unit_definitions(&mut out, variables)?;
    out.push_str("  <LogCategories>\n");
    for (name, text) in [
        (
            "logStatusError",
            "errors: bad parameters, a failed step, calls out of order",
        ),
        ("logStatusWarning", "warnings"),
        (
            "logDebug",
            "what the FMU does at each lifecycle call (with debug logging on)",
        ),
    ] {
        let a = Attributes::new().add("name", name).add("description", text);
        out.push_str(&format!("    <Category{}/>\n", a.0));
    }
    out.push_str("  </LogCategories>\n");
    let experiment = Attributes::new()
        .add("startTime", &number(header.start_time))
        .add("stepSize", &number(header.step_size));
    out.push_str(&format!("  <DefaultExperiment{}/>\n", experiment.0));
    out.push_str("  <ModelVariables>\n");
    for v in variables {
        match version {
            FmiVersion::V2 => variable_v2(&mut out, v)?,
            FmiVersion::V3 => variable_v3(&mut out, v),
        }
    }
    out.push_str("  </ModelVariables>\n");
    model_structure(&mut out, version, variables);
    out.push_str("</fmiModelDescription>\n");
    Ok(out)
}

fn unit_definitions(out: &mut String, variables: &[FmiVariable]) -> Result<(), XmlError> {
    let used: BTreeSet<&str> = variables
        .iter()
        .filter_map(|v| match &v.value {
            FmiValue::Real { unit, .. } => Some(unit.as_str()),
            _ => None,
        })
        .collect();
    out.push_str("  <UnitDefinitions>\n");
    for unit in used {
        let base = units::parse(unit)?;
        out.push_str(&format!(
            "    <Unit{}>\n",
            Attributes::new().add("name", unit).0
        ));
        let mut a = Attributes::new();
        for (name, value) in units::attributes(&base) {
            a = a.add(name, &value);
        }
        out.push_str(&format!("      <BaseUnit{}/>\n", a.0));
        for (name, factor) in units::display_units(unit) {
            let a = Attributes::new()
                .add("name", name)
                .add("factor", &number(factor));
            out.push_str(&format!("      <DisplayUnit{}/>\n", a.0));
        }
        out.push_str("    </Unit>\n");
    }
    out.push_str("  </UnitDefinitions>\n");
    Ok(())
}

fn common(v: &FmiVariable) -> Attributes {
    Attributes::new()
        .add("name", &v.name)
        .add("valueReference", &v.value_reference.to_string())
        .add("description", &v.description)
        .add("causality", v.causality.as_str())
        .add("variability", v.variability.as_str())
        .add_if(
            v.initial.is_some(),
            "initial",
            v.initial.map_or("", |i| i.as_str()),
        )
}

/// `min` and `max` of a plausible range, the finite ends only.
fn bounds(a: Attributes, range: Option<(f64, f64)>) -> Attributes {
    let (low, high) = range.unwrap_or((f64::NAN, f64::NAN));
    a.add_if(low.is_finite(), "min", &number(low))
        .add_if(high.is_finite(), "max", &number(high))
}

fn variable_v2(out: &mut String, v: &FmiVariable) -> Result<(), XmlError> {
    let a = common(v);
    let (element, typed) = match &v.value {
        FmiValue::Real { unit, start, range } => (
            "Real",
            bounds(Attributes::new().add("unit", unit), *range).add_if(
                start.is_some(),
                "start",
                &start.map_or(String::new(), number),
            ),
        ),
        FmiValue::Integer(i) => {
            let i = i32::try_from(*i).map_err(|_| XmlError::NotAnFmi2Integer {
                variable: v.name.clone(),
                value: *i,
            })?;
            ("Integer", Attributes::new().add("start", &i.to_string()))
        }
        FmiValue::Boolean(b) => ("Boolean", Attributes::new().add("start", &b.to_string())),
        FmiValue::Text(s) => ("String", Attributes::new().add("start", s)),
    };
    out.push_str(&format!(
        "    <!-- {} -->\n    <ScalarVariable{}>\n      <{element}{}/>\n    </ScalarVariable>\n",
        v.value_reference + 1,
        a.0,
        typed.0
    ));
    Ok(())
}

fn variable_v3(out: &mut String, v: &FmiVariable) {
    let a = common(v);
    match &v.value {
        FmiValue::Real { unit, start, range } => {
            let a = bounds(a.add("unit", unit), *range).add_if(
                start.is_some(),
                "start",
                &start.map_or(String::new(), number),
            );
            out.push_str(&format!("    <Float64{}/>\n", a.0));
        }
        FmiValue::Integer(i) => {
            out.push_str(&format!(
                "    <Int64{}/>\n",
                a.add("start", &i.to_string()).0
            ));
        }
        FmiValue::Boolean(b) => {
            out.push_str(&format!(
                "    <Boolean{}/>\n",
                a.add("start", &b.to_string()).0
            ));
        }
        FmiValue::Text(s) => {
            let start = Attributes::new().add("value", s);
            out.push_str(&format!(
                "    <String{}>\n      <Start{}/>\n    </String>\n",
                a.0, start.0
            ));
        }
    }
}

/// Outputs, and the initial unknowns: outputs whose initial value is calculated, and
/// calculated parameters. No dependencies are stated (every output may depend on every
/// input and parameter).
fn model_structure(out: &mut String, version: FmiVersion, variables: &[FmiVariable]) {
    let outputs: Vec<&FmiVariable> = variables
        .iter()
        .filter(|v| v.causality == FmiCausality::Output)
        .collect();
    let initial_unknowns: Vec<&FmiVariable> = variables
        .iter()
        .filter(|v| match v.causality {
            FmiCausality::Output => v.initial == Some(crate::layout::Initial::Calculated),
            FmiCausality::CalculatedParameter => true,
            _ => false,
        })
        .collect();
    out.push_str("  <ModelStructure>\n");
    match version {
        FmiVersion::V2 => {
            let list = |out: &mut String, tag: &str, items: &[&FmiVariable]| {
                if items.is_empty() {
                    return;
                }
                out.push_str(&format!("    <{tag}>\n"));
                for v in items {
                    let index = (v.value_reference + 1).to_string();
                    out.push_str(&format!(
                        "      <Unknown{}/>\n",
                        Attributes::new().add("index", &index).0
                    ));
                }
                out.push_str(&format!("    </{tag}>\n"));
            };
            list(out, "Outputs", &outputs);
            list(out, "InitialUnknowns", &initial_unknowns);
        }
        FmiVersion::V3 => {
            for (tag, items) in [("Output", &outputs), ("InitialUnknown", &initial_unknowns)] {
                for v in items.iter() {
                    let vr = v.value_reference.to_string();
                    out.push_str(&format!(
                        "    <{tag}{}/>\n",
                        Attributes::new().add("valueReference", &vr).0
                    ));
                }
            }
        }
    }
    out.push_str("  </ModelStructure>\n");
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_are_xs_doubles_that_read_back() {
        for x in [
            0.0,
            -0.0,
            0.1,
            1723.8,
            1e-7,
            2e7,
            5e-324,
            f64::MAX,
            1.0 / 3.0,
        ] {
            let text = number(x);
            assert_eq!(
                text.parse::<f64>().unwrap().to_bits(),
                x.to_bits(),
                "{text}"
            );
        }
        assert_eq!(number(f64::NAN), "NaN");
        assert_eq!(number(f64::NEG_INFINITY), "-INF");
    }

    #[test]
    fn text_is_escaped() {
        assert_eq!(
            escape("a<b & \"c\" 'd'\n\u{1}"),
            "a&lt;b &amp; &quot;c&quot; &apos;d&apos;&#10;"
        );
    }
}

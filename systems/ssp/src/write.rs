//! Writing: a system of FMUs as an SSP 1.0 package, in the dialect [`crate::read`] takes
//! (and FMPy's `fmpy.ssp` validates and simulates).
//!
//! The package holds `SystemStructure.ssd` (one flat system: a component per FMU, its
//! connectors with their units, the connections, a linear map as
//! `ssc:LinearTransformation`, the default experiment and the step as OMSimulator's
//! `FixedStepMaster` annotation), `parameters.ssv` (every parameter value, bound at the
//! top system with qualified names `component.parameter`) and the FMUs as
//! `resources/<component>.fmu`. The writer makes no FMUs: it packages the ones it is
//! given. Deterministic: the same system gives the same bytes (fixed entry order and
//! timestamps).

use std::collections::BTreeSet;
use std::fmt::Write as _;
use std::io::{Cursor, Write as _};

use zip::write::SimpleFileOptions;
use zip::{CompressionMethod, DateTime, ZipWriter};

use crate::SspError;

/// The parameter set's file inside the package.
pub const PARAMETERS_FILE: &str = "parameters.ssv";

/// What a connector is to its component.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ConnectorKind {
    Input,
    Output,
    Parameter,
}

impl ConnectorKind {
    fn as_str(self) -> &'static str {
        match self {
            ConnectorKind::Input => "input",
            ConnectorKind::Output => "output",
            ConnectorKind::Parameter => "parameter",
        }
    }
}

/// A connector's type: what the SSD and the parameter set write it as.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ConnectorType {
    Real,
    Integer,
    Boolean,
}

impl ConnectorType {
    fn as_str(self) -> &'static str {
        match self {
            ConnectorType::Real => "Real",
            ConnectorType::Integer => "Integer",
            ConnectorType::Boolean => "Boolean",
        }
    }
}

/// A connector of a component; its `value` (a parameter's, or a start value) goes into
/// the parameter set.
#[derive(Debug, Clone, PartialEq)]
pub struct Connector {
    pub name: String,
    pub kind: ConnectorKind,
    pub ty: ConnectorType,
    /// The unit symbol ("m/s", "rad"): the bench's, or one of [`System::units`]; empty
    /// for none (and for integers and booleans).
    pub unit: String,
    /// For an integer, a whole number; for a boolean, 0 or 1.
    pub value: Option<f64>,
    /// Whether the parameter set writes `unit` on the value: a value without one is in
    /// the bench's SI unit, as the bench reads it back; an FMU's value in its own unit
    /// says so.
    pub value_has_unit: bool,
}

/// A unit the caller defines (an FMU's own, which the bench's symbols may not know):
/// `value_SI = factor · value + offset`, with the exponents of the SI base units.
#[derive(Debug, Clone, PartialEq)]
pub struct UnitDefinition {
    pub name: String,
    pub exponents: cosim::base_units::Dimension,
    pub factor: f64,
    pub offset: f64,
}

/// A component: an FMU (its bytes) and the connectors the SSD lists.
#[derive(Debug, Clone)]
pub struct Component {
    pub name: String,
    pub fmu: Vec<u8>,
    pub connectors: Vec<Connector>,
}

/// `to = factor · from + offset`, between an output and an input (component, connector).
#[derive(Debug, Clone, PartialEq)]
pub struct Connection {
    pub from: (String, String),
    pub to: (String, String),
    pub factor: f64,
    pub offset: f64,
}

/// A whole system to write.
#[derive(Debug, Clone)]
pub struct System {
    pub name: String,
    /// Names the writing tool in the SSD's `generationTool`.
    pub generation_tool: String,
    pub start_time: f64,
    pub stop_time: f64,
    pub step_size: f64,
    pub components: Vec<Component>,
    pub connections: Vec<Connection>,
    /// Units defined here rather than by the bench's reading of their symbol.
    pub units: Vec<UnitDefinition>,
}

/// The package's files, in the order they are zipped.
pub fn files(system: &System) -> Result<Vec<(String, Vec<u8>)>, SspError> {
    check(system)?;
    let mut files = vec![
        ("SystemStructure.ssd".to_string(), ssd(system)?.into_bytes()),
        (PARAMETERS_FILE.to_string(), ssv(system)?.into_bytes()),
    ];
    for c in &system.components {
        files.push((fmu_entry(&c.name), c.fmu.clone()));
    }
    Ok(files)
}

/// The package as the bytes of an `.ssp` archive.
pub fn package(system: &System) -> Result<Vec<u8>, SspError> {
    let entries = files(system)?;
    zip(&entries).map_err(|e| SspError::Write {
        why: format!("cannot zip the package: {e}"),
    })
}

fn fmu_entry(component: &str) -> String {
    format!("resources/{component}.fmu")
}

/// Names must be unique and every connection must join an output to an input that
/// exist: a package that says otherwise would be refused on reading.
fn check(system: &System) -> Result<(), SspError> {
    let wrong = |why: String| Err(SspError::Write { why });
    let mut names = BTreeSet::new();
    for c in &system.components {
        if c.name.is_empty() || c.name.contains(['/', '\\']) {
            return wrong(format!(
                "component name '{}' cannot name a file of the package",
                c.name
            ));
        }
        if !names.insert(c.name.as_str()) {
            return wrong(format!("two components are named '{}'", c.name));
        }
    }
    let connector = |(component, name): &(String, String), kind: ConnectorKind| {
        system
            .components
            .iter()
            .find(|c| &c.name == component)
            .and_then(|c| c.connectors.iter().find(|k| &k.name == name))
            .is_some_and(|k| k.kind == kind)
    };
    for k in &system.connections {
        if !connector(&k.from, ConnectorKind::Output) || !connector(&k.to, ConnectorKind::Input) {
            return wrong(format!(
                "the connection {}.{} -> {}.{} does not join an output to an input",
                k.from.0, k.from.1, k.to.0, k.to.1
            ));
        }
    }
    Ok(())
}

/// A number as `xs:double` writes it, exactly (Rust's shortest round-trip form).
fn number(what: &str, x: f64) -> Result<String, SspError> {
    if x.is_finite() {
        Ok(format!("{x:?}"))
    } else {
        Err(SspError::Write {
            why: format!("{what} is {x}, which an SSP cannot hold"),
        })
    }
}

/// Text as an XML attribute value.
fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for ch in text.chars() {
        match ch {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            _ => out.push(ch),
        }
    }
    out
}

const SSD_NAMESPACES: &str = concat!(
    r#"xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" "#,
    r#"xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" "#,
    r#"xmlns:oms="https://raw.githubusercontent.com/OpenModelica/OMSimulator/master/schema/oms.xsd""#
);

fn ssd(system: &System) -> Result<String, SspError> {
    let e = escape;
    let mut out = String::new();
    let _ = writeln!(out, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
    let _ = writeln!(
        out,
        r#"<ssd:SystemStructureDescription version="1.0" name="{}" generationTool="{}" {SSD_NAMESPACES}>"#,
        e(&system.name),
        e(&system.generation_tool)
    );
    let _ = writeln!(out, r#"  <ssd:System name="{}">"#, e(&system.name));
    let _ = writeln!(out, "    <ssd:ParameterBindings>");
    let _ = writeln!(
        out,
        r#"      <ssd:ParameterBinding source="{PARAMETERS_FILE}"/>"#
    );
    let _ = writeln!(out, "    </ssd:ParameterBindings>");
    let _ = writeln!(out, "    <ssd:Elements>");
    for c in &system.components {
        let _ = writeln!(
            out,
            r#"      <ssd:Component name="{}" type="application/x-fmu-sharedlibrary" source="{}" implementation="CoSimulation">"#,
            e(&c.name),
            e(&fmu_entry(&c.name))
        );
        if !c.connectors.is_empty() {
            let _ = writeln!(out, "        <ssd:Connectors>");
            for k in &c.connectors {
                let unit = if k.unit.is_empty() {
                    String::new()
                } else {
                    format!(r#" unit="{}""#, e(&k.unit))
                };
                let _ = writeln!(
                    out,
                    r#"          <ssd:Connector name="{}" kind="{}"><ssc:{}{unit}/></ssd:Connector>"#,
                    e(&k.name),
                    k.kind.as_str(),
                    k.ty.as_str()
                );
            }
            let _ = writeln!(out, "        </ssd:Connectors>");
        }
        let _ = writeln!(out, "      </ssd:Component>");
    }
    let _ = writeln!(out, "    </ssd:Elements>");
    if !system.connections.is_empty() {
        let _ = writeln!(out, "    <ssd:Connections>");
        for k in &system.connections {
            let open = format!(
                r#"      <ssd:Connection startElement="{}" startConnector="{}" endElement="{}" endConnector="{}""#,
                e(&k.from.0),
                e(&k.from.1),
                e(&k.to.0),
                e(&k.to.1)
            );
            if k.factor == 1.0 && k.offset == 0.0 {
                let _ = writeln!(out, "{open}/>");
            } else {
                let what = format!("the factor of {}.{}", k.to.0, k.to.1);
                let factor = number(&what, k.factor)?;
                let what = format!("the offset of {}.{}", k.to.0, k.to.1);
                let offset = number(&what, k.offset)?;
                let _ = writeln!(out, "{open}>");
                let _ = writeln!(
                    out,
                    r#"        <ssc:LinearTransformation factor="{factor}" offset="{offset}"/>"#
                );
                let _ = writeln!(out, "      </ssd:Connection>");
            }
        }
        let _ = writeln!(out, "    </ssd:Connections>");
    }
    // OMSimulator's annotation for the master's step: the SSD has no element for it.
    let step = number("the step size", system.step_size)?;
    let _ = writeln!(out, "    <ssd:Annotations>");
    let _ = writeln!(out, r#"      <ssc:Annotation type="org.openmodelica">"#);
    let _ = writeln!(
        out,
        r#"        <oms:Annotations><oms:SimulationInformation><oms:FixedStepMaster description="oms-ma" stepSize="{step}"/></oms:SimulationInformation></oms:Annotations>"#
    );
    let _ = writeln!(out, "      </ssc:Annotation>");
    let _ = writeln!(out, "    </ssd:Annotations>");
    let _ = writeln!(out, "  </ssd:System>");
    units(system, &mut out)?;
    let _ = writeln!(
        out,
        r#"  <ssd:DefaultExperiment startTime="{}" stopTime="{}"/>"#,
        number("the start time", system.start_time)?,
        number("the stop time", system.stop_time)?
    );
    let _ = writeln!(out, "</ssd:SystemStructureDescription>");
    Ok(out)
}

/// The definitions of the connectors' units, in SI base units, so that a reader need
/// not know the bench's unit symbols.
fn units(system: &System, out: &mut String) -> Result<(), SspError> {
    let symbols: BTreeSet<&str> = system
        .components
        .iter()
        .flat_map(|c| &c.connectors)
        .map(|k| k.unit.as_str())
        .filter(|u| !u.is_empty())
        .collect();
    if symbols.is_empty() {
        return Ok(());
    }
    let _ = writeln!(out, "  <ssd:Units>");
    for symbol in symbols {
        let (exponents, factor, offset) = match system.units.iter().find(|u| u.name == symbol) {
            Some(u) => (u.exponents, u.factor, u.offset),
            None => {
                let unit = cosim::base_units::parse(symbol).map_err(|e| SspError::Write {
                    why: format!("unit '{symbol}' has no definition in SI base units: {e}"),
                })?;
                (unit.exponents, unit.factor, 0.0)
            }
        };
        let mut attributes = String::new();
        for (name, exponent) in cosim::base_units::EXPONENT_NAMES
            .into_iter()
            .zip(exponents)
            .filter(|(_, x)| *x != 0)
        {
            let _ = write!(attributes, r#" {name}="{exponent}""#);
        }
        if factor != 1.0 {
            let factor = number(&format!("the factor of unit '{symbol}'"), factor)?;
            let _ = write!(attributes, r#" factor="{factor}""#);
        }
        if offset != 0.0 {
            let offset = number(&format!("the offset of unit '{symbol}'"), offset)?;
            let _ = write!(attributes, r#" offset="{offset}""#);
        }
        let _ = writeln!(
            out,
            r#"    <ssc:Unit name="{}"><ssc:BaseUnit{attributes}/></ssc:Unit>"#,
            escape(symbol)
        );
    }
    let _ = writeln!(out, "  </ssd:Units>");
    Ok(())
}

fn ssv(system: &System) -> Result<String, SspError> {
    let mut out = String::new();
    let _ = writeln!(out, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
    let _ = writeln!(
        out,
        r#"<ssv:ParameterSet version="1.0" name="{}" xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues">"#,
        escape(&system.name)
    );
    let _ = writeln!(out, "  <ssv:Parameters>");
    for c in &system.components {
        for k in &c.connectors {
            let Some(value) = k.value else {
                continue;
            };
            let name = format!("{}.{}", c.name, k.name);
            let value = number(&format!("parameter {name}"), value)?;
            let typed = match k.ty {
                ConnectorType::Real if k.value_has_unit && !k.unit.is_empty() => {
                    format!(r#"<ssv:Real value="{value}" unit="{}"/>"#, escape(&k.unit))
                }
                ConnectorType::Real => format!(r#"<ssv:Real value="{value}"/>"#),
                // Whole numbers and 0/1 by the connector's contract (`Connector::value`).
                ConnectorType::Integer => {
                    format!(
                        r#"<ssv:Integer value="{}"/>"#,
                        k.value.unwrap_or(0.0) as i64
                    )
                }
                ConnectorType::Boolean => format!(
                    r#"<ssv:Boolean value="{}"/>"#,
                    k.value.is_some_and(|x| x != 0.0)
                ),
            };
            let _ = writeln!(
                out,
                r#"    <ssv:Parameter name="{}">{typed}</ssv:Parameter>"#,
                escape(&name)
            );
        }
    }
    let _ = writeln!(out, "  </ssv:Parameters>");
    let _ = writeln!(out, "</ssv:ParameterSet>");
    Ok(out)
}

/// A zip of `entries`, in their order, deflated, with fixed times and permissions.
fn zip(entries: &[(String, Vec<u8>)]) -> zip::result::ZipResult<Vec<u8>> {
    let mut writer = ZipWriter::new(Cursor::new(Vec::new()));
    let options = SimpleFileOptions::default()
        .compression_method(CompressionMethod::Deflated)
        .last_modified_time(DateTime::default())
        .unix_permissions(0o644);
    for (name, bytes) in entries {
        writer.start_file(name.as_str(), options)?;
        writer.write_all(bytes)?;
    }
    Ok(writer.finish()?.into_inner())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn system() -> System {
        let connector = |name: &str, kind, value| Connector {
            name: name.into(),
            kind,
            ty: ConnectorType::Real,
            unit: "m/s".into(),
            value,
            value_has_unit: false,
        };
        System {
            name: "demo".into(),
            generation_tool: "test".into(),
            start_time: 0.0,
            stop_time: 1.5,
            step_size: 0.001,
            components: vec![
                Component {
                    name: "a".into(),
                    fmu: b"a".to_vec(),
                    connectors: vec![
                        connector("y", ConnectorKind::Output, None),
                        connector("k", ConnectorKind::Parameter, Some(0.1)),
                    ],
                },
                Component {
                    name: "b".into(),
                    fmu: b"b".to_vec(),
                    connectors: vec![connector("u", ConnectorKind::Input, None)],
                },
            ],
            connections: vec![Connection {
                from: ("a".into(), "y".into()),
                to: ("b".into(), "u".into()),
                factor: 2.0,
                offset: 0.5,
            }],
            units: Vec::new(),
        }
    }

    #[test]
    fn the_files_say_what_the_system_is() {
        let files = files(&system()).unwrap();
        let names: Vec<&str> = files.iter().map(|(n, _)| n.as_str()).collect();
        assert_eq!(
            names,
            [
                "SystemStructure.ssd",
                "parameters.ssv",
                "resources/a.fmu",
                "resources/b.fmu"
            ]
        );
        let ssd = String::from_utf8(files[0].1.clone()).unwrap();
        assert!(ssd.contains(r#"<ssc:LinearTransformation factor="2.0" offset="0.5"/>"#));
        assert!(ssd.contains(r#"stepSize="0.001""#));
        assert!(ssd.contains(r#"<ssd:DefaultExperiment startTime="0.0" stopTime="1.5"/>"#));
        assert!(ssd.contains(r#"<ssc:Unit name="m/s"><ssc:BaseUnit m="1" s="-1"/></ssc:Unit>"#));
        let ssv = String::from_utf8(files[1].1.clone()).unwrap();
        assert!(ssv.contains(r#"<ssv:Parameter name="a.k"><ssv:Real value="0.1"/>"#));
        assert_eq!(package(&system()).unwrap(), package(&system()).unwrap());
    }

    #[test]
    fn typed_connectors_and_units_of_their_own_are_written_as_such() {
        let mut typed = system();
        let b = &mut typed.components[1].connectors;
        b.push(Connector {
            name: "n".into(),
            kind: ConnectorKind::Input,
            ty: ConnectorType::Integer,
            unit: String::new(),
            value: Some(4.0),
            value_has_unit: false,
        });
        b.push(Connector {
            name: "v".into(),
            kind: ConnectorKind::Parameter,
            ty: ConnectorType::Real,
            unit: "kph".into(),
            value: Some(36.0),
            value_has_unit: true,
        });
        typed.units.push(UnitDefinition {
            name: "kph".into(),
            exponents: [0, 1, -1, 0, 0, 0, 0, 0],
            factor: 1.0 / 3.6,
            offset: 0.0,
        });
        let files = files(&typed).unwrap();
        let ssd = String::from_utf8(files[0].1.clone()).unwrap();
        assert!(
            ssd.contains(r#"<ssd:Connector name="n" kind="input"><ssc:Integer/>"#),
            "{ssd}"
        );
        assert!(
            ssd.contains(
                r#"<ssc:Unit name="kph"><ssc:BaseUnit m="1" s="-1" factor="0.2777777777777778"/>"#
            ),
            "{ssd}"
        );
        let ssv = String::from_utf8(files[1].1.clone()).unwrap();
        assert!(
            ssv.contains(r#"<ssv:Parameter name="b.n"><ssv:Integer value="4"/>"#),
            "{ssv}"
        );
        assert!(
            ssv.contains(r#"<ssv:Parameter name="b.v"><ssv:Real value="36.0" unit="kph"/>"#),
            "{ssv}"
        );
    }

    #[test]
    fn a_wrong_system_is_refused_by_name() {
        let mut twice = system();
        twice.components[1].name = "a".into();
        let e = files(&twice).unwrap_err().to_string();
        assert!(e.contains("two components are named 'a'"), "{e}");
        let mut backwards = system();
        backwards.connections[0].from = ("b".into(), "u".into());
        let e = files(&backwards).unwrap_err().to_string();
        assert!(e.contains("b.u -> b.u does not join"), "{e}");
        let mut infinite = system();
        infinite.components[0].connectors[1].value = Some(f64::INFINITY);
        let e = files(&infinite).unwrap_err().to_string();
        assert!(e.contains("parameter a.k is inf"), "{e}");
    }
}

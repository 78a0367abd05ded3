//! The system structure description (SSD) as written: the system, its nested systems and
//! components, their connectors, the connections, parameter bindings and the default
//! experiment. What the bench cannot honour is refused here, by name and place.

use std::path::Path;

use roxmltree::Node;
use scenario::{Origin, Sources};

use crate::error::SspError;
use crate::parameters::{self, Binding};
pub use crate::transformation::Transformation;
use crate::xml::{self, child, children, elements, is, origin, required};

#[derive(Debug, Clone)]
pub struct Ssd {
    pub name: String,
    pub version: String,
    pub system: System,
    pub start_time: Option<(f64, Origin)>,
    pub stop_time: Option<(f64, Origin)>,
    /// The SSD's unit definitions: name, SI base exponents and factor, offset.
    pub units: Vec<UnitDefinition>,
    /// `<ssd:Enumerations>`: each type's item names and their integers.
    pub enumerations: Vec<EnumerationType>,
    /// What was read but is not used, for the user to know (an annotation of a tool).
    pub notes: Vec<(Origin, String)>,
}

#[derive(Debug, Clone)]
pub struct EnumerationType {
    pub name: String,
    pub items: Vec<(String, i64)>,
}

#[derive(Debug, Clone)]
pub struct UnitDefinition {
    pub name: String,
    pub factor: f64,
    pub offset: f64,
}

#[derive(Debug, Clone)]
pub struct System {
    pub name: String,
    pub at: Origin,
    pub connectors: Vec<Connector>,
    pub elements: Vec<Element>,
    pub connections: Vec<Connection>,
    pub bindings: Vec<Binding>,
    /// The communication step an OMSimulator annotation gives (`FixedStepMaster`).
    pub step_size: Option<(f64, Origin)>,
}

#[derive(Debug, Clone)]
pub enum Element {
    Component(Component),
    System(System),
}

impl Element {
    pub fn name(&self) -> &str {
        match self {
            Element::Component(c) => &c.name,
            Element::System(s) => &s.name,
        }
    }

    pub fn connectors(&self) -> &[Connector] {
        match self {
            Element::Component(c) => &c.connectors,
            Element::System(s) => &s.connectors,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Implementation {
    Any,
    CoSimulation,
    ModelExchange,
}

#[derive(Debug, Clone)]
pub struct Component {
    pub name: String,
    pub at: Origin,
    /// The file's URI in the package (`resources/x.fmu`).
    pub source: String,
    pub source_at: Origin,
    pub media: Media,
    pub implementation: Implementation,
    pub connectors: Vec<Connector>,
    pub bindings: Vec<Binding>,
}

/// What a component's file is (its `type`, a MIME type).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Media {
    /// `application/x-fmu-sharedlibrary`, the default.
    Fmu,
    /// `text/csv`: a table of signals over time in the package, played as outputs.
    Csv,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ConnectorKind {
    Input,
    Output,
    Parameter,
    CalculatedParameter,
    /// `inout`, `local`, `structuralParameter`, `constant`: kept for connections' sake.
    Other,
}

#[derive(Debug, Clone)]
pub struct Connector {
    pub name: String,
    pub kind: ConnectorKind,
    pub unit: Option<String>,
    /// The `<ssc:Enumeration name=…>` type of an enumeration connector.
    pub enumeration: Option<String>,
    pub at: Origin,
}

#[derive(Debug, Clone)]
pub struct Connection {
    pub start_element: Option<String>,
    pub start_connector: String,
    pub end_element: Option<String>,
    pub end_connector: String,
    pub transformation: Transformation,
    pub suppress_unit_conversion: bool,
    pub at: Origin,
}

/// Reads the SSD at `path` (and every parameter file it binds) into `sources`.
pub fn read(root: &Path, path: &Path, sources: &mut Sources) -> Result<Ssd, SspError> {
    let file = xml::read(path, sources)?;
    let document = file.parse()?;
    let top = document.root_element();
    let f = file.file;
    if !is(&top, "SystemStructureDescription") {
        return Err(SspError::at(
            origin(f, &top),
            format!(
                "the root element is <{}>, not an SSP <ssd:SystemStructureDescription> (namespace http://ssp-standard.org/SSP1/… or SSP2/…)",
                top.tag_name().name()
            ),
        ));
    }
    let version = required(f, &top, "version")?.to_string();
    if !(version.starts_with("1.") || version.starts_with("2.")) {
        return Err(SspError::at(
            origin(f, &top),
            format!("SSP version {version} is not one the bench reads (1.0, 2.0)"),
        ));
    }
    let mut reader = Reader {
        root,
        file: f,
        notes: Vec::new(),
    };
    let mut ssd = Ssd {
        name: required(f, &top, "name")?.to_string(),
        version,
        system: System {
            name: String::new(),
            at: origin(f, &top),
            connectors: Vec::new(),
            elements: Vec::new(),
            connections: Vec::new(),
            bindings: Vec::new(),
            step_size: None,
        },
        start_time: None,
        stop_time: None,
        units: Vec::new(),
        enumerations: Vec::new(),
        notes: Vec::new(),
    };
    let mut system = None;
    let mut experiment_step = None;
    for node in elements(top) {
        match node.tag_name().name() {
            "System" if xml::is_ssp(&node) => system = Some(reader.system(node, sources)?),
            "DefaultExperiment" if xml::is_ssp(&node) => {
                let at = origin(f, &node);
                ssd.start_time = xml::number(f, &node, "startTime")?.map(|t| (t, at));
                ssd.stop_time = xml::number(f, &node, "stopTime")?.map(|t| (t, at));
                if let Some(annotations) = child(node, "Annotations") {
                    experiment_step = reader.annotations(annotations)?;
                }
            }
            "Units" if xml::is_ssp(&node) => ssd.units = reader.units(node)?,
            "Enumerations" if xml::is_ssp(&node) => ssd.enumerations = reader.enumerations(node)?,
            "Annotations" if xml::is_ssp(&node) => {
                reader.annotations(node)?;
            }
            other => return Err(reader.unsupported(&node, other)),
        }
    }
    ssd.system = system
        .ok_or_else(|| SspError::at(origin(f, &top), "the SSD has no <ssd:System>".to_string()))?;
    // OMSimulator's step on the system, or OSP's on the default experiment: two that
    // disagree leave no step the SSD means.
    match (ssd.system.step_size, experiment_step) {
        (Some((a, _)), Some((b, at))) if a != b => {
            return Err(SspError::at(
                at,
                format!(
                "the OSP annotation's step {b} s disagrees with OMSimulator's {a} s on the system"
            ),
            ))
        }
        (None, Some(step)) => ssd.system.step_size = Some(step),
        _ => {}
    }
    ssd.notes = reader.notes;
    Ok(ssd)
}

struct Reader<'r> {
    root: &'r Path,
    file: usize,
    notes: Vec<(Origin, String)>,
}

impl Reader<'_> {
    fn unsupported(&self, node: &Node, what: &str) -> SspError {
        SspError::at(
            origin(self.file, node),
            format!("<{what}> is not supported by the bench's SSP import"),
        )
    }

    fn system(&mut self, node: Node, sources: &mut Sources) -> Result<System, SspError> {
        let f = self.file;
        let mut system = System {
            name: required(f, &node, "name")?.to_string(),
            at: origin(f, &node),
            connectors: Vec::new(),
            elements: Vec::new(),
            connections: Vec::new(),
            bindings: Vec::new(),
            step_size: None,
        };
        for part in elements(node) {
            match part.tag_name().name() {
                "Connectors" => system.connectors = self.connectors(part)?,
                "ParameterBindings" => system.bindings = self.bindings(part, sources)?,
                "Elements" => {
                    for element in elements(part) {
                        match element.tag_name().name() {
                            "Component" => system
                                .elements
                                .push(Element::Component(self.component(element, sources)?)),
                            "System" => system
                                .elements
                                .push(Element::System(self.system(element, sources)?)),
                            other => return Err(self.unsupported(&element, other)),
                        }
                    }
                }
                "Connections" => {
                    for connection in children(part, "Connection") {
                        system.connections.push(self.connection(connection)?);
                    }
                }
                "Annotations" => system.step_size = self.annotations(part)?,
                "ElementGeometry" | "SystemGeometry" | "GraphicalElements" => {}
                other => return Err(self.unsupported(&part, other)),
            }
        }
        Ok(system)
    }

    fn component(&mut self, node: Node, sources: &mut Sources) -> Result<Component, SspError> {
        let f = self.file;
        let name = required(f, &node, "name")?.to_string();
        let kind = node
            .attribute("type")
            .unwrap_or("application/x-fmu-sharedlibrary");
        let media = match kind {
            "application/x-fmu-sharedlibrary" => Media::Fmu,
            "text/csv" => Media::Csv,
            _ => {
                return Err(SspError::at(
                    origin(f, &node),
                    format!("component '{name}' is of type '{kind}': the bench runs FMUs (application/x-fmu-sharedlibrary) and plays CSV tables (text/csv)"),
                ))
            }
        };
        let implementation = match node.attribute("implementation").unwrap_or("any") {
            "any" => Implementation::Any,
            "CoSimulation" => Implementation::CoSimulation,
            "ModelExchange" => Implementation::ModelExchange,
            other => {
                return Err(SspError::at(
                    origin(f, &node),
                    format!("component '{name}': implementation '{other}' is not supported (any, CoSimulation, ModelExchange)"),
                ))
            }
        };
        let mut component = Component {
            source: required(f, &node, "source")?.to_string(),
            source_at: origin(f, &node),
            name,
            at: origin(f, &node),
            media,
            implementation,
            connectors: Vec::new(),
            bindings: Vec::new(),
        };
        for part in elements(node) {
            match part.tag_name().name() {
                "Connectors" => component.connectors = self.connectors(part)?,
                "ParameterBindings" => component.bindings = self.bindings(part, sources)?,
                "Annotations" => {
                    self.annotations(part)?;
                }
                "ElementGeometry" => {}
                other => return Err(self.unsupported(&part, other)),
            }
        }
        Ok(component)
    }

    fn connectors(&self, node: Node) -> Result<Vec<Connector>, SspError> {
        let f = self.file;
        children(node, "Connector")
            .map(|c| {
                let name = required(f, &c, "name")?.to_string();
                let kind = match required(f, &c, "kind")? {
                    "input" => ConnectorKind::Input,
                    "output" => ConnectorKind::Output,
                    "parameter" => ConnectorKind::Parameter,
                    "calculatedParameter" => ConnectorKind::CalculatedParameter,
                    _ => ConnectorKind::Other,
                };
                // The type element (ssc:Real, ssc:Float64, …) carries the unit.
                let unit = elements(c)
                    .find_map(|t| t.attribute("unit"))
                    .map(str::to_string);
                let enumeration = elements(c)
                    .find(|t| t.tag_name().name() == "Enumeration")
                    .and_then(|t| t.attribute("name"))
                    .map(str::to_string);
                Ok(Connector {
                    name,
                    kind,
                    unit,
                    enumeration,
                    at: origin(f, &c),
                })
            })
            .collect()
    }

    fn connection(&self, node: Node) -> Result<Connection, SspError> {
        let f = self.file;
        let element = |name: &str| {
            node.attribute(name)
                .filter(|e| !e.is_empty())
                .map(str::to_string)
        };
        let transformation = crate::transformation::of(
            f,
            node,
            "on a connection",
            &["ConnectionGeometry", "Annotations"],
        )?;
        Ok(Connection {
            start_element: element("startElement"),
            start_connector: required(f, &node, "startConnector")?.to_string(),
            end_element: element("endElement"),
            end_connector: required(f, &node, "endConnector")?.to_string(),
            transformation,
            suppress_unit_conversion: xml::boolean(f, &node, "suppressUnitConversion")?
                .unwrap_or(false),
            at: origin(f, &node),
        })
    }

    fn bindings(&mut self, node: Node, sources: &mut Sources) -> Result<Vec<Binding>, SspError> {
        children(node, "ParameterBinding")
            .map(|b| parameters::binding(self.root, self.file, b, sources))
            .collect()
    }

    fn enumerations(&self, node: Node) -> Result<Vec<EnumerationType>, SspError> {
        let f = self.file;
        children(node, "Enumeration")
            .map(|e| {
                let items = children(e, "Item")
                    .map(|item| {
                        let name = required(f, &item, "name")?.to_string();
                        let text = required(f, &item, "value")?;
                        let value = text.trim().parse::<i64>().map_err(|_| {
                            SspError::at(
                                origin(f, &item),
                                format!(
                                    "the item '{name}' has the value \"{text}\", not an integer"
                                ),
                            )
                        })?;
                        Ok((name, value))
                    })
                    .collect::<Result<_, SspError>>()?;
                Ok(EnumerationType {
                    name: required(f, &e, "name")?.to_string(),
                    items,
                })
            })
            .collect()
    }

    fn units(&self, node: Node) -> Result<Vec<UnitDefinition>, SspError> {
        let f = self.file;
        children(node, "Unit")
            .map(|u| {
                let name = required(f, &u, "name")?.to_string();
                let base = child(u, "BaseUnit");
                let factor = match base {
                    Some(b) => xml::number(f, &b, "factor")?.unwrap_or(1.0),
                    None => 1.0,
                };
                let offset = match base {
                    Some(b) => xml::number(f, &b, "offset")?.unwrap_or(0.0),
                    None => 0.0,
                };
                Ok(UnitDefinition {
                    name,
                    factor,
                    offset,
                })
            })
            .collect()
    }

    /// Reads annotations: OMSimulator's `FixedStepMaster` (on a system) and OSP's
    /// `osp:Algorithm`/`osp:FixedStepAlgorithm baseStepSize` (on the default experiment,
    /// as libcosim reads it) give a step size; any other annotation is noted, by its
    /// type, as not used.
    fn annotations(&mut self, node: Node) -> Result<Option<(f64, Origin)>, SspError> {
        let f = self.file;
        let mut step = None;
        for annotation in children(node, "Annotation") {
            let kind = annotation.attribute("type").unwrap_or("");
            let master = annotation
                .descendants()
                .find(|d| d.is_element() && d.tag_name().name() == "FixedStepMaster");
            let osp = annotation
                .descendants()
                .find(|d| d.is_element() && d.tag_name().name() == "Algorithm");
            match (kind, master, osp) {
                ("org.openmodelica", Some(master), _) => {
                    step = xml::number(f, &master, "stepSize")?.map(|h| (h, origin(f, &master)));
                }
                ("com.opensimulationplatform", _, Some(algorithm)) => {
                    for a in elements(algorithm) {
                        if a.tag_name().name() != "FixedStepAlgorithm" {
                            return Err(SspError::at(
                                origin(f, &a),
                                format!(
                                    "OSP algorithm <{}> is not supported: the bench steps at a fixed step (osp:FixedStepAlgorithm)",
                                    a.tag_name().name()
                                ),
                            ));
                        }
                        let h = xml::number(f, &a, "baseStepSize")?.ok_or_else(|| {
                            SspError::at(
                                origin(f, &a),
                                "<osp:FixedStepAlgorithm> has no 'baseStepSize'",
                            )
                        })?;
                        step = Some((h, origin(f, &a)));
                    }
                }
                _ => self.notes.push((
                    origin(f, &annotation),
                    format!("annotation of type '{kind}' is not used by the bench"),
                )),
            }
        }
        Ok(step)
    }
}

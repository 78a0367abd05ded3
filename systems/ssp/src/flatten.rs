//! A system with its nested systems as one flat list of components, named by their path
//! below the top system (`SuT.mass`); every connection traced through the systems'
//! connectors to the component output that feeds it, its transformations and unit
//! conversions composed into one linear map in SI (or one table of values, for the
//! mapping transformations); every parameter binding resolved to
//! the component variables it sets.
//!
//! Precedence of parameters: a component's own bindings first, then those of the systems
//! around it from the innermost out, each in the order written; a later value wins, so the
//! integrator's outer system has the last word.

use std::collections::HashSet;

use scenario::{Linear, Origin, Transform, ValueMap};

use crate::error::SspError;
use crate::parameters::{Binding, Value};
use crate::ssd::{
    Component, Connection, ConnectorKind, Element, Implementation, Media, Ssd, System,
    Transformation,
};
use crate::transformation::MapKind;

#[derive(Debug, Clone)]
pub struct Flat {
    pub components: Vec<FlatComponent>,
    pub connections: Vec<FlatConnection>,
    /// Systems' output connectors, logged under their system's name (`SuT.y`), with the
    /// component output each one is.
    pub aliases: Vec<Alias>,
    pub notes: Vec<(Origin, String)>,
}

#[derive(Debug, Clone)]
pub struct Alias {
    pub name: String,
    pub signal: (String, String),
    pub at: Origin,
}

#[derive(Debug, Clone)]
pub struct FlatComponent {
    pub name: String,
    pub at: Origin,
    /// The file in the package: an FMU, or a CSV table.
    pub source: String,
    pub source_at: Origin,
    pub media: Media,
    pub implementation: Implementation,
    /// A CSV table's output connectors: the columns it plays.
    pub columns: Vec<String>,
    /// The values its bindings give, by variable, in the order first set.
    pub values: Vec<Assigned>,
}

#[derive(Debug, Clone)]
pub struct Assigned {
    pub variable: String,
    pub value: Value,
    pub at: Origin,
    /// The connector's kind when the SSD declares the variable as one.
    pub kind: Option<ConnectorKind>,
}

#[derive(Debug, Clone)]
pub struct FlatConnection {
    pub from: (String, String),
    pub to: (String, String),
    pub transform: Transform,
    pub at: Origin,
}

/// A connector by the path of its element below the top system (empty: the top system's
/// own) and its name.
type Node = (Vec<String>, String);

struct Edge<'s> {
    start: Node,
    end: Node,
    connection: &'s Connection,
}

pub fn flatten(ssd: &Ssd) -> Result<Flat, SspError> {
    let mut components: Vec<(Vec<String>, &Component)> = Vec::new();
    let mut systems: Vec<(Vec<String>, &System)> = Vec::new();
    collect(&ssd.system, Vec::new(), &mut components, &mut systems);
    let mut edges = Vec::new();
    for (path, system) in &systems {
        for c in &system.connections {
            let node = |element: &Option<String>, connector: &str| -> Node {
                let mut p = path.clone();
                p.extend(element.iter().cloned());
                (p, connector.to_string())
            };
            let mut start = node(&c.start_element, &c.start_connector);
            let mut end = node(&c.end_element, &c.end_connector);
            // Written from the input to the output: the data flows the other way.
            let kind_of = |n: &Node| connector_kind(&components, n);
            if kind_of(&start) == Some(ConnectorKind::Input)
                || kind_of(&end) == Some(ConnectorKind::Output)
            {
                std::mem::swap(&mut start, &mut end);
            }
            for (n, element) in [(&start, &c.start_element), (&end, &c.end_element)] {
                if element.is_some() && !is_element(&components, &systems, &n.0) {
                    return Err(SspError::at(
                        c.at,
                        format!(
                            "the connection names element '{}', which system '{}' does not have",
                            element.as_deref().unwrap_or(""),
                            shown(path, &system.name)
                        ),
                    ));
                }
            }
            edges.push(Edge {
                start,
                end,
                connection: c,
            });
        }
    }
    let is_component = |p: &[String]| components.iter().any(|(cp, _)| cp == p);
    let mut aliases = Vec::new();
    let mut notes = Vec::new();
    for (path, system) in &systems {
        for connector in system
            .connectors
            .iter()
            .filter(|c| c.kind == ConnectorKind::Output)
        {
            let name = format!("{}.{}", shown(path, &system.name), connector.name);
            let mut node = &(path.clone(), connector.name.clone());
            let mut identity = true;
            for _ in 0..=edges.len() {
                if is_component(&node.0) {
                    break;
                }
                let Some(feeding) = edges.iter().find(|e| &e.end == node) else {
                    break;
                };
                identity &= edge_transform(ssd, &components, feeding)?.is_identity();
                node = &feeding.start;
            }
            match (is_component(&node.0), identity) {
                (true, true) => aliases.push(Alias {
                    name,
                    signal: (node.0.join("."), node.1.clone()),
                    at: connector.at,
                }),
                (true, false) => notes.push((
                    connector.at,
                    format!("system connector '{name}' is fed through a transformation: it is not logged under its own name"),
                )),
                (false, _) => {}
            }
        }
    }
    let mut connections = Vec::new();
    for edge in edges.iter().filter(|e| is_component(&e.end.0)) {
        let mut transform = edge_transform(ssd, &components, edge)?;
        let mut start = &edge.start;
        let mut hops = 0;
        // Back through system connectors until a component's output.
        while !is_component(&start.0) {
            let Some(feeding) = edges.iter().find(|e| &e.end == start) else {
                break;
            };
            hops += 1;
            if hops > edges.len() {
                return Err(SspError::at(
                    edge.connection.at,
                    "the connection is part of a loop of system connectors",
                ));
            }
            let first = edge_transform(ssd, &components, feeding)?;
            transform = after(transform, first, edge.connection.at)?;
            start = &feeding.start;
        }
        if !is_component(&start.0) {
            // Fed from the top system's input (or a parameter connector): no signal.
            continue;
        }
        let from = (start.0.join("."), start.1.clone());
        let to = (edge.end.0.join("."), edge.end.1.clone());
        // The map is named by the connection it ends up as (its messages name that).
        if let Transform::Map { map } = &mut transform {
            map.connection = format!("{}.{} -> {}.{}", from.0, from.1, to.0, to.1);
        }
        connections.push(FlatConnection {
            from,
            to,
            transform,
            at: edge.connection.at,
        });
    }
    let mut flat: Vec<FlatComponent> = components
        .iter()
        .map(|(path, c)| FlatComponent {
            name: path.join("."),
            at: c.at,
            source: c.source.clone(),
            source_at: c.source_at,
            media: c.media,
            implementation: c.implementation,
            columns: c
                .connectors
                .iter()
                .filter(|k| k.kind == ConnectorKind::Output)
                .map(|k| k.name.clone())
                .collect(),
            values: Vec::new(),
        })
        .collect();
    // Bindings: the components' own, then the systems' from the innermost out.
    for (i, (_, component)) in components.iter().enumerate() {
        for binding in &component.bindings {
            for (name, value, at) in bound(binding)? {
                assign(&mut flat[i], component, &name, value, at);
            }
        }
    }
    let mut by_depth: Vec<&(Vec<String>, &System)> = systems.iter().collect();
    by_depth.sort_by_key(|(path, _)| std::cmp::Reverse(path.len()));
    for (path, system) in by_depth {
        for binding in &system.bindings {
            for (name, value, at) in bound(binding)? {
                let target = resolve_parameter(&components, &edges, path, system, &name);
                match target {
                    Some(targets) => {
                        for (i, variable) in targets {
                            assign(&mut flat[i], components[i].1, &variable, value.clone(), at);
                        }
                    }
                    None => {
                        return Err(SspError::at(
                            at,
                            format!(
                                "parameter '{name}' (bound to system '{}' from {}) names no connector of it nor a variable of a component in it",
                                shown(path, &system.name),
                                binding.from
                            ),
                        ))
                    }
                }
            }
        }
    }
    for (c, (_, component)) in flat.iter().zip(&components) {
        if c.media == Media::Csv {
            csv_table(c, component)?;
        }
    }
    Ok(Flat {
        components: flat,
        connections,
        aliases,
        notes,
    })
}

fn shown(path: &[String], name: &str) -> String {
    if path.is_empty() {
        name.to_string()
    } else {
        path.join(".")
    }
}

fn collect<'s>(
    system: &'s System,
    path: Vec<String>,
    components: &mut Vec<(Vec<String>, &'s Component)>,
    systems: &mut Vec<(Vec<String>, &'s System)>,
) {
    systems.push((path.clone(), system));
    for element in &system.elements {
        let mut p = path.clone();
        p.push(element.name().to_string());
        match element {
            Element::Component(c) => components.push((p, c)),
            Element::System(s) => collect(s, p, components, systems),
        }
    }
}

fn is_element(
    components: &[(Vec<String>, &Component)],
    systems: &[(Vec<String>, &System)],
    path: &[String],
) -> bool {
    components.iter().any(|(p, _)| p == path) || systems.iter().any(|(p, _)| p == path)
}

fn connector_kind(components: &[(Vec<String>, &Component)], node: &Node) -> Option<ConnectorKind> {
    let (_, c) = components.iter().find(|(p, _)| *p == node.0)?;
    c.connectors
        .iter()
        .find(|k| k.name == node.1)
        .map(|k| k.kind)
}

fn connector_unit<'a>(components: &'a [(Vec<String>, &Component)], node: &Node) -> Option<&'a str> {
    let (_, c) = components.iter().find(|(p, _)| *p == node.0)?;
    c.connectors
        .iter()
        .find(|k| k.name == node.1)
        .and_then(|k| k.unit.as_deref())
}

/// A CSV table plays the columns its output connectors name; it has nothing to set.
fn csv_table(flat: &FlatComponent, component: &Component) -> Result<(), SspError> {
    if let Some(k) = component
        .connectors
        .iter()
        .find(|k| k.kind != ConnectorKind::Output)
    {
        return Err(SspError::at(
            k.at,
            format!(
                "connector '{}' of the CSV table '{}': a table has output connectors only (its columns)",
                k.name, flat.name
            ),
        ));
    }
    if flat.columns.is_empty() {
        return Err(SspError::at(
            component.at,
            format!(
                "the CSV table '{}' declares no output connectors: they name the columns it plays",
                flat.name
            ),
        ));
    }
    if let Some(value) = flat.values.first() {
        return Err(SspError::at(
            value.at,
            format!(
                "'{}' is bound to the CSV table '{}', which has no parameters",
                value.variable, flat.name
            ),
        ));
    }
    Ok(())
}

/// An enumeration mapping as the integers the bench carries: each source item's number
/// to its target item's, by the connectors' `<ssd:Enumerations>` types.
fn enumeration_map(
    ssd: &Ssd,
    components: &[(Vec<String>, &Component)],
    edge: &Edge,
    entries: &[(String, String)],
) -> Result<ValueMap, SspError> {
    let at = edge.connection.at;
    let items = |node: &Node, end: &str| {
        let connector = components
            .iter()
            .find(|(p, _)| *p == node.0)
            .and_then(|(_, c)| c.connectors.iter().find(|k| k.name == node.1));
        let Some(name) = connector.and_then(|k| k.enumeration.as_deref()) else {
            return Err(SspError::at(
                at,
                format!(
                    "an <EnumerationMappingTransformation> needs its {end} connector '{}' typed as an enumeration of the SSD's <ssd:Enumerations> (<ssc:Enumeration name=\"…\"/>)",
                    node.1
                ),
            ));
        };
        ssd.enumerations
            .iter()
            .find(|e| e.name == name)
            .map(|e| &e.items)
            .ok_or_else(|| {
                SspError::at(
                    at,
                    format!("the enumeration '{name}' of connector '{}' is not among the SSD's <ssd:Enumerations>", node.1),
                )
            })
    };
    let (from, to) = (items(&edge.start, "start")?, items(&edge.end, "end")?);
    let number = |items: &[(String, i64)], item: &str, of: &str| {
        items
            .iter()
            .find(|(n, _)| n == item)
            .map(|(_, v)| *v as f64)
            .ok_or_else(|| {
                SspError::at(
                    at,
                    format!("'{item}' is no item of the {of} connector's enumeration"),
                )
            })
    };
    let mut numbers = Vec::with_capacity(entries.len());
    for (source, target) in entries {
        numbers.push([number(from, source, "start")?, number(to, target, "end")?]);
    }
    ValueMap::new(String::new(), numbers)
        .map_err(|v| SspError::at(at, format!("the value {v} is mapped twice")))
}

/// `value_SI = factor · value + offset` of a unit: the SSD's definition, else the
/// bench's reading of its symbol.
fn unit_in_si(ssd: &Ssd, unit: &str, at: Origin) -> Result<(f64, f64), SspError> {
    if let Some(d) = ssd.units.iter().find(|u| u.name == unit) {
        return Ok((d.factor, d.offset));
    }
    cosim::base_units::parse(unit)
        .map(|u| (u.factor, 0.0))
        .map_err(|_| {
            SspError::at(
                at,
                format!("unit '{unit}' is neither defined in the SSD's <ssd:Units> nor known to the bench"),
            )
        })
}

/// What one connection does to a value in SI. Values inside the bench are SI, so a plain
/// connection hands them on; a transformation works on the values in the connectors'
/// units (as the FMUs see them), and so does a connection whose unit conversion is
/// suppressed (the number passes as it is, whatever the units).
/// A mapping (integers, booleans) acts on the numbers as they are: such connectors have
/// no unit.
fn edge_transform(
    ssd: &Ssd,
    components: &[(Vec<String>, &Component)],
    edge: &Edge,
) -> Result<Transform, SspError> {
    let c = edge.connection;
    let (a, b) = match &c.transformation {
        Transformation::Linear { factor, offset } => (*factor, *offset),
        Transformation::None if c.suppress_unit_conversion => (1.0, 0.0),
        Transformation::None => return Ok(Transform::IDENTITY),
        Transformation::Map { entries, .. } => {
            // Named once the connection is traced to its ends.
            let map = ValueMap::new(String::new(), entries.clone())
                .map_err(|v| SspError::at(c.at, format!("the value {v} is mapped twice")))?;
            return Ok(Transform::Map { map });
        }
        Transformation::EnumerationMap(entries) => {
            let map = enumeration_map(ssd, components, edge, entries)?;
            return Ok(Transform::Map { map });
        }
    };
    let unit = |node: &Node| match connector_unit(components, node) {
        Some(u) => unit_in_si(ssd, u, c.at),
        None => Ok((1.0, 0.0)),
    };
    let (fs, os) = unit(&edge.start)?;
    let (fd, od) = unit(&edge.end)?;
    // dst_SI = fd · (a · (src_SI − os) / fs + b) + od
    let linear = Linear {
        factor: fd * a / fs,
        offset: fd * (b - a * os / fs) + od,
    };
    if !(linear.factor.is_finite() && linear.offset.is_finite()) {
        return Err(SspError::at(
            c.at,
            "the connection's transformation is not finite",
        ));
    }
    Ok(Transform::Linear(linear))
}

/// `later` after `first`: what a chain of two connections through a system connector
/// does. A map after a linear map would need the linear one inverted (inexactly), so it
/// is refused.
fn after(later: Transform, first: Transform, at: Origin) -> Result<Transform, SspError> {
    Ok(match (later, first) {
        (Transform::Linear(l2), Transform::Linear(l1)) => Transform::Linear(l2.after(l1)),
        (Transform::Linear(l2), Transform::Map { map }) => {
            let entries = map.entries.iter().map(|&[s, t]| [s, l2.apply(t)]).collect();
            // The sources are those of `map`: still sorted and distinct.
            Transform::Map {
                map: ValueMap {
                    connection: map.connection,
                    entries,
                },
            }
        }
        (later @ Transform::Map { .. }, Transform::Linear(l1)) if l1.is_identity() => later,
        (Transform::Map { .. }, Transform::Linear(_)) => {
            return Err(SspError::at(
                at,
                "a mapping transformation fed through a linear transformation or a unit conversion is not supported",
            ))
        }
        (Transform::Map { map: m2 }, Transform::Map { map: m1 }) => {
            // A value the second map lacks stays out: the chain does not map it either.
            let entries = m1
                .entries
                .iter()
                .filter_map(|&[s, t]| m2.get(t).map(|u| [s, u]))
                .collect::<Vec<_>>();
            if entries.is_empty() {
                return Err(SspError::at(
                    at,
                    "the mappings chained through system connectors map no value through",
                ));
            }
            Transform::Map {
                map: ValueMap {
                    connection: m1.connection,
                    entries,
                },
            }
        }
    })
}

/// A binding's values with the prefix put before their names, then the mapping applied:
/// (name, value, where the value was written).
fn bound(binding: &Binding) -> Result<Vec<(String, Value, Origin)>, SspError> {
    binding
        .values
        .iter()
        .map(|p| {
            // The prefix comes first, then the mapping (SSP 1.0, ParameterBinding/prefix).
            let name = format!("{}{}", binding.prefix, p.name);
            Ok(match binding.mapping.iter().find(|m| m.source == name) {
                Some(m) => {
                    let value = transformed(&p.value, &m.transformation)
                        .map_err(|e| SspError::at(m.at, format!("the mapping of '{name}': {e}")))?;
                    (m.target.clone(), value, p.at)
                }
                None => (name, p.value.clone(), p.at),
            })
        })
        .collect()
}

/// A parameter's value through a mapping's transformation. A mapping table applies to
/// the values of its type; a value it does not list is refused.
fn transformed(value: &Value, transformation: &Transformation) -> Result<Value, String> {
    let unlisted = |shown: String| format!("the value {shown} is not in its mapping");
    Ok(match (value, transformation) {
        (Value::Real { value, unit }, Transformation::Linear { factor, offset }) => Value::Real {
            value: factor * value + offset,
            unit: unit.clone(),
        },
        (Value::Integer(i), Transformation::Linear { factor, offset }) => Value::Real {
            value: factor * (*i as f64) + offset,
            unit: None,
        },
        (
            Value::Integer(i),
            Transformation::Map {
                kind: MapKind::Integer,
                entries,
            },
        ) => match entries.iter().find(|[s, _]| *s == *i as f64) {
            Some(&[_, t]) => Value::Integer(t as i64),
            None => return Err(unlisted(i.to_string())),
        },
        (
            Value::Boolean(b),
            Transformation::Map {
                kind: MapKind::Boolean,
                entries,
            },
        ) => match entries.iter().find(|[s, _]| *s == f64::from(u8::from(*b))) {
            Some(&[_, t]) => Value::Boolean(t != 0.0),
            None => return Err(unlisted(b.to_string())),
        },
        (Value::Enumeration(name), Transformation::EnumerationMap(entries)) => {
            match entries.iter().find(|(s, _)| s == name) {
                Some((_, t)) => Value::Enumeration(t.clone()),
                None => return Err(unlisted(format!("'{name}'"))),
            }
        }
        (v, Transformation::None) => v.clone(),
        (v, t) => {
            let what = match t {
                Transformation::Linear { .. } => "LinearTransformation",
                Transformation::Map { kind, .. } => kind.element(),
                Transformation::EnumerationMap(_) => "EnumerationMappingTransformation",
                Transformation::None => "",
            };
            return Err(format!("a <{what}> does not apply to {}", v.kind()));
        }
    })
}

fn assign(flat: &mut FlatComponent, component: &Component, name: &str, value: Value, at: Origin) {
    let kind = component
        .connectors
        .iter()
        .find(|c| c.name == name)
        .map(|c| c.kind);
    match flat.values.iter_mut().find(|a| a.variable == name) {
        Some(existing) => {
            existing.value = value;
            existing.at = at;
        }
        None => flat.values.push(Assigned {
            variable: name.to_string(),
            value,
            at,
            kind,
        }),
    }
}

/// The component variables a system's parameter `name` sets: `Element.variable` (also
/// through nested systems, `Sub.Element.variable`), or a parameter connector of the
/// system and whatever its connections feed.
fn resolve_parameter(
    components: &[(Vec<String>, &Component)],
    edges: &[Edge],
    path: &[String],
    system: &System,
    name: &str,
) -> Option<Vec<(usize, String)>> {
    // The longest component path inside this system that the name starts with.
    let best = components
        .iter()
        .enumerate()
        .filter(|(_, (p, _))| p.len() > path.len() && p.starts_with(path))
        .filter_map(|(i, (p, _))| {
            let relative = p[path.len()..].join(".");
            let rest = name.strip_prefix(&relative)?.strip_prefix('.')?;
            Some((relative.len(), i, rest.to_string()))
        })
        .max_by_key(|(len, _, _)| *len);
    if let Some((_, i, variable)) = best {
        return Some(vec![(i, variable)]);
    }
    if !system.connectors.iter().any(|c| c.name == name) {
        return None;
    }
    // A parameter connector of the system: what its connections lead to.
    let mut targets = Vec::new();
    let mut frontier: Vec<Node> = vec![(path.to_vec(), name.to_string())];
    let mut visited: HashSet<Node> = HashSet::new();
    while let Some(node) = frontier.pop() {
        if !visited.insert(node.clone()) {
            continue;
        }
        for edge in edges.iter().filter(|e| e.start == node) {
            match components.iter().position(|(p, _)| *p == edge.end.0) {
                Some(i) => targets.push((i, edge.end.1.clone())),
                None => frontier.push(edge.end.clone()),
            }
        }
    }
    Some(targets)
}

//! The `[components.<name>]` tables: kind, parameters (with units) and start values.

use cosim::units::{self, KEY_SUFFIXES};
use cosim::{Causality, Value, Variable, VariableType};

use crate::context::{join, Context};
use crate::document::{Entry, Item, Node, Origin};
use crate::kinds;
use crate::model::{ComponentSpec, Hosting};
use crate::plan::InputSource;

/// A component being validated: its spec and where it was written.
pub struct Resolved {
    pub spec: ComponentSpec,
    pub origin: Origin,
    /// Per input: whether it has a value without a connection (a default or a start).
    pub input_has_value: Vec<bool>,
    /// Per input: whether a connection feeds it.
    pub input_connected: Vec<bool>,
    /// The parameters the config set (itself or through `parameters_from`).
    given: Vec<String>,
    /// `parameters_from = "plant"`: the component whose given parameters this one shares.
    parameters_from: Option<(String, Origin)>,
    /// Whether reading the table found errors (then the dry set-up is skipped).
    faulty: bool,
    /// Where `host` was written, checked against `[hosts]` once they are all read.
    pub host_origin: Option<Origin>,
    /// `K_us_lin = "plant.K_us"`: parameters that take another component's (calculated)
    /// parameter, resolved once that component is set up.
    references: Vec<Reference>,
}

/// A real parameter written as `"<component>.<variable>"`: it takes the value of the
/// other component's calculated parameter (its design result, known after its dry
/// set-up) or parameter, in the same SI unit.
#[derive(Debug, Clone)]
struct Reference {
    /// This component's parameter.
    parameter: String,
    component: String,
    variable: String,
    /// The alias factor of the key that named the parameter (`C_f_axle`: 0.5).
    factor: f64,
    origin: Origin,
    key: String,
}

const START: &str = "start";
/// The name the transport gives the orchestrator's own services.
const RESERVED: &str = transport::wiring::MASTER;
const KIND: &str = "kind";
/// `hosting = "in-process"`: where this component runs, if not where the run's others do.
const HOSTING: &str = "hosting";
const PARAMETERS_FROM: &str = "parameters_from";
/// `host = "NAME"`: the `[hosts.NAME]` whose agent runs this component.
const HOST: &str = "host";
/// `host = "local"`: this machine (so that `--set` can bring a remote component back).
pub const LOCAL_HOST: &str = "local";

pub fn read(cx: &mut Context, entry: Option<&Entry>) -> Vec<Resolved> {
    let Some(entry) = entry else {
        cx.errors.push(crate::error::ConfigError::new(
            None,
            "components",
            "no [components.<name>] table: a scenario needs at least one component",
        ));
        return Vec::new();
    };
    let Some(table) = cx.table(entry, "components") else {
        return Vec::new();
    };
    // `components = {}` runs nothing, as a missing table would.
    if table.entries.is_empty() {
        cx.error(
            entry.key_origin,
            "components",
            "has no component: a scenario needs at least one [components.<name>] table",
        );
        return Vec::new();
    }
    let mut components: Vec<Resolved> = table
        .entries
        .iter()
        .filter_map(|e| read_component(cx, e))
        .collect();
    cx.index_components(components.iter().map(|c| c.spec.name.as_str()));
    share_parameters(cx, &mut components);
    // A component is set up after the components whose parameters it takes: level by
    // level, each in the order written (Kahn's algorithm, linear in the references).
    let n = components.len();
    let mut waiting_on = vec![0usize; n];
    let mut waited_by: Vec<Vec<usize>> = vec![Vec::new(); n];
    for (i, c) in components.iter().enumerate() {
        let mut sources: Vec<usize> = c
            .references
            .iter()
            .filter_map(|r| cx.component(&r.component))
            .filter(|&j| j != i)
            .collect();
        sources.sort_unstable();
        sources.dedup();
        waiting_on[i] = sources.len();
        for j in sources {
            waited_by[j].push(i);
        }
    }
    let mut done = vec![false; n];
    let mut ready: Vec<usize> = (0..n).filter(|&i| waiting_on[i] == 0).collect();
    while !ready.is_empty() {
        let mut next = Vec::new();
        for &i in &ready {
            resolve_references(cx, &mut components, i);
            finish(cx, &mut components[i]);
            done[i] = true;
            for &d in &waited_by[i] {
                waiting_on[d] -= 1;
                if waiting_on[d] == 0 {
                    next.push(d);
                }
            }
        }
        next.sort_unstable();
        ready = next;
    }
    let mut reported: std::collections::HashSet<Origin> = std::collections::HashSet::new();
    for (i, c) in components.iter().enumerate().filter(|(i, _)| !done[*i]) {
        for r in &c.references {
            if !reported.insert(r.origin) {
                continue;
            }
            let message = format!(
                "'{}' cannot take {}.{}: '{}' waits for a parameter that depends on '{}' in turn (a cycle)",
                components[i].spec.name, r.component, r.variable, r.component, components[i].spec.name
            );
            cx.error(r.origin, &r.key, message);
        }
    }
    components
}

/// Gives component `i` the values its [`Reference`]s name, from components set up before.
fn resolve_references(cx: &mut Context, components: &mut [Resolved], i: usize) {
    let references = components[i].references.clone();
    for r in references {
        let value = reference_value(cx, components, i, &r);
        match value {
            Some(x) => {
                let var = components[i]
                    .spec
                    .description
                    .variable(&r.parameter)
                    .expect("a reference names a declared parameter");
                if let Some(why) = var.out_of_range(x) {
                    cx.error(
                        r.origin,
                        &r.key,
                        format!("{why} (from {}.{})", r.component, r.variable),
                    );
                    components[i].faulty = true;
                } else {
                    components[i]
                        .spec
                        .parameters
                        .set(r.parameter.as_str(), Value::Real(x));
                }
            }
            None => components[i].faulty = true,
        }
    }
}

/// The value a reference takes, or `None` after an error (or when the other component's
/// own errors left it without one).
fn reference_value(
    cx: &mut Context,
    components: &[Resolved],
    i: usize,
    r: &Reference,
) -> Option<f64> {
    let var_unit = components[i]
        .spec
        .description
        .variable(&r.parameter)?
        .unit
        .clone();
    let Some(j) = cx.component(&r.component) else {
        let names = crate::context::listed(components.iter().map(|c| c.spec.name.as_str()));
        cx.error(
            r.origin,
            &r.key,
            format!(
                "no component '{}' (the components are: {names})",
                r.component
            ),
        );
        return None;
    };
    if j == i {
        cx.error(
            r.origin,
            &r.key,
            "a parameter cannot take another parameter of its own component",
        );
        return None;
    }
    let source = &components[j];
    let constants = |c: &Resolved| {
        c.spec
            .description
            .variables
            .iter()
            .filter(|v| {
                v.ty == VariableType::Real
                    && matches!(
                        v.causality,
                        Causality::Parameter | Causality::CalculatedParameter
                    )
            })
            .map(|v| v.name.clone())
            .collect::<Vec<_>>()
            .join(", ")
    };
    let Some(v) = source
        .spec
        .description
        .variable(&r.variable)
        .filter(|v| v.ty == VariableType::Real)
        .filter(|v| {
            matches!(
                v.causality,
                Causality::Parameter | Causality::CalculatedParameter
            )
        })
    else {
        let message = format!(
            "'{}' has no real parameter or calculated parameter '{}' (it has: {})",
            r.component,
            r.variable,
            constants(source)
        );
        cx.error(r.origin, &r.key, message);
        return None;
    };
    if v.unit != var_unit {
        let message = format!(
            "{}.{} is in {}, '{}' in {}: a parameter takes one of the same unit",
            r.component, r.variable, v.unit, r.parameter, var_unit
        );
        cx.error(r.origin, &r.key, message);
        return None;
    }
    let x = if v.causality == Causality::Parameter {
        match source.spec.parameters.get(&v.name) {
            Some(Value::Real(x)) if !x.is_nan() => Some(*x),
            _ => {
                let message = format!("{}.{} is not set", r.component, r.variable);
                cx.error(r.origin, &r.key, message);
                return None;
            }
        }
    } else if !source.spec.kind.checked_in_orchestrator() {
        let message = format!(
            "{}.{} has no value before the run (a calculated parameter is known from the component's set-up in the orchestrator, which {}'s is not)",
            r.component,
            r.variable,
            source.spec.kind.label()
        );
        cx.error(r.origin, &r.key, message);
        return None;
    } else {
        // Empty when the source's own errors stopped its set-up (they are reported).
        source
            .spec
            .calculated
            .iter()
            .find(|(name, _)| *name == v.name)
            .map(|(_, x)| *x)
    };
    x.map(|x| x * r.factor)
}

/// `parameters_from = "plant"`: a component takes every parameter the named component was
/// given that it declares too (same name and unit) and does not set itself — a
/// model-based controller shares its plant's vehicle parameters this way.
fn share_parameters(cx: &mut Context, components: &mut [Resolved]) {
    for i in 0..components.len() {
        let Some((source, origin)) = components[i].parameters_from.clone() else {
            continue;
        };
        let key = join(
            &join("components", &components[i].spec.name),
            PARAMETERS_FROM,
        );
        let Some(j) = cx.component(&source) else {
            cx.error(
                origin,
                &key,
                format!("no component '{source}' to take parameters from"),
            );
            components[i].faulty = true;
            continue;
        };
        if j == i || components[j].parameters_from.is_some() {
            let message = format!(
                "'{source}' must be another component that does not itself use parameters_from"
            );
            cx.error(origin, &key, message);
            components[i].faulty = true;
            continue;
        }
        // An FMU's parameters are given by the FMU itself too: its start values are the
        // values it was made with (an exported plant's are the plant's).
        let from_fmu = components[j].spec.description.role == cosim::Role::Fmu;
        let shared: Vec<(String, Value)> = components[i]
            .spec
            .description
            .with_causality(Causality::Parameter)
            .filter(|v| !components[i].given.contains(&v.name))
            .filter_map(|v| {
                let theirs = components[j].spec.description.variable(&v.name)?;
                let same = theirs.causality == Causality::Parameter
                    && theirs.unit == v.unit
                    && theirs.ty == v.ty;
                let referenced = components[j]
                    .references
                    .iter()
                    .any(|r| r.parameter == v.name);
                // (NaN: an optional parameter the FMU was made without.)
                let fmu_start = theirs
                    .start
                    .clone()
                    .filter(|s| from_fmu && !matches!(s, Value::Real(x) if x.is_nan()));
                let given = components[j].given.contains(&v.name) || fmu_start.is_some();
                let value = components[j]
                    .spec
                    .parameters
                    .get(&v.name)
                    .cloned()
                    .or_else(|| referenced.then_some(Value::Real(f64::NAN)))
                    .or(fmu_start)?;
                (same && given).then(|| (v.name.clone(), value))
            })
            .collect();
        // A shared parameter that the source takes from another component is taken
        // from there too.
        let references: Vec<Reference> = components[j]
            .references
            .iter()
            .filter(|r| shared.iter().any(|(name, _)| *name == r.parameter))
            .cloned()
            .collect();
        for (name, value) in shared {
            components[i].spec.parameters.set(name.as_str(), value);
            components[i].given.push(name);
        }
        components[i].references.extend(references);
    }
}

/// Reports parameters left unset and, if all is well, lets the component check its
/// parameters in a dry set-up (which also yields its calculated parameters).
fn finish(cx: &mut Context, c: &mut Resolved) {
    let path = join("components", &c.spec.name);
    let errors_before = cx.errors.len();
    for v in c.spec.description.with_causality(Causality::Parameter) {
        if v.is_required() && !c.given.contains(&v.name) {
            let message = format!(
                "parameter '{}' [{}] ({}) is not set",
                v.name, v.unit, v.description
            );
            cx.error(c.origin, &path, message);
        }
    }
    if c.faulty || cx.errors.len() != errors_before {
        return;
    }
    if !c.spec.kind.checked_in_orchestrator() {
        return;
    }
    let mut component = c.spec.kind.instantiate(&c.spec.name);
    match component.set_parameters(&c.spec.parameters) {
        Ok(()) => c.spec.calculated = component.calculated_parameters(),
        Err(e) => {
            let message = format!("{} refuses its parameters: {e}", c.spec.kind.label());
            cx.error(c.origin, &path, message);
        }
    }
}

/// A name of letters, digits and '_' (not first a digit), or such names joined by dots:
/// a component of a nested system is named by its path (`SuT.mass`).
fn valid_name(name: &str) -> bool {
    let valid_part = |part: &str| {
        let mut chars = part.chars();
        chars
            .next()
            .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
            && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
    };
    name.split('.').all(valid_part) && name.len() <= 32
}

fn read_component(cx: &mut Context, entry: &Entry) -> Option<Resolved> {
    let name = entry.key.as_str();
    let path = join("components", name);
    let table = cx.table(entry, &path)?;
    let errors_before = cx.errors.len();
    if !valid_name(name) {
        let message =
            "a component name is a letter or '_' followed by letters, digits or '_', or such names joined by dots (a nested system's path), at most 32 characters";
        cx.error(entry.key_origin, &path, message);
    } else if name == RESERVED {
        let message = format!("'{RESERVED}' is the orchestrator's name (its services are {RESERVED}/…): name the component otherwise");
        cx.error(entry.key_origin, &path, message);
    }
    let Some(kind_entry) = table.get(KIND) else {
        cx.error(
            entry.key_origin,
            &path,
            format!(
                "'kind' is missing; known kinds: {}",
                kinds::names().join(", ")
            ),
        );
        return None;
    };
    let kind_name = cx.string(&kind_entry.item, &join(&path, KIND))?;
    let Some(provider) = kinds::find(kind_name) else {
        let known = kinds::names();
        let message = format!(
            "unknown component kind '{kind_name}'; known kinds: {}{}",
            known.join(", "),
            crate::suggest::did_you_mean(kind_name, known.iter().map(String::as_str))
        );
        cx.error(kind_entry.item.origin, &join(&path, KIND), message);
        return None;
    };
    let kind = provider.read(kind_name, cx, table, entry, &path)?;
    let kind_keys = provider.keys();
    let kind_label = kind.label();
    let description = kind.description().clone();
    let mut parameters = description.default_parameters();
    let inputs: Vec<&Variable> = description.inputs().collect();
    let mut input_starts: Vec<f64> = inputs
        .iter()
        .map(|v| real_start(v).unwrap_or(0.0))
        .collect();
    let mut input_has_value: Vec<bool> = inputs.iter().map(|v| v.start.is_some()).collect();
    let mut given: Vec<String> = Vec::new();
    // The file that set each of `given` (a later file's spelling replaces a base's).
    let mut given_in: Vec<usize> = Vec::new();
    let mut parameters_from = None;
    let mut references: Vec<Reference> = Vec::new();
    let mut hosting = None;
    let mut host: Option<(String, Origin)> = None;

    let entries = expand_arrays(cx, &description.variables, &path, &table.entries);
    for e in &entries {
        let key = join(&path, &e.key);
        match e.key.as_str() {
            KIND => {}
            k if kind_keys.contains(&k) => {}
            HOSTING => {
                hosting = cx.hosting_at(&e.item, &key);
                if hosting == Some(Hosting::InProcess) && !kind.runs_in_orchestrator() {
                    let message = format!(
                        "{kind_label} runs only in a process of its own: it cannot be hosted in-process"
                    );
                    cx.error(e.item.origin, &key, message);
                }
            }
            HOST => {
                if let Some(text) = cx.string(&e.item, &key) {
                    host = Some((text.to_string(), e.item.origin));
                }
            }
            PARAMETERS_FROM => {
                if let Some(source) = cx.string(&e.item, &key) {
                    parameters_from = Some((source.to_string(), e.item.origin));
                }
            }
            START => {
                let Some(starts) = cx.table(e, &key) else {
                    continue;
                };
                let start_path = join(&path, START);
                let starts =
                    expand_arrays(cx, &description.variables, &start_path, &starts.entries);
                for s in &starts {
                    let key = join(&start_path, &s.key);
                    let Some((var, unit, factor)) = resolve_key(&description.variables, &s.key)
                    else {
                        let message = format!(
                            "'{}' has no variable '{}'{}{}",
                            name,
                            s.key,
                            listing(&description.variables, is_startable),
                            suggestion(&description.variables, &s.key, is_startable)
                        );
                        cx.error(s.key_origin, &key, message);
                        continue;
                    };
                    if !is_startable(var) {
                        let message = format!(
                            "'{}' is {} of {}; only inputs and states take a start value",
                            var.name,
                            var.causality.with_article(),
                            kind_label
                        );
                        cx.error(s.key_origin, &key, message);
                        continue;
                    }
                    let value = match &s.item.node {
                        Node::Str(text) if !var.labels.is_empty() => {
                            labelled_value(cx, var, text, s.item.origin, &key)
                        }
                        _ => convert(cx, var, &s.item, &key, unit, factor),
                    };
                    let Some(Value::Real(x)) = value else {
                        continue;
                    };
                    let why = if x.is_finite() {
                        var.out_of_range(x)
                    } else {
                        Some(format!(
                            "the start value of {} must be finite, got {x}",
                            var.name
                        ))
                    };
                    if let Some(why) = why {
                        cx.error(s.item.origin, &key, why);
                        continue;
                    }
                    if var.causality == Causality::Input {
                        let i = description.input_index(&var.name).expect("input listed");
                        input_starts[i] = x;
                        input_has_value[i] = true;
                    } else {
                        parameters.set(var.name.as_str(), Value::Real(x));
                    }
                }
            }
            other => {
                let Some((var, unit, factor)) = resolve_key(&description.variables, other) else {
                    if let Some((_, why)) = kind.unsupported().iter().find(|(n, _)| n == other) {
                        let message = format!("'{other}' cannot be set: {why}");
                        cx.error(e.key_origin, &key, message);
                        continue;
                    }
                    let is_parameter = |v: &Variable| v.causality == Causality::Parameter;
                    let message = format!(
                        "'{kind_name}' has no parameter '{other}'{}{}",
                        listing(&description.variables, is_parameter),
                        suggestion(&description.variables, other, is_parameter)
                    );
                    cx.error(e.key_origin, &key, message);
                    continue;
                };
                if var.causality != Causality::Parameter {
                    let hint = if is_startable(var) {
                        format!("; set its start value under [{path}.start]")
                    } else {
                        String::new()
                    };
                    let message = format!(
                        "'{}' is {} of {kind_name}, not a parameter{hint}",
                        var.name,
                        var.causality.with_article()
                    );
                    cx.error(e.key_origin, &key, message);
                    continue;
                }
                let reference = match (&var.ty, &e.item.node) {
                    // "2.7" splits at its dot like "<component>.<variable>": a number in quotes.
                    (VariableType::Real, Node::Str(text)) if text.trim().parse::<f64>().is_ok() => {
                        let unit = unit.unwrap_or(var.unit.as_str());
                        let message = format!(
                            "'{}' must be a number in {unit}, not the string \"{text}\" (write {} = {})",
                            e.key, e.key, text.trim()
                        );
                        cx.error(e.item.origin, &key, message);
                        continue;
                    }
                    (VariableType::Real, Node::Str(text)) => match cx.split_signal(text) {
                        Some((component, variable))
                            if !component.is_empty() && !variable.is_empty() && unit.is_none() =>
                        {
                            Some(Reference {
                                parameter: var.name.clone(),
                                component: component.to_string(),
                                variable: variable.to_string(),
                                factor,
                                origin: e.item.origin,
                                key: key.clone(),
                            })
                        }
                        _ => {
                            let message = format!(
                                "'{}' must be a number in {}, or another component's (calculated) parameter as \"<component>.<variable>\" (under its own name, without a unit suffix), not \"{text}\"",
                                var.name, var.unit
                            );
                            cx.error(e.item.origin, &key, message);
                            continue;
                        }
                    },
                    _ => None,
                };
                let file = e.key_origin.file;
                if let Some(k) = given.iter().position(|g| *g == var.name) {
                    // Two spellings (`v_x_kph` and `v_x`): in one file a mistake; from a
                    // base and a file extending it, the later file's replaces the base's.
                    if given_in[k] == file {
                        cx.error(
                            e.key_origin,
                            &key,
                            format!("parameter '{}' is set twice", var.name),
                        );
                        continue;
                    }
                    if cx.sources.precedence(file) < cx.sources.precedence(given_in[k]) {
                        continue;
                    }
                    given_in[k] = file;
                    references.retain(|r: &Reference| r.parameter != var.name);
                } else {
                    given.push(var.name.clone());
                    given_in.push(file);
                }
                if let Some(reference) = reference {
                    references.push(reference);
                    continue;
                }
                if let Some(value) = convert(cx, var, &e.item, &key, unit, factor) {
                    if let Some(why) = var.out_of_range_value(&value) {
                        cx.error(e.item.origin, &key, why);
                        continue;
                    }
                    parameters.set(var.name.as_str(), value);
                }
            }
        }
    }
    // `host = "local"` is this machine, as no `host` is.
    let host = host.filter(|(h, _)| h != LOCAL_HOST);
    if let (Some((h, origin)), Some(Hosting::InProcess)) = (&host, hosting) {
        let message = format!(
            "'{name}' is on host '{h}', in a process there: it cannot also be hosted in-process"
        );
        cx.error(*origin, &join(&path, HOST), message);
    }
    let host_origin = host.as_ref().map(|(_, o)| *o);
    let spec = ComponentSpec {
        name: name.to_string(),
        kind,
        inputs: input_starts
            .iter()
            .map(|&x| InputSource::Fixed(x))
            .collect(),
        input_starts,
        parameters,
        calculated: Vec::new(),
        description,
        hosting,
        host: host.map(|(h, _)| h),
    };
    Some(Resolved {
        host_origin,
        origin: entry.key_origin,
        input_connected: vec![false; input_has_value.len()],
        input_has_value,
        spec,
        given,
        parameters_from,
        faulty: cx.errors.len() != errors_before,
        references,
    })
}

/// The elements of an array a kind shows element-wise (`A[1,1]`, `A[1,2]`, …) that `key`
/// names, with the array's shape: `None` if no variable's name is `key[…]`.
fn array_shape(variables: &[Variable], key: &str) -> Option<Vec<usize>> {
    let mut shape: Vec<usize> = Vec::new();
    for v in variables {
        let Some(inner) = v
            .name
            .strip_prefix(key)
            .and_then(|rest| rest.strip_prefix('['))
            .and_then(|rest| rest.strip_suffix(']'))
        else {
            continue;
        };
        // 1-based indices only (a name such as `buf[0]` is not such an element).
        let indices: Option<Vec<usize>> = inner
            .split(',')
            .map(|i| i.parse().ok().filter(|&i: &usize| i > 0))
            .collect();
        let indices = indices?;
        if shape.is_empty() {
            shape = vec![0; indices.len()];
        }
        if shape.len() != indices.len() {
            return None;
        }
        for (size, index) in shape.iter_mut().zip(indices) {
            *size = (*size).max(index);
        }
    }
    (!shape.is_empty()).then_some(shape)
}

/// Why a TOML array does not have an array variable's shape.
#[derive(Debug, thiserror::Error)]
enum ShapeMismatch {
    #[error("an array element must be a number, not an array")]
    Nested,
    #[error("a row has {got} elements, not {size}")]
    Row { got: usize, size: usize },
    #[error("expected an array of {0} elements")]
    NotAnArray(usize),
    #[error("got {0} numbers")]
    Count(usize),
}

/// The numbers of a TOML array, nested as `shape` or flat, row-major.
fn flatten<'a>(
    item: &'a Item,
    shape: &[usize],
    out: &mut Vec<&'a Item>,
) -> Result<(), ShapeMismatch> {
    match &item.node {
        Node::Array(items) => {
            let Some((&size, inner)) = shape.split_first() else {
                return Err(ShapeMismatch::Nested);
            };
            let flat = items.iter().all(|i| !matches!(i.node, Node::Array(_)));
            if flat && !inner.is_empty() && out.is_empty() {
                // The whole array written flat.
                out.extend(items);
                return Ok(());
            }
            if items.len() != size {
                return Err(ShapeMismatch::Row {
                    got: items.len(),
                    size,
                });
            }
            items.iter().try_for_each(|i| flatten(i, inner, out))
        }
        _ if shape.is_empty() => {
            out.push(item);
            Ok(())
        }
        _ => Err(ShapeMismatch::NotAnArray(shape[0])),
    }
}

/// Entries as they are, except an array a kind shows element-wise given as a TOML array
/// (`A = [[1, 0], [0, 1]]` or flat `A = [1, 0, 0, 1]`, row-major): one entry per element
/// (`A[1,1]` …), each where the array was written; a wrong shape or length is an error.
fn expand_arrays(
    cx: &mut Context,
    variables: &[Variable],
    path: &str,
    entries: &[Entry],
) -> Vec<Entry> {
    let mut expanded = Vec::with_capacity(entries.len());
    for e in entries {
        let shape = match resolve_key(variables, &e.key) {
            Some(_) => None,
            None => array_shape(variables, &e.key),
        };
        let Some(shape) = shape else {
            expanded.push(e.clone());
            continue;
        };
        let count: usize = shape.iter().product();
        let dims: Vec<String> = shape.iter().map(usize::to_string).collect();
        let mut items = Vec::new();
        let outcome = flatten(&e.item, &shape, &mut items);
        let problem = match outcome {
            Err(why) => Some(why),
            Ok(()) if items.len() != count => Some(ShapeMismatch::Count(items.len())),
            Ok(()) => None,
        };
        if let Some(why) = problem {
            let message = format!(
                "'{}' is an array of {} ({count} elements): give it as nested arrays or a flat array of {count} numbers in row-major order ({why})",
                e.key,
                dims.join("×"),
            );
            cx.error(e.item.origin, &join(path, &e.key), message);
            continue;
        }
        for (index, item) in items.into_iter().enumerate() {
            let mut rest = index;
            let mut indices = vec![0; shape.len()];
            for (slot, &size) in indices.iter_mut().zip(&shape).rev() {
                *slot = rest % size + 1;
                rest /= size;
            }
            let list: Vec<String> = indices.iter().map(usize::to_string).collect();
            expanded.push(Entry {
                key: format!("{}[{}]", e.key, list.join(",")),
                key_origin: e.key_origin,
                item: item.clone(),
            });
        }
    }
    expanded
}

fn is_startable(v: &Variable) -> bool {
    v.causality == Causality::Input || v.start_settable
}

fn real_start(v: &Variable) -> Option<f64> {
    match v.start {
        Some(Value::Real(x)) => Some(x),
        _ => None,
    }
}

fn listing(variables: &[Variable], keep: impl Fn(&Variable) -> bool) -> String {
    let names: Vec<_> = variables
        .iter()
        .filter(|v| keep(v))
        .map(|v| v.name.as_str())
        .collect();
    if names.is_empty() {
        String::new()
    } else {
        format!(" (it has: {})", names.join(", "))
    }
}

/// The value of an enumerated variable's label (`"Option 2"` for the FMU's item 2), or
/// an error listing its labels.
fn labelled_value(
    cx: &mut Context,
    var: &Variable,
    text: &str,
    origin: Origin,
    key: &str,
) -> Option<Value> {
    if let Some((value, _)) = var.labels.iter().find(|(_, label)| label == text) {
        return Some(Value::Real(*value as f64));
    }
    let labels: Vec<String> = var
        .labels
        .iter()
        .map(|(value, label)| format!("\"{label}\" ({value})"))
        .collect();
    let message = format!(
        "'{text}' is no value of {}: it takes one of {} or its number{}",
        var.name,
        labels.join(", "),
        crate::suggest::did_you_mean(text, var.labels.iter().map(|(_, l)| l.as_str()))
    );
    cx.error(origin, key, message);
    None
}

/// `; did you mean 'v_x_kph'?` for a `key` no variable kept by `keep` is named by: the
/// nearest of their names, aliases, and either with a unit suffix their unit takes.
fn suggestion(variables: &[Variable], key: &str, keep: impl Fn(&Variable) -> bool) -> String {
    let mut names: Vec<String> = Vec::new();
    for v in variables.iter().filter(|v| keep(v)) {
        let bases =
            std::iter::once(v.name.as_str()).chain(v.alias.as_ref().map(|(a, _)| a.as_str()));
        for base in bases {
            names.push(base.to_string());
            for (suffix, unit) in KEY_SUFFIXES {
                if matches!(v.ty, VariableType::Real) && units::factor_to_si(unit, &v.unit).is_ok()
                {
                    names.push(format!("{base}{suffix}"));
                }
            }
        }
    }
    crate::suggest::did_you_mean(key, names.iter().map(String::as_str))
}

/// Finds the variable a config key names: its name, its alias, or either with a unit
/// suffix (`v_x_kph`). Returns the variable, the suffix's unit, and the alias factor.
fn resolve_key<'v>(
    variables: &'v [Variable],
    key: &str,
) -> Option<(&'v Variable, Option<&'static str>, f64)> {
    let by_name = |name: &str| {
        variables.iter().find_map(|v| match &v.alias {
            _ if v.name == name => Some((v, 1.0)),
            Some((alias, factor)) if alias == name => Some((v, *factor)),
            _ => None,
        })
    };
    if let Some((v, factor)) = by_name(key) {
        return Some((v, None, factor));
    }
    KEY_SUFFIXES.iter().find_map(|(suffix, unit)| {
        let base = key.strip_suffix(suffix)?;
        by_name(base).map(|(v, factor)| (v, Some(*unit), factor))
    })
}

/// Converts a config value to the variable's type and SI unit.
fn convert(
    cx: &mut Context,
    var: &Variable,
    item: &Item,
    key: &str,
    suffix_unit: Option<&'static str>,
    alias_factor: f64,
) -> Option<Value> {
    let wrong = |cx: &mut Context, wanted: &str| {
        let message = format!("'{}' must be {wanted}, not {}", var.name, item.node.kind());
        cx.error(item.origin, key, message);
        None
    };
    match &var.ty {
        VariableType::Real => {
            let (number, unit) = match &item.node {
                Node::Float(x) => (*x, suffix_unit),
                Node::Int(i) => (*i as f64, suffix_unit),
                Node::Table(t) => {
                    if suffix_unit.is_some() {
                        cx.error(
                            item.origin,
                            key,
                            "a key with a unit suffix takes a plain number",
                        );
                        return None;
                    }
                    cx.check_keys(t, key, &["value", "unit"]);
                    let value = t
                        .get("value")
                        .and_then(|e| cx.number(&e.item, &join(key, "value")));
                    let unit = t
                        .get("unit")
                        .and_then(|e| cx.string(&e.item, &join(key, "unit")));
                    match (value, unit) {
                        (Some(v), Some(u)) => (v, Some(units::find(u).map_or(u, |u| u.symbol))),
                        _ => {
                            cx.error(item.origin, key, "a value with a unit is written { value = <number>, unit = \"<unit>\" }");
                            return None;
                        }
                    }
                }
                _ => return wrong(cx, &format!("a number in {}", var.unit)),
            };
            let factor = match unit {
                None => 1.0,
                Some(u) => match units::factor_to_si(u, &var.unit) {
                    Ok(f) => f,
                    Err(e) => {
                        cx.error(
                            item.origin,
                            key,
                            format!("{e} (the unit of '{}')", var.name),
                        );
                        return None;
                    }
                },
            };
            Some(Value::Real(number * factor * alias_factor))
        }
        VariableType::Integer => match item.node {
            Node::Int(i) => Some(Value::Integer(i)),
            _ => wrong(cx, "an integer"),
        },
        VariableType::Boolean => match item.node {
            Node::Bool(b) => Some(Value::Boolean(b)),
            _ => wrong(cx, "true or false"),
        },
        VariableType::Choice(choices) => match &item.node {
            Node::Str(s) if choices.contains(s) => Some(Value::Text(s.clone())),
            Node::Str(s) => {
                let message = format!("'{s}' is not one of: {}", choices.join(", "));
                cx.error(item.origin, key, message);
                None
            }
            _ => wrong(cx, &format!("one of: {}", choices.join(", "))),
        },
        VariableType::File => match &item.node {
            Node::Str(s) => {
                let dir = cx
                    .sources
                    .path(item.origin)
                    .and_then(|p| p.parent())
                    .unwrap_or(std::path::Path::new("."));
                let path = dir.join(s);
                // What it is, told without opening it (a FIFO would block).
                match cosim::data_file::check(&path) {
                    Ok(_) => {
                        let path = path.canonicalize().unwrap_or(path);
                        Some(Value::Text(path.to_string_lossy().into_owned()))
                    }
                    Err(e) => {
                        cx.error(item.origin, key, e.to_string());
                        None
                    }
                }
            }
            _ => wrong(cx, "a file name"),
        },
        VariableType::Table(columns) => read_table(cx, var, columns, item, key, suffix_unit),
    }
}

/// A table is `[[x, y], …]` in SI, or `{ units = ["s", "deg"], rows = [[x, y], …] }`.
fn read_table(
    cx: &mut Context,
    var: &Variable,
    columns: &[String],
    item: &Item,
    key: &str,
    suffix_unit: Option<&str>,
) -> Option<Value> {
    if suffix_unit.is_some() {
        cx.error(
            item.origin,
            key,
            "give a table's units as { units = [...], rows = [...] }, not as a key suffix",
        );
        return None;
    }
    let (rows_item, factors) = match &item.node {
        Node::Array(_) => (item, vec![1.0; columns.len()]),
        Node::Table(t) => {
            cx.check_keys(t, key, &["units", "rows"]);
            let rows = t.get("rows").map(|e| &e.item);
            let units_given: Option<Vec<String>> =
                t.get("units").and_then(|e| match &e.item.node {
                    Node::Array(items) => items
                        .iter()
                        .map(|i| match &i.node {
                            Node::Str(s) => Some(s.clone()),
                            _ => None,
                        })
                        .collect(),
                    _ => None,
                });
            let (Some(rows), Some(units_given)) = (rows, units_given) else {
                cx.error(item.origin, key, "a table with units is written { units = [\"s\", \"deg\"], rows = [[0, 0], ...] }");
                return None;
            };
            if units_given.len() != columns.len() {
                let message = format!(
                    "'{}' has {} columns ({}), {} units given",
                    var.name,
                    columns.len(),
                    columns.join(", "),
                    units_given.len()
                );
                cx.error(item.origin, key, message);
                return None;
            }
            let mut factors = Vec::new();
            for (given, si) in units_given.iter().zip(columns) {
                match units::factor_to_si(given, si) {
                    Ok(f) => factors.push(f),
                    Err(e) => {
                        cx.error(
                            item.origin,
                            key,
                            format!("{e} (a column of '{}')", var.name),
                        );
                        return None;
                    }
                }
            }
            (rows, factors)
        }
        _ => {
            let message = format!(
                "'{}' must be a table: rows [{}]",
                var.name,
                columns.join(", ")
            );
            cx.error(item.origin, key, message);
            return None;
        }
    };
    let Node::Array(rows) = &rows_item.node else {
        cx.error(
            rows_item.origin,
            key,
            "the rows must be an array of arrays of numbers",
        );
        return None;
    };
    let mut table = Vec::with_capacity(rows.len());
    for (r, row) in rows.iter().enumerate() {
        let row_key = format!("{key}[{r}]");
        let Node::Array(cells) = &row.node else {
            cx.error(row.origin, &row_key, "a row must be an array of numbers");
            return None;
        };
        if cells.len() != columns.len() {
            let message = format!(
                "a row has {} numbers, {} expected ({})",
                cells.len(),
                columns.len(),
                columns.join(", ")
            );
            cx.error(row.origin, &row_key, message);
            return None;
        }
        let mut values = Vec::with_capacity(cells.len());
        for (cell, factor) in cells.iter().zip(&factors) {
            values.push(cx.number(cell, &row_key)? * factor);
        }
        table.push(values);
    }
    Some(Value::Table(table))
}

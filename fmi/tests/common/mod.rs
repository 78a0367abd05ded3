//! What the integration tests share: the fixture FMUs and CSVs, a co-simulation driver
//! that does what FMPy's `simulate_fmu` does for Co-Simulation, and builders of broken FMUs.

#![allow(dead_code)] // each test file uses a part

use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

use fmi::{Experiment, Fmu, Instance, LogMessage, Value, Variability, Variable, VariableType};

pub fn fixtures() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/fixtures/fmus")
}

/// `tests/fixtures/fmus/fmi2/BouncingBall.fmu` for `("fmi2", "BouncingBall")`.
pub fn fmu_path(version: &str, model: &str) -> PathBuf {
    fixtures().join(version).join(format!("{model}.fmu"))
}

/// A CSV file as its header and rows of text fields (the fixtures quote nothing).
pub struct Csv {
    pub header: Vec<String>,
    pub rows: Vec<Vec<String>>,
}

impl Csv {
    pub fn read(name: &str) -> Csv {
        let text = std::fs::read_to_string(fixtures().join(name)).expect("fixture CSV");
        let mut lines = text.lines().filter(|line| !line.is_empty());
        let split = |line: &str| line.split(',').map(str::to_string).collect::<Vec<_>>();
        let header = split(lines.next().expect("a header"));
        let rows = lines.map(split).collect();
        Csv { header, rows }
    }

    pub fn column(&self, name: &str) -> Option<usize> {
        self.header.iter().position(|column| column == name)
    }

    pub fn times(&self) -> Vec<f64> {
        self.rows
            .iter()
            .map(|row| row[0].parse().expect("a time"))
            .collect()
    }
}

/// Every message an instance logged, as text.
#[derive(Clone, Default)]
pub struct Log(pub Arc<Mutex<Vec<String>>>);

impl Log {
    pub fn callback(&self) -> impl FnMut(&LogMessage<'_>) + Send + 'static {
        let messages = Arc::clone(&self.0);
        move |message: &LogMessage<'_>| {
            messages.lock().expect("log").push(message.to_string());
        }
    }

    pub fn messages(&self) -> Vec<String> {
        self.0.lock().expect("log").clone()
    }
}

/// Input signals from a CSV, interpolated the way FMPy's `Input` does: continuous float
/// inputs linearly, every other input (discrete, tunable, integer, boolean) held from the
/// last sample at or before `t` (FMPy's `after_event`).
pub struct Inputs {
    times: Vec<f64>,
    columns: Vec<(Variable, Vec<Value>)>,
}

impl Inputs {
    /// The CSV's columns that name inputs of `fmu`; values are read exactly in the
    /// variable's own type (FMPy reads them as doubles, which rounds 64-bit integers).
    pub fn from_csv(csv: &Csv, fmu: &Fmu) -> Inputs {
        let description = fmu.description();
        let columns = csv.header[1..]
            .iter()
            .enumerate()
            .filter_map(|(index, name)| {
                let variable = description.variable(name)?;
                let values = csv
                    .rows
                    .iter()
                    .map(|row| parse_value(variable, &row[index + 1]))
                    .collect();
                Some((variable.clone(), values))
            })
            .collect();
        Inputs {
            times: csv.times(),
            columns,
        }
    }

    pub fn variables(&self) -> impl Iterator<Item = &Variable> {
        self.columns.iter().map(|(variable, _)| variable)
    }

    /// Each input's value at `t`.
    pub fn at(&self, t: f64) -> Vec<(&Variable, Value)> {
        self.columns
            .iter()
            .map(|(variable, values)| (variable, self.interpolate(variable, values, t)))
            .collect()
    }

    pub fn apply(&self, instance: &mut Instance, t: f64) {
        for (variable, value) in self.at(t) {
            instance
                .set_value(variable, &value)
                .unwrap_or_else(|error| panic!("setting {} at t = {t}: {error}", variable.name));
        }
    }

    fn interpolate(&self, variable: &Variable, values: &[Value], t: f64) -> Value {
        let times = &self.times;
        let first_at_or_after = times.partition_point(|&sample| sample < t);
        if first_at_or_after == 0 {
            return values[0].clone();
        }
        if first_at_or_after == times.len() {
            return values[values.len() - 1].clone();
        }
        let continuous = variable.variable_type.is_float()
            && !matches!(
                variable.variability,
                Variability::Discrete | Variability::Tunable
            );
        if !continuous {
            let mut index = first_at_or_after - 1;
            while index + 1 < times.len() && (times[index + 1] < t || is_close(t, times[index + 1]))
            {
                index += 1;
            }
            return values[index].clone();
        }
        let (i0, i1) = (first_at_or_after - 1, first_at_or_after);
        let (t0, t1) = (times[i0], times[i1]);
        let w0 = (t1 - t) / (t1 - t0);
        let w1 = 1.0 - w0;
        let v0 = values[i0].to_f64().expect("a float input");
        let v1 = values[i1].to_f64().expect("a float input");
        let v = w0 * v0 + w1 * v1;
        match variable.variable_type {
            VariableType::Float32 => Value::Float32(v as f32),
            _ => Value::Float64(v),
        }
    }
}

/// Python's `math.isclose` with its defaults, as FMPy uses it.
pub fn is_close(a: f64, b: f64) -> bool {
    a == b || (a - b).abs() <= 1e-9 * a.abs().max(b.abs())
}

/// A CSV field as a value of `variable`'s type, exactly.
pub fn parse_value(variable: &Variable, text: &str) -> Value {
    let integer = || {
        text.parse::<i128>()
            .unwrap_or_else(|_| panic!("{text} is no integer"))
    };
    match variable.variable_type {
        VariableType::Float32 => Value::Float32(text.parse().expect("a float")),
        VariableType::Float64 => Value::Float64(text.parse().expect("a float")),
        VariableType::Int8 => Value::Int8(i8::try_from(integer()).expect("Int8")),
        VariableType::UInt8 => Value::UInt8(u8::try_from(integer()).expect("UInt8")),
        VariableType::Int16 => Value::Int16(i16::try_from(integer()).expect("Int16")),
        VariableType::UInt16 => Value::UInt16(u16::try_from(integer()).expect("UInt16")),
        VariableType::Int32 => Value::Int32(i32::try_from(integer()).expect("Int32")),
        VariableType::UInt32 => Value::UInt32(u32::try_from(integer()).expect("UInt32")),
        VariableType::Int64 => Value::Int64(i64::try_from(integer()).expect("Int64")),
        VariableType::UInt64 => Value::UInt64(u64::try_from(integer()).expect("UInt64")),
        VariableType::Enumeration => Value::Enumeration(i64::try_from(integer()).expect("enum")),
        VariableType::Boolean => Value::Boolean(match text {
            "true" | "1" => true,
            "false" | "0" => false,
            other => panic!("{other} is no boolean"),
        }),
        VariableType::String => Value::String(text.to_string()),
        VariableType::Binary => Value::Binary(
            (0..text.len())
                .step_by(2)
                .map(|i| u8::from_str_radix(&text[i..i + 2], 16).expect("hex"))
                .collect(),
        ),
        VariableType::Clock => panic!("clocks are not recorded"),
    }
}

/// One recorded row: the time and each recorded variable's value.
pub struct Row {
    pub time: f64,
    pub values: Vec<Value>,
}

/// The result of [`simulate`].
pub struct Run {
    pub rows: Vec<Row>,
    /// The recorded variables, in the order of `Row::values`.
    pub recorded: Vec<Variable>,
    pub log: Log,
}

/// The experiment of a test run.
pub struct Setup {
    pub start_time: f64,
    pub stop_time: f64,
    pub step_size: f64,
}

/// Simulates `fmu` the way FMPy's `simulateCS` does: initialise (inputs applied in
/// initialisation mode), record at t0, then per step apply the inputs at `t`, call
/// `doStep(t, t_next − t)` and record after it; `t_next = t0 + (k+1)·h` from the step
/// counter, never accumulated, and clipped to the stop time if the FMU can vary its step.
pub fn simulate(fmu: &Fmu, setup: &Setup, inputs: Option<&Inputs>, record: &[&str]) -> Run {
    let description = fmu.description();
    let recorded: Vec<Variable> = record
        .iter()
        .map(|name| {
            description
                .variable(name)
                .unwrap_or_else(|| panic!("no variable {name}"))
                .clone()
        })
        .collect();
    let log = Log::default();
    let mut instance = fmu
        .instantiate(&description.model_name, log.callback())
        .expect("instantiate");
    let Setup {
        start_time,
        stop_time,
        step_size,
    } = *setup;
    instance
        .enter_initialization_mode(&Experiment {
            start_time,
            stop_time: Some(stop_time),
            tolerance: description.default_experiment.tolerance,
        })
        .expect("enter initialisation mode");
    if let Some(inputs) = inputs {
        inputs.apply(&mut instance, start_time);
    }
    instance
        .exit_initialization_mode()
        .expect("exit initialisation mode");

    let mut rows = vec![sample(&mut instance, &recorded, start_time)];
    let variable_step = description
        .co_simulation
        .as_ref()
        .is_some_and(|cs| cs.can_handle_variable_communication_step_size);
    let mut time = start_time;
    let mut steps: u32 = 0;
    loop {
        if time > stop_time || is_close(time, stop_time) {
            break;
        }
        let next_regular = start_time + f64::from(steps + 1) * step_size;
        let mut next = next_regular;
        if next > stop_time && !is_close(next, stop_time) {
            if !variable_step {
                break;
            }
            next = stop_time;
        }
        if let Some(inputs) = inputs {
            inputs.apply(&mut instance, time);
        }
        let outcome = instance
            .do_step(time, next - time)
            .unwrap_or_else(|error| panic!("step at t = {time}: {error}"));
        assert!(!outcome.early_return, "no early return was allowed");
        time = next;
        rows.push(sample(&mut instance, &recorded, time));
        if outcome.terminate_simulation {
            break;
        }
        if is_close(time, next_regular) {
            steps += 1;
        }
    }
    instance.terminate().expect("terminate");
    Run {
        rows,
        recorded,
        log,
    }
}

fn sample(instance: &mut Instance, recorded: &[Variable], time: f64) -> Row {
    Row {
        time,
        values: recorded
            .iter()
            .map(|variable| {
                instance
                    .get_value(variable)
                    .unwrap_or_else(|error| panic!("reading {} at {time}: {error}", variable.name))
            })
            .collect(),
    }
}

/// Writes a zip archive at `path` with these entries (name, contents).
pub fn write_zip(path: &Path, entries: &[(&str, &[u8])]) {
    let file = std::fs::File::create(path).expect("create zip");
    let mut zip = zip::ZipWriter::new(file);
    let options = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated);
    for (name, contents) in entries {
        zip.start_file(*name, options).expect("start entry");
        zip.write_all(contents).expect("write entry");
    }
    zip.finish().expect("finish zip");
}

/// Every entry of the zip archive at `path` (name, contents).
pub fn read_zip(path: &Path) -> Vec<(String, Vec<u8>)> {
    let file = std::fs::File::open(path).expect("open zip");
    let mut zip = zip::ZipArchive::new(file).expect("read zip");
    (0..zip.len())
        .map(|index| {
            let mut entry = zip.by_index(index).expect("entry");
            let name = entry.name().expect("name").into_owned();
            let mut contents = Vec::new();
            entry.read_to_end(&mut contents).expect("contents");
            (name, contents)
        })
        .collect()
}

/// A copy of a reference FMU at `target`, with `edit` applied to its entries.
pub fn modified_fmu(
    version: &str,
    model: &str,
    target: &Path,
    edit: impl FnOnce(&mut Vec<(String, Vec<u8>)>),
) {
    let mut entries = read_zip(&fmu_path(version, model));
    edit(&mut entries);
    let borrowed: Vec<(&str, &[u8])> = entries
        .iter()
        .map(|(name, contents)| (name.as_str(), contents.as_slice()))
        .collect();
    write_zip(target, &borrowed);
}

/// A copy of a reference FMU whose model description is changed by `edit`.
pub fn fmu_with_description(
    version: &str,
    model: &str,
    target: &Path,
    edit: impl FnOnce(String) -> String,
) {
    modified_fmu(version, model, target, |entries| {
        let (_, xml) = entries
            .iter_mut()
            .find(|(name, _)| name == "modelDescription.xml")
            .expect("a model description");
        let text = String::from_utf8(std::mem::take(xml)).expect("UTF-8");
        *xml = edit(text).into_bytes();
    });
}

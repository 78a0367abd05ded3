//! FMUs as components (`kind = "fmu"`): the Modelica Reference FMUs reproduce their
//! reference results through the bench, both hostings alike; inputs reach them; what the
//! bench cannot take is refused with a clear error; an FMU that fails or crashes is named,
//! with the call and the step, and the log keeps every whole step.

mod common;

use std::path::{Path, PathBuf};

use common::fmu::{assert_refused, fixture, run_ok, HOSTINGS};
use common::Bounded;
use common::{orchestrator, repo, scratch, write, Log};

const MODELS: [&str; 3] = ["BouncingBall", "Dahlquist", "Feedthrough"];

/// The reference result: header names and rows of text cells.
fn reference(model: &str) -> (Vec<String>, Vec<Vec<String>>) {
    let path = repo()
        .join("tests/fixtures/fmus")
        .join(format!("{model}_out.csv"));
    let text = std::fs::read_to_string(&path).expect("reference result");
    let mut lines = text.lines();
    let header = lines
        .next()
        .expect("header")
        .split(',')
        .map(str::to_string)
        .collect();
    let rows = lines
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect();
    (header, rows)
}

/// A reference cell as the bench logs it: booleans as 0 or 1.
fn number(cell: &str) -> Option<f64> {
    match cell {
        "true" => Some(1.0),
        "false" => Some(0.0),
        other => other.parse().ok(),
    }
}

/// Runs the FMU with the reference's start, step and stop; returns the log.
fn run_reference(dir: &Path, version: &str, model: &str, extra: &[&str]) -> Log {
    let (_, rows) = reference(model);
    let time = |r: usize| number(&rows[r][0]).expect("a time");
    let (step, stop) = (time(1) - time(0), time(rows.len() - 1));
    let config = write(
        dir,
        &format!("{version}_{model}.toml"),
        &format!(
            "[run]\nstart_time = {}\nstop_time = {stop:?}\nstep_size = {step:?}\n\n[components.m]\nkind = \"fmu\"\nfmu = {:?}\n",
            time(0),
            fixture(version, model).display().to_string()
        ),
    );
    let out = dir.join(format!("{version}-{model}-{}", extra.len()));
    run_ok(&config, &out, extra, &format!("{version} {model}"));
    Log::read(&out.join("log.csv"))
}

#[test]
fn reference_fmus_reproduce_their_reference_results_exactly() {
    let dir = scratch("fmu-reference");
    for version in ["fmi2", "fmi3"] {
        for model in MODELS {
            let (header, rows) = reference(model);
            for hosting in HOSTINGS {
                let log = run_reference(&dir, version, model, hosting);
                assert_eq!(log.rows.len(), rows.len(), "{version} {model}: rows");
                let mut compared = 0;
                for (c, name) in header.iter().enumerate() {
                    let column = if name == "time" {
                        "time".to_string()
                    } else {
                        format!("m.{name}")
                    };
                    if !log.header.contains(&column) {
                        // Strings and binaries are not signals; FMI 2 lacks some types.
                        continue;
                    }
                    let logged = log.column(&column);
                    for (r, row) in rows.iter().enumerate() {
                        let expected = number(&row[c]).expect("a number");
                        assert_eq!(
                            logged[r].to_bits(),
                            expected.to_bits(),
                            "{version} {model} {hosting:?}: {name} at row {r}: {} vs {expected}",
                            logged[r]
                        );
                    }
                    compared += 1;
                }
                assert!(compared >= 2, "{version} {model}: only {compared} columns");
            }
        }
    }
}

/// The Reference FMU `Stair` asks to end the simulation at 9 s (FMI 2: `Discard` with
/// `fmi2Terminated`; FMI 3: `terminateSimulation`). A run to 10 s ends there cleanly,
/// exit 0, with its log the reference result up to and including the row of 9 s (as
/// FMPy gives it), a verdict judged, and the summary saying who ended it.
#[test]
fn an_fmu_that_asks_to_end_the_simulation_ends_the_run_cleanly() {
    let dir = scratch("fmu-stair");
    let (_, rows) = reference("Stair");
    for version in ["fmi2", "fmi3"] {
        let config = write(
            &dir,
            &format!("{version}_stair.toml"),
            &format!(
                "[run]\nstop_time = 10.0\nstep_size = 0.2\n\n[components.m]\nkind = \"fmu\"\nfmu = {:?}\n\n[verdicts.counts_to_ten]\nsignal = \"m.counter\"\ncheck = \"abs_max\"\nmax = 10\n",
                fixture(version, "Stair").display().to_string()
            ),
        );
        for hosting in HOSTINGS {
            let out = dir.join(format!("{version}-{}", hosting.len()));
            let output = orchestrator()
                .arg(&config)
                .arg("--out")
                .arg(&out)
                .args(hosting)
                .bounded_output()
                .expect("orchestrator runs");
            let stdout = String::from_utf8_lossy(&output.stdout);
            assert_eq!(
                output.status.code(),
                Some(0),
                "{version} {hosting:?}: {}{stdout}",
                String::from_utf8_lossy(&output.stderr)
            );
            assert!(
                stdout.contains("ended      by component 'm' at t = 9 s"),
                "{stdout}"
            );
            let log = Log::read(&out.join("log.csv"));
            assert_eq!(log.rows.len(), rows.len(), "{version} {hosting:?}: rows");
            let (times, counter) = (log.column("time"), log.column("m.counter"));
            for (r, row) in rows.iter().enumerate() {
                assert_eq!(
                    (times[r], counter[r]),
                    (number(&row[0]).unwrap(), number(&row[1]).unwrap()),
                    "{version} {hosting:?}: row {r}"
                );
            }
            let summary: serde_json::Value = serde_json::from_str(
                &std::fs::read_to_string(out.join("summary.json")).expect("summary"),
            )
            .expect("JSON");
            assert_eq!(summary["status"], "completed", "{summary}");
            assert_eq!(summary["ended_by"]["component"], "m", "{summary}");
            assert_eq!(summary["ended_by"]["time_s"], 9.0, "{summary}");
            assert_eq!(summary["verdicts"][0]["status"], "pass", "{summary}");
        }
    }
}

#[test]
fn inputs_reach_the_fmu_and_its_outputs_belong_to_the_end_of_the_step() {
    let dir = scratch("fmu-feedthrough");
    let config = write(
        &dir,
        "feedthrough.toml",
        &format!(
            r#"connections = ["road.mu -> m.Float64_continuous_input", "road.mu -> m.Int32_input"]
[run]
stop_time = 0.01
step_size = 0.001
[components.m]
kind = "fmu"
fmu = {:?}
[components.road]
kind = "road_friction"
form = "table"
# Linear from 1 to 5 over 4 ms: an integer at every step of 1 ms.
table = [[0, 1], [0.004, 5]]
"#,
            fixture("fmi3", "Feedthrough").display().to_string()
        ),
    );
    for hosting in HOSTINGS {
        let out = dir.join(format!("run-{}", hosting.len()));
        run_ok(&config, &out, hosting, "feedthrough");
        let log = Log::read(&out.join("log.csv"));
        let mu = log.column("road.mu");
        for (name, column) in [
            ("Float64", log.column("m.Float64_continuous_output")),
            ("Int32", log.column("m.Int32_output")),
        ] {
            // doStep(t_k) with the input of t_k: the output of t_{k+1} is that input.
            for k in 0..mu.len() - 1 {
                assert_eq!(column[k + 1], mu[k], "{name} at row {}", k + 1);
            }
        }
    }
}

#[test]
fn an_integer_input_that_is_not_an_integer_stops_the_run_naming_it() {
    let dir = scratch("fmu-inexact");
    let config = write(
        &dir,
        "inexact.toml",
        &format!(
            r#"connections = ["road.mu -> m.Int32_input"]
[run]
stop_time = 0.01
[components.m]
kind = "fmu"
fmu = {:?}
[components.road]
kind = "road_friction"
form = "constant"
initial = 0.5
"#,
            fixture("fmi3", "Feedthrough").display().to_string()
        ),
    );
    let output = orchestrator()
        .arg(&config)
        .arg("--out")
        .arg(dir.join("run"))
        .bounded_output()
        .expect("runs");
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("component 'm' failed") && stderr.contains("Int32_input"),
        "{stderr}"
    );
}

#[test]
fn what_the_bench_cannot_take_is_refused_before_anything_starts() {
    let dir = scratch("fmu-refused");
    let garbage = dir.join("garbage.fmu");
    std::fs::write(&garbage, b"not a zip at all").unwrap();
    let feedthrough = fixture("fmi3", "Feedthrough").display().to_string();
    let cases = [
        (
            "no-file",
            "[run]\nstop_time = 1.0\n[components.m]\nkind = \"fmu\"\n".to_string(),
            "names its file",
        ),
        (
            "missing",
            "[run]\nstop_time = 1.0\n[components.m]\nkind = \"fmu\"\nfmu = \"nowhere.fmu\"\n"
                .to_string(),
            "does not exist",
        ),
        (
            "corrupt",
            format!(
                "[run]\nstop_time = 1.0\n[components.m]\nkind = \"fmu\"\nfmu = {:?}\n",
                garbage.display().to_string()
            ),
            "garbage.fmu",
        ),
        (
            "string",
            format!(
                "connections = [\"m.String_output -> m.Float64_continuous_input\"]\n[run]\nstop_time = 1.0\n[components.m]\nkind = \"fmu\"\nfmu = {feedthrough:?}\n"
            ),
            "strings and binaries are not signals",
        ),
        (
            "parameter",
            format!(
                "[run]\nstop_time = 1.0\n[components.m]\nkind = \"fmu\"\nfmu = {feedthrough:?}\nno_such_parameter = 1\n"
            ),
            "no parameter 'no_such_parameter'",
        ),
    ];
    for (name, text, expected) in cases {
        assert_refused(&dir, name, &text, &[expected]);
    }
}

#[test]
fn an_fmu_that_fails_or_crashes_is_named_and_the_log_keeps_its_whole_steps() {
    let dir = scratch("fmu-crash");
    let fmu = common::misbehaving_fmu::build(&dir);
    for (mode, expected) in [
        (0, "was killed by SIGSEGV"),
        (1, "fmi3DoStep returned Error"),
    ] {
        let config = write(
            &dir,
            &format!("crash{mode}.toml"),
            &format!(
                "[run]\nstop_time = 1.0\n[components.model]\nkind = \"fmu\"\nfmu = {:?}\nfail_at = 500\nmode = {mode}\n",
                fmu.display().to_string()
            ),
        );
        let out = dir.join(format!("run{mode}"));
        let output = orchestrator()
            .arg(&config)
            .arg("--out")
            .arg(&out)
            .bounded_output()
            .expect("runs");
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert_eq!(output.status.code(), Some(1), "mode {mode}: {stderr}");
        assert!(stderr.contains("component 'model'"), "{stderr}");
        assert!(stderr.contains(expected), "mode {mode}: {stderr}");
        assert!(stderr.contains("step 500"), "mode {mode}: {stderr}");
        if mode == 0 {
            assert!(stderr.contains("FMU Crashing"), "{stderr}");
        }
        let log = Log::read(&out.join("log.csv"));
        assert_eq!(log.rows.len(), 501, "mode {mode}: every whole step is kept");
        assert_eq!(log.last("model.steps"), 500.0);
    }
}

/// hw4_s1 with its plant exported as an FMU and imported back: the same log, byte for
/// byte, as the built-in plant gives (the FMU runs the same code on the same doubles).
#[test]
fn an_exported_plant_imported_back_gives_the_built_in_plants_log() {
    let dir = scratch("fmu-round-trip");
    let fmu = dir.join("nonlinear_bicycle.fmu");
    let sat_table = repo().join("configs/sat_table.csv");
    let vehicle = [
        "m=2450",
        "I_z=4331.6",
        "L=2.85",
        "l_f=1.070",
        "C_f=73305",
        "C_r=58850",
        "v_x_kph=100",
    ];
    let mut export = orchestrator();
    export.args(["export-fmu", "nonlinear_bicycle", "--fmi", "3", "--out"]);
    export.arg(&fmu);
    for setting in vehicle {
        export.args(["--set", setting]);
    }
    export.args([
        "--set",
        &format!("sat_table={:?}", sat_table.display().to_string()),
    ]);
    common::succeed(&mut export);
    let plant_parameters = vehicle.join("\n");
    let config = write(
        &dir,
        "hw4_s1_fmu.toml",
        &format!(
            r#"connections = [
    "driver.delta_f -> plant.delta_f",
    "road.mu -> plant.mu",
    "plant.beta -> controller.beta",
    "plant.gamma -> controller.gamma",
    "driver.delta_f -> controller.delta_f",
    "road.mu -> controller.mu",
    "controller.M_z -> plant.M_z",
]
[run]
stop_time = 10.0
[components.plant]
kind = "fmu"
fmu = {:?}
{plant_parameters}
[components.plant.start]
beta = 0.3
gamma = 0.3
mu = 0.85
[components.driver]
kind = "steering_maneuver"
form = "constant"
initial_deg = 6
[components.road]
kind = "road_friction"
form = "ramp"
initial = 0.85
target = 0.5
start_time = 5.0
end_time = 5.5
[components.controller]
kind = "sliding_mode_yaw"
parameters_from = "plant"
surface = "s1"
sat_table = {:?}
"#,
            fmu.display().to_string(),
            sat_table.display().to_string()
        ),
    );
    let built_in = common::run(&common::config("hw4_s1"), &["--in-process"]);
    built_in.assert_ok();
    for hosting in HOSTINGS {
        let imported = common::run(&config, hosting);
        imported.assert_ok();
        assert!(
            imported.log_bytes() == built_in.log_bytes(),
            "{hosting:?}: the imported plant's log differs from the built-in plant's"
        );
    }
}

/// The Reference FMU `Feedthrough` (FMI 2) rewritten as a tool would declare electrical
/// units: its continuous input in mV, its continuous output in V, its discrete input in
/// A, each defined in SI base units.
fn electrical_fmu(dir: &Path) -> PathBuf {
    let source = fixture("fmi2", "Feedthrough");
    let mut archive = zip::ZipArchive::new(std::fs::File::open(&source).unwrap()).unwrap();
    let path = dir.join("ElectricFeedthrough.fmu");
    let mut out = zip::ZipWriter::new(std::fs::File::create(&path).unwrap());
    for i in 0..archive.len() {
        let mut entry = archive.by_index(i).unwrap();
        let name = entry.name().expect("an entry name").to_string();
        let mut bytes = Vec::new();
        std::io::Read::read_to_end(&mut entry, &mut bytes).unwrap();
        if name == "modelDescription.xml" {
            let text = String::from_utf8(bytes).unwrap();
            let replaced = [
                (
                    "  <TypeDefinitions>",
                    "  <UnitDefinitions>\n    <Unit name=\"V\"><BaseUnit kg=\"1\" m=\"2\" s=\"-3\" A=\"-1\"/></Unit>\n    <Unit name=\"mV\"><BaseUnit kg=\"1\" m=\"2\" s=\"-3\" A=\"-1\" factor=\"0.001\"/></Unit>\n    <Unit name=\"A\"><BaseUnit A=\"1\"/></Unit>\n  </UnitDefinitions>\n\n  <TypeDefinitions>",
                ),
                (
                    "name=\"Float64_continuous_input\" valueReference=\"7\" causality=\"input\">\n      <Real start=\"0\"/>",
                    "name=\"Float64_continuous_input\" valueReference=\"7\" causality=\"input\">\n      <Real unit=\"mV\" start=\"0\"/>",
                ),
                (
                    "name=\"Float64_continuous_output\" valueReference=\"8\" causality=\"output\" initial=\"calculated\">\n      <Real/>",
                    "name=\"Float64_continuous_output\" valueReference=\"8\" causality=\"output\" initial=\"calculated\">\n      <Real unit=\"V\"/>",
                ),
                (
                    "causality=\"input\" variability=\"discrete\">\n      <Real start=\"0\"/>",
                    "causality=\"input\" variability=\"discrete\">\n      <Real unit=\"A\" start=\"0\"/>",
                ),
            ];
            let mut text = text;
            for (from, to) in replaced {
                assert!(text.contains(from), "the description has {from}");
                text = text.replacen(from, to, 1);
            }
            bytes = text.into_bytes();
        }
        let options = zip::write::SimpleFileOptions::default();
        if name.ends_with('/') {
            out.add_directory(name, options).unwrap();
        } else {
            out.start_file(name, options).unwrap();
            std::io::Write::write_all(&mut out, &bytes).unwrap();
        }
    }
    out.finish().unwrap();
    path
}

/// Units outside the bench's list keep their names and are matched by their SI base
/// units: V to V connects (the mV input converted), V to A is refused naming both, the
/// log's columns say V, and `describe` shows them.
#[test]
fn an_fmus_electrical_units_keep_their_names_and_are_matched_by_dimension() {
    let dir = scratch("fmu-electrical");
    let fmu = electrical_fmu(&dir);
    let base = format!(
        "[run]\nstop_time = 0.003\nstep_size = 0.001\n\n[components.a]\nkind = \"fmu\"\nfmu = {fmu:?}\n[components.a.start]\nFloat64_continuous_input = 0.5\n\n[components.b]\nkind = \"fmu\"\nfmu = {fmu:?}\n"
    );
    let good = write(
        &dir,
        "good.toml",
        &format!(
            "connections = [\"a.Float64_continuous_output -> b.Float64_continuous_input\"]\n{base}"
        ),
    );
    let out = dir.join("good");
    let output = orchestrator()
        .arg(&good)
        .arg("--out")
        .arg(&out)
        .bounded_output()
        .expect("orchestrator runs");
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(output.status.success(), "{stderr}");
    assert!(!stderr.contains("has no match"), "{stderr}");
    let log = Log::read(&out.join("log.csv"));
    assert!(
        log.header
            .iter()
            .any(|h| h == "a.Float64_continuous_output"),
        "{:?}",
        log.header
    );
    let text = std::fs::read_to_string(out.join("log.csv")).unwrap();
    let header = text.lines().next().unwrap();
    assert!(
        header.contains("a.Float64_continuous_output [V]"),
        "{header}"
    );
    // 0.5 V reaches `a` as 500 mV, which it feeds through as 500 V; `b` gets 500 V as
    // 500000 mV and gives 500000 V.
    let (a, b) = (
        log.column("a.Float64_continuous_output"),
        log.column("b.Float64_continuous_output"),
    );
    assert_eq!(a.last(), Some(&500.0), "{a:?}");
    assert_eq!(b.last(), Some(&500_000.0), "{b:?}");
    // Volts into amperes: a real mismatch.
    let bad = write(
        &dir,
        "bad.toml",
        &format!(
            "connections = [\"a.Float64_continuous_output -> b.Float64_discrete_input\"]\n{base}"
        ),
    );
    let output = orchestrator()
        .arg("check")
        .arg(&bad)
        .bounded_output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains(
            "unit mismatch: a.Float64_continuous_output is in V, b.Float64_discrete_input in A"
        ),
        "{stderr}"
    );
    let output = orchestrator()
        .arg("describe")
        .arg(&fmu)
        .bounded_output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&output.stdout);
    let unit_of = |variable: &str| {
        stdout
            .lines()
            .find(|l| l.split_whitespace().next() == Some(variable))
            .and_then(|l| l.split_whitespace().nth(3))
            .map(str::to_string)
    };
    assert!(output.status.success(), "{stdout}");
    assert_eq!(
        unit_of("Float64_continuous_output").as_deref(),
        Some("V"),
        "{stdout}"
    );
    assert_eq!(
        unit_of("Float64_discrete_input").as_deref(),
        Some("A"),
        "{stdout}"
    );
}

/// The Reference FMU `StateSpace` (FMI 3) has arrays whose dimensions are structural
/// parameters: its output `y` is logged element-wise (`m.y[1]` …) and reproduces the
/// reference result (whose `y` cell holds the elements space-separated) bit for bit,
/// both hostings alike.
#[test]
fn statespace_arrays_are_element_wise_signals_and_reproduce_the_reference_result() {
    let dir = scratch("fmu-statespace");
    let (header, rows) = reference("StateSpace");
    assert_eq!(header, ["time", "y"]);
    for hosting in HOSTINGS {
        let log = run_reference(&dir, "fmi3", "StateSpace", hosting);
        assert_eq!(log.rows.len(), rows.len(), "rows");
        for element in 1..=3 {
            let logged = log.column(&format!("m.y[{element}]"));
            for (r, row) in rows.iter().enumerate() {
                let expected: f64 = row[1]
                    .split(' ')
                    .nth(element - 1)
                    .and_then(number)
                    .expect("three numbers");
                assert_eq!(
                    logged[r].to_bits(),
                    expected.to_bits(),
                    "{hosting:?}: y[{element}] at row {r}: {} vs {expected}",
                    logged[r]
                );
            }
        }
    }
}

/// Array parameters are set as TOML arrays, nested or flat in row-major order, and
/// array inputs element-wise; a wrong length is refused naming file, line and key, and
/// a structural parameter cannot be set.
#[test]
fn array_parameters_are_set_as_toml_arrays_and_a_wrong_length_is_refused() {
    let dir = scratch("fmu-arrays");
    let fmu = fixture("fmi3", "StateSpace").display().to_string();
    // D = 2·I (nested) and C = 0 (flat): y = C x + D u = 2 u, u = (1, 2, 3) held, with
    // u[3] started at 5 instead.
    let config = write(
        &dir,
        "set.toml",
        &format!(
            "[run]\nstop_time = 1.0\nstep_size = 0.5\n\n[components.m]\nkind = \"fmu\"\nfmu = {fmu:?}\nD = [[2, 0, 0], [0, 2, 0], [0, 0, 2]]\nC = [0, 0, 0, 0, 0, 0, 0, 0, 0]\n\n[components.m.start]\n\"u[3]\" = 5\n"
        ),
    );
    let out = dir.join("set");
    run_ok(&config, &out, &[], "set");
    let log = Log::read(&out.join("log.csv"));
    for (element, expected) in [(1, 2.0), (2, 4.0), (3, 10.0)] {
        let column = log.column(&format!("m.y[{element}]"));
        assert!(
            column.iter().all(|&y| y == expected),
            "y[{element}]: {column:?}"
        );
    }
    let cases = [
        (
            "short",
            "A = [1, 0, 0, 1]\n",
            "'A' is an array of 3×3 (9 elements)",
        ),
        (
            "row",
            "A = [[1, 0], [0, 1], [0, 0]]\n",
            "a row has 2 elements, not 3",
        ),
        ("scalar", "x0 = 1.0\n", "'x0' is an array of 3"),
        ("structural", "n = 2\n", "Configuration Mode"),
    ];
    for (name, line, expected) in cases {
        let text = format!(
            "[run]\nstop_time = 1.0\n[components.m]\nkind = \"fmu\"\nfmu = {fmu:?}\n{line}"
        );
        assert_refused(&dir, name, &text, &[expected]);
    }
}

/// Array elements connect like any signal, and arrays work under Model Exchange too:
/// `a` (Co-Simulation, A = B = 0, D = I) passes its input start u = (1, 2, 3) through as
/// y; `b` (Model Exchange, A = B = C = D = I, x0 = 0) takes `a.y[3] -> b.u[1]` and
/// `a.y[1] -> b.u[3]`, so y_b = e^t u_b with u_b = (3, 2, 1) held: dopri5 at its default
/// tolerances gives it to 1e-5, relative, both hostings alike.
#[test]
fn array_elements_connect_and_arrays_run_under_model_exchange() {
    let dir = scratch("fmu-array-wiring");
    let fmu = fixture("fmi3", "StateSpace").display().to_string();
    let config = write(
        &dir,
        "wired.toml",
        &format!(
            "connections = [\"a.y[3] -> b.u[1]\", \"a.y[1] -> b.u[3]\"]\n\n[run]\nstop_time = 2.0\nstep_size = 0.25\n\n[components.a]\nkind = \"fmu\"\nfmu = {fmu:?}\nA = [0, 0, 0, 0, 0, 0, 0, 0, 0]\nB = [0, 0, 0, 0, 0, 0, 0, 0, 0]\nC = [0, 0, 0, 0, 0, 0, 0, 0, 0]\n\n[components.b]\nkind = \"fmu\"\nfmu = {fmu:?}\ninterface = \"model-exchange\"\n\n[components.b.start]\n\"u[2]\" = 2\n"
        ),
    );
    for hosting in HOSTINGS {
        let out = dir.join(format!("wired-{}", hosting.len()));
        run_ok(&config, &out, hosting, "wired");
        let log = Log::read(&out.join("log.csv"));
        let time = log.column("time");
        for (element, u) in [(1, 3.0), (2, 2.0), (3, 1.0)] {
            let y = log.column(&format!("b.y[{element}]"));
            // The connected inputs reach b from the first step on (at t_0 its start).
            for (r, (&t, &y)) in time.iter().zip(&y).enumerate().skip(1) {
                let expected = u * t.exp();
                assert!(
                    ((y - expected) / expected).abs() < 1e-5,
                    "{hosting:?}: b.y[{element}] at t = {t} (row {r}): {y} vs {expected}"
                );
            }
        }
    }
}

/// FMI 3 arrays of integers and Booleans (an FMU of our own making) are element-wise
/// signals like Float64 arrays: an Int32 array parameter set as a TOML array, array
/// input starts set by element, Int32, Int64, UInt8 and Boolean array outputs logged
/// per element with the values the FMU computes; an element that is not a whole number
/// stops the run naming the variable.
#[test]
fn integer_and_boolean_arrays_are_element_wise_signals() {
    let dir = scratch("fmu-integer-arrays");
    let fmu = common::fmu::integer_arrays(&dir).display().to_string();
    let config = |starts: &str| {
        format!(
            "[run]\nstop_time = 1.0\nstep_size = 0.1\n\n[components.m]\nkind = \"fmu\"\nfmu = {fmu:?}\nk = [2, 0, -3]\n\n[components.m.start]\n{starts}\n"
        )
    };
    let path = write(&dir, "arrays.toml", &config("\"u[2]\" = 7\n\"b[1]\" = 1"));
    for hosting in HOSTINGS {
        let out = dir.join(format!("arrays-{}", hosting.len()));
        run_ok(&path, &out, hosting, "arrays");
        let log = Log::read(&out.join("log.csv"));
        for (r, row_time) in log.column("time").iter().enumerate() {
            // Row r is after r steps.
            let s = r as f64;
            let expected = [
                ("m.n[1]", 2.0 * s),
                ("m.n[2]", 0.0),
                ("m.n[3]", -3.0 * s),
                ("m.v[1]", 0.0),
                ("m.v[2]", 7e12),
                ("m.w[1]", s),
                ("m.w[2]", 255.0 - s),
                ("m.flags[1]", if r % 2 == 0 { 1.0 } else { 0.0 }),
                ("m.flags[2]", if r >= 3 { 1.0 } else { 0.0 }),
                ("m.nb[1]", 0.0),
                ("m.nb[2]", 0.0),
            ];
            for (name, value) in expected {
                assert_eq!(
                    log.column(name)[r],
                    value,
                    "{hosting:?}: {name} at t = {row_time} (row {r})"
                );
            }
        }
    }
    let path = write(&dir, "half.toml", &config("\"u[1]\" = 0.5"));
    let output = orchestrator()
        .arg(&path)
        .arg("--out")
        .arg(dir.join("half"))
        .bounded_output()
        .expect("runs");
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("component 'm' failed")
            && stderr.contains("variable 'u': value 0.5 is not exactly representable as Int32"),
        "{stderr}"
    );
}

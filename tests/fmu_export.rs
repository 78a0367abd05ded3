//! `orchestrator export-fmu`: every component kind as an FMI 2.0 and 3.0 Co-Simulation
//! FMU, checked by a peer. FMPy (pinned in tests/python/requirements.txt, installed by
//! this test into target/python-venv) validates each FMU against the standard's rules
//! and simulates it with the inputs the component had in a bench run of a shipped
//! scenario; its results must equal the bench's own to 1e-12 relative. Also: the same
//! export twice gives the same bytes, and wrong command lines exit with 2.

mod common;

use std::collections::BTreeMap;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::Command;

use common::Bounded;
use common::{orchestrator, repo, scratch, Log};
use cosim::{Causality, StepTiming};
use scenario::{ComponentSpec, InputSource, Scenario};

/// A step that binary floating point holds exactly (2^-10 s): with it, FMPy's
/// communication points `t_0 + k·h` and steps `t_{k+1} − t_k` are the bench's `t_k` and
/// `h` exactly, so the FMU must reproduce the bench bit for bit.
const DYADIC_STEP: f64 = 0.0009765625;

/// The largest difference allowed at the bench's own step, relative to the signal's
/// largest magnitude: FMPy steps by `t_{k+1} − t_k`, which differs from `h` in its last
/// bits at most steps, and a plant integrates with the step it is given.
const TOLERANCE: f64 = 1e-12;

/// One component of a shipped scenario, exported and simulated by FMPy with the inputs
/// it had in the bench.
struct Case {
    config: &'static str,
    component: &'static str,
    /// A real parameter exported with a wrong value and set right through the FMI API
    /// (start values of FMPy) in the FMI 3 case.
    tune: Option<&'static str>,
}

const CASES: &[Case] = &[
    Case {
        config: "hw1_step_50kph",
        component: "plant",
        tune: Some("v_x"),
    },
    Case {
        config: "hw1_step_50kph",
        component: "driver",
        tune: None,
    },
    Case {
        config: "hw2_lp10",
        component: "tracking",
        tune: Some("L_p"),
    },
    Case {
        config: "hw2_lp10",
        component: "controller",
        tune: Some("K_LK"),
    },
    Case {
        config: "hw4_s1",
        component: "plant",
        tune: Some("I_z"),
    },
    Case {
        config: "hw4_s1",
        component: "controller",
        tune: Some("K"),
    },
    Case {
        config: "hw4_s1",
        component: "road",
        tune: Some("target"),
    },
    Case {
        config: "hw5_follow",
        component: "plant",
        tune: Some("m"),
    },
    Case {
        config: "hw5_follow",
        component: "scc",
        tune: Some("time_gap"),
    },
    Case {
        config: "hw5_follow",
        component: "driver",
        tune: None,
    },
    Case {
        config: "hw5_follow",
        component: "lead",
        tune: None,
    },
    Case {
        config: "cr_mb_swd_esc",
        component: "plant",
        tune: Some("I_z"),
    },
    Case {
        config: "cr_mb_swd_esc",
        component: "brakes",
        tune: Some("T_b_max"),
    },
    Case {
        config: "cr_std_cruise",
        component: "plant",
        tune: Some("I_z"),
    },
    Case {
        config: "cr_std_cruise",
        component: "drivetrain",
        tune: Some("K_brake"),
    },
];

/// A value in TOML syntax, as `--set` takes it.
fn toml_number(x: f64) -> String {
    format!("{x:?}")
}

/// The `--set` settings that give an FMU exactly the component's configuration.
fn settings_of(spec: &ComponentSpec) -> Vec<String> {
    let mut settings = Vec::new();
    for (name, value) in scenario::params_file::to_table(&spec.parameters) {
        let is_parameter = spec
            .description
            .variable(&name)
            .is_some_and(|v| v.causality == Causality::Parameter);
        let prefix = if is_parameter { "" } else { "start." };
        settings.push(format!("{prefix}{name}={value}"));
    }
    // An input with no start value (NaN) is left unset: the FMU starts it the same way.
    let set_inputs = spec.description.inputs().zip(&spec.input_starts);
    for (v, x) in set_inputs.filter(|(_, x)| !x.is_nan()) {
        settings.push(format!("start.{}={}", v.name, toml_number(*x)));
    }
    settings
}

fn export(kind: &str, version: &str, settings: &[String], out: &Path) -> Vec<u8> {
    export_saying(kind, version, settings, out).0
}

/// The FMU, and what export-fmu said of it.
fn export_saying(kind: &str, version: &str, settings: &[String], out: &Path) -> (Vec<u8>, String) {
    let output = orchestrator()
        .args(["export-fmu", kind, "--fmi", version, "--out"])
        .arg(out)
        .args(settings.iter().flat_map(|s| ["--set", s.as_str()]))
        .bounded_output()
        .expect("orchestrator runs");
    assert!(
        output.status.success(),
        "export-fmu {kind} failed:\n{}",
        String::from_utf8_lossy(&output.stderr)
    );
    (
        std::fs::read(out).expect("the FMU"),
        String::from_utf8_lossy(&output.stdout).into_owned(),
    )
}

/// A bench run of a shipped config, every output logged.
struct BenchRun {
    scenario: Scenario,
    log: Log,
    summary: serde_json::Value,
}

fn bench_run(config: &str, step: Option<f64>, dir: &Path) -> BenchRun {
    let path = common::config(config);
    register_builtin_kinds();
    let plain = Scenario::load(&path).expect("the shipped config loads");
    let all: Vec<String> = plain
        .components
        .iter()
        .map(|c| format!("\"{}.*\"", c.name))
        .collect();
    let mut overrides = vec![format!("log.signals=[{}]", all.join(", "))];
    if let Some(h) = step {
        overrides.push(format!("run.step_size={h:?}"));
    }
    let scenario = Scenario::load_with(&path, &overrides).expect("the overrides are valid");
    let mut command = orchestrator();
    command
        .arg(&path)
        .args(["--in-process", "-q", "--out"])
        .arg(dir);
    for o in &overrides {
        command.args(["--set", o]);
    }
    // The run completes; a config whose verdicts fail by design exits with 4.
    let output = command.bounded_output().expect("the orchestrator runs");
    let code = output.status.code();
    assert!(
        code == Some(0)
            || (code == Some(common::EXIT_VERDICT)
                && !common::failing_by_design(config).is_empty()),
        "{command:?} failed ({code:?}):\n{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let summary = std::fs::read_to_string(dir.join("summary.json")).expect("summary.json");
    BenchRun {
        scenario,
        log: Log::read(&dir.join("log.csv")),
        summary: serde_json::from_str(&summary).expect("summary is JSON"),
    }
}

/// The component's inputs at every step of the run, as FMPy's input CSV: a row at
/// `t_0 − h` and one at `t_0` with the start values (what the bench initialises with),
/// then the value of every step `t_k` (at `t_0` twice: FMPy takes the row before such an
/// event to initialise and the one after to step).
fn inputs_csv(run: &BenchRun, c: usize, path: &Path) -> bool {
    let spec = &run.scenario.components[c];
    let names: Vec<&str> = spec.description.inputs().map(|v| v.name.as_str()).collect();
    if names.is_empty() {
        return false;
    }
    let time = run.log.column("time");
    let columns: Vec<Vec<f64>> = spec
        .inputs
        .iter()
        .map(|source| match source {
            InputSource::Connected {
                component,
                output,
                transform,
            } => {
                let from = &run.scenario.components[*component];
                let out = from.description.outputs().nth(*output).expect("output");
                let column = run.log.column(&format!("{}.{}", from.name, out.name));
                column
                    .into_iter()
                    .map(|x| {
                        transform
                            .apply(x)
                            .expect("the scenario's values are mapped")
                    })
                    .collect()
            }
            InputSource::Fixed(x) => vec![*x; time.len()],
        })
        .collect();
    let h = run.scenario.run.step_size;
    let row = |t: f64, values: &mut dyn Iterator<Item = f64>| {
        let cells: Vec<String> = values.map(|x| format!("{x:?}")).collect();
        format!("{t:?},{}\n", cells.join(","))
    };
    let mut text = format!("time,{}\n", names.join(","));
    text += &row(time[0] - h, &mut spec.input_starts.iter().copied());
    text += &row(time[0], &mut spec.input_starts.iter().copied());
    for (k, t) in time.iter().enumerate() {
        text += &row(*t, &mut columns.iter().map(|col| col[k]));
    }
    std::fs::write(path, text).expect("inputs CSV");
    true
}

/// What one FMU simulation is compared with.
struct Check {
    name: String,
    kind: String,
    fmi: &'static str,
    run: usize,
    component: usize,
    result: PathBuf,
    exact: bool,
}

fn read_result(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).expect("FMPy's result");
    let mut lines = text.lines();
    let header: Vec<String> = lines
        .next()
        .expect("header")
        .split(',')
        .map(str::to_string)
        .collect();
    let rows = lines
        .map(|l| l.split(',').map(|c| c.parse().expect("a number")).collect())
        .collect();
    (header, rows)
}

struct Worst {
    difference: f64,
    at: String,
}

/// FMPy's result against the bench's log: the same times; a continuous component's
/// outputs row by row, a discrete one's FMPy row `k + 1` (after `doStep(t_k, h)`)
/// against the bench's row `t_k`; calculated parameters against the summary.
fn compare(check: &Check, runs: &[BenchRun]) -> Worst {
    let run = &runs[check.run];
    let spec = &run.scenario.components[check.component];
    let (header, rows) = read_result(&check.result);
    let bench_time = run.log.column("time");
    assert_eq!(rows.len(), bench_time.len(), "{}: rows", check.name);
    for (k, row) in rows.iter().enumerate() {
        assert_eq!(
            row[0].to_bits(),
            bench_time[k].to_bits(),
            "{}: time of row {k}",
            check.name
        );
    }
    let shift = usize::from(spec.description.timing == StepTiming::Discrete);
    let mut worst = Worst {
        difference: 0.0,
        at: String::new(),
    };
    for v in spec.description.outputs() {
        let i = header
            .iter()
            .position(|h| *h == v.name)
            .expect("recorded output");
        let bench = run.log.column(&format!("{}.{}", spec.name, v.name));
        let fmu: Vec<f64> = rows.iter().skip(shift).map(|r| r[i]).collect();
        let bench = &bench[..fmu.len()];
        let peak = bench.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
        for (k, (a, b)) in fmu.iter().zip(bench).enumerate() {
            let same = a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan());
            if check.exact {
                assert!(
                    same,
                    "{}: {} at t_{k}: FMPy {a:e}, bench {b:e}",
                    check.name, v.name
                );
            }
            let difference = if same { 0.0 } else { (a - b).abs() / peak };
            if difference.is_nan() || difference > worst.difference {
                worst = Worst {
                    difference,
                    at: format!(
                        "{} at t_{k} (FMPy {a:e}, bench {b:e}, peak {peak:e})",
                        v.name
                    ),
                };
            }
        }
    }
    let components = run.summary["components"].as_array().expect("components");
    let summary = components
        .iter()
        .find(|c| c["name"] == spec.name.as_str())
        .expect("the component in the summary");
    for v in spec
        .description
        .with_causality(Causality::CalculatedParameter)
    {
        let i = header.iter().position(|h| *h == v.name).expect("recorded");
        let bench = summary["calculated_parameters"][&v.name]
            .as_f64()
            .expect("calculated");
        assert_eq!(
            rows[0][i].to_bits(),
            bench.to_bits(),
            "{}: {}",
            check.name,
            v.name
        );
    }
    worst
}

/// One simulation for FMPy (see tests/python/fmu_check.py).
struct Job<'a> {
    name: &'a str,
    fmu: &'a Path,
    inputs: Option<&'a Path>,
    run: &'a BenchRun,
    outputs: &'a [String],
    start_values: &'a BTreeMap<String, f64>,
    result: &'a Path,
    expect_error: Option<&'a str>,
}

impl Job<'_> {
    fn json(&self) -> serde_json::Value {
        let settings = &self.run.scenario.run;
        serde_json::json!({
            "name": self.name,
            "fmu": self.fmu,
            "inputs": self.inputs,
            "start_time": settings.start_time,
            "stop_time": settings.time(settings.steps),
            "step_size": settings.step_size,
            "start_values": self.start_values,
            "outputs": self.outputs,
            "result": self.result,
            "expect_error": self.expect_error,
        })
    }
}

#[test]
fn fmpy_validates_every_kind_and_matches_the_bench() {
    let python = common::fmu::fmpy_python();
    let dir = scratch("fmu-fmpy");
    let mut runs: Vec<BenchRun> = Vec::new();
    let mut run_index: BTreeMap<(String, bool), usize> = BTreeMap::new();
    let mut jobs = Vec::new();
    let mut checks = Vec::new();
    let mut plan: Vec<(&Case, &'static str, bool)> = Vec::new();
    let mut alone_jobs: Vec<(String, PathBuf, PathBuf, usize)> = Vec::new();
    for case in CASES {
        plan.push((case, "2", false));
        plan.push((case, "3", false));
    }
    // Bit for bit at a step floating point holds exactly: every kind of three scenarios.
    for case in CASES.iter().filter(|c| c.config != "hw2_lp10") {
        plan.push((case, "2", true));
    }
    for (case, fmi, exact) in plan {
        let key = (case.config.to_string(), exact);
        let r = *run_index.entry(key).or_insert_with(|| {
            let out = dir.join(format!(
                "{}-{}",
                case.config,
                if exact { "dyadic" } else { "own" }
            ));
            runs.push(bench_run(case.config, exact.then_some(DYADIC_STEP), &out));
            runs.len() - 1
        });
        let run = &runs[r];
        let c = run
            .scenario
            .components
            .iter()
            .position(|s| s.name == case.component)
            .expect("component");
        let spec = &run.scenario.components[c];
        let kind = spec.kind.name();
        let name = format!(
            "{}.{} ({kind}) FMI {fmi}{}",
            case.config,
            case.component,
            if exact { " dyadic step" } else { "" }
        );
        let stem = dir.join(name.replace([' ', '(', ')', '.'], "_"));
        let mut settings = settings_of(spec);
        let mut start_values = BTreeMap::new();
        if let (Some(tuned), "3") = (case.tune, fmi) {
            let real = spec.parameters.real(tuned).expect("a real parameter");
            settings.push(format!("{tuned}={}", toml_number(real * 1.25)));
            start_values.insert(tuned.to_string(), real);
        }
        let fmu = stem.with_extension("fmu");
        export(kind, fmi, &settings, &fmu);
        let inputs = stem.with_extension("inputs.csv");
        let has_inputs = inputs_csv(run, c, &inputs);
        let outputs: Vec<String> = spec
            .description
            .variables
            .iter()
            .filter(|v| {
                matches!(
                    v.causality,
                    Causality::Output | Causality::CalculatedParameter
                )
            })
            .map(|v| v.name.clone())
            .collect();
        if !exact {
            assert_ranges(&fmu, spec, &name);
            // The kind's tunable real parameters are tunable in the FMU, the others fixed.
            let tunable: Vec<&str> = spec
                .description
                .tunables()
                .map(|v| v.name.as_str())
                .collect();
            for (parameter, variability) in parameter_variability(&fmu) {
                let expected = if tunable.contains(&parameter.as_str()) {
                    "tunable"
                } else {
                    "fixed"
                };
                assert_eq!(variability, expected, "{name}: {parameter}");
            }
            // The FMU alone, every input at the start it declares (none NaN): it simulates.
            let own: Vec<String> = settings_of(spec)
                .into_iter()
                .filter(|s| {
                    !spec
                        .description
                        .inputs()
                        .any(|v| s.starts_with(&format!("start.{}=", v.name)))
                })
                .collect();
            let alone = stem.with_extension("alone.fmu");
            export(kind, fmi, &own, &alone);
            let alone_result = stem.with_extension("alone.csv");
            alone_jobs.push((
                format!("{name}, inputs at their start"),
                alone,
                alone_result,
                r,
            ));
        }
        let result = stem.with_extension("result.csv");
        jobs.push(
            Job {
                name: &name,
                fmu: &fmu,
                inputs: has_inputs.then_some(inputs.as_path()),
                run,
                outputs: &outputs,
                start_values: &start_values,
                result: &result,
                expect_error: None,
            }
            .json(),
        );
        checks.push(Check {
            name,
            kind: kind.to_string(),
            fmi,
            run: r,
            component: c,
            result,
            exact,
        });
    }
    for (name, fmu, result, r) in &alone_jobs {
        jobs.push(
            Job {
                name,
                fmu,
                inputs: None,
                run: &runs[*r],
                outputs: &[],
                start_values: &BTreeMap::new(),
                result,
                expect_error: None,
            }
            .json(),
        );
    }
    // Errors of the component reach the importer as fmiError with the message logged:
    // a parameter it refuses (set through the FMI API), and an input it refuses in a step.
    let hw4 = run_index[&("hw4_s1".to_string(), false)];
    let plant = &runs[hw4].scenario.components[0];
    assert_eq!(plant.name, "plant");
    for fmi in ["2", "3"] {
        let fmu = dir.join(format!("refused-{fmi}.fmu"));
        export(plant.kind.name(), fmi, &settings_of(plant), &fmu);
        let bad_mass = BTreeMap::from([("m".to_string(), -1.0)]);
        let nothing = dir.join("never.csv");
        jobs.push(
            Job {
                name: &format!("refused mass FMI {fmi}"),
                fmu: &fmu,
                inputs: None,
                run: &runs[hw4],
                outputs: &[],
                start_values: &bad_mass,
                result: &nothing,
                expect_error: Some("refuses its parameters: parameter m = -1 kg is outside its plausible range 10 to 100000 kg"),
            }
            .json(),
        );
        let inputs = dir.join("negative-mu.csv");
        std::fs::write(
            &inputs,
            "time,delta_f,mu,M_z\n0,0.1,0.85,0\n0.5,0.1,0.85,0\n0.5,0.1,-1,0\n10,0.1,-1,0\n",
        )
        .expect("inputs");
        jobs.push(
            Job {
                name: &format!("negative mu FMI {fmi}"),
                fmu: &fmu,
                inputs: Some(&inputs),
                run: &runs[hw4],
                outputs: &[],
                start_values: &BTreeMap::new(),
                result: &nothing,
                expect_error: Some("input mu must be finite and >= 0, got -1"),
            }
            .json(),
        );
    }
    let job = dir.join("job.json");
    std::fs::write(&job, serde_json::json!({ "cases": jobs }).to_string()).expect("job");
    let output = Command::new(&python)
        .arg(repo().join("tests/python/fmu_check.py"))
        .arg(&job)
        .bounded_output()
        .expect("python runs");
    assert!(
        output.status.success(),
        "FMPy's checks failed:\n{}\n{}",
        String::from_utf8_lossy(&output.stdout),
        String::from_utf8_lossy(&output.stderr)
    );
    println!("{}", String::from_utf8_lossy(&output.stdout).trim());
    let mut table = String::from(
        "worst difference of FMPy's result from the bench's, relative to the signal's peak:\n",
    );
    let mut failures = Vec::new();
    for check in &checks {
        let worst = compare(check, &runs);
        table += &format!(
            "  {:<24} FMI {} {:<12} {:>9.2e}  {}\n",
            check.kind,
            check.fmi,
            if check.exact {
                "dyadic step"
            } else {
                "own step"
            },
            worst.difference,
            worst.at
        );
        if worst.difference.is_nan() || worst.difference > TOLERANCE {
            failures.push(format!(
                "{}: {:e} at {}",
                check.name, worst.difference, worst.at
            ));
        }
    }
    println!("{table}");
    std::fs::write(dir.join("differences.txt"), &table).expect("table");
    assert!(
        failures.is_empty(),
        "beyond {TOLERANCE:e}:\n{}\n{table}",
        failures.join("\n")
    );
}

/// The recorded values of one action of tests/python/fmu_tune.py, by name.
type Values = BTreeMap<String, f64>;

/// One action of an instance driven by tests/python/fmu_tune.py, as its report gives it.
struct Record {
    action: serde_json::Value,
    /// "ok", or the exception FMPy raised for the failed call.
    status: String,
    log: Vec<String>,
    values: Values,
}

impl Record {
    fn is_step(&self) -> bool {
        self.action.get("step").is_some()
    }
}

fn records(instance: &serde_json::Value) -> Vec<Record> {
    instance
        .as_array()
        .expect("an instance's actions")
        .iter()
        .map(|r| Record {
            action: r["action"].clone(),
            status: r["status"].as_str().expect("status").to_string(),
            log: r["log"]
                .as_array()
                .expect("log")
                .iter()
                .map(|l| l.as_str().expect("a line").to_string())
                .collect(),
            values: r["values"]
                .as_object()
                .expect("values")
                .iter()
                .map(|(name, b)| (name.clone(), f64::from_bits(b.as_u64().expect("bits"))))
                .collect(),
        })
        .collect()
}

/// sliding_mode_yaw's command (docs/MODELS.md, HW4) from what the FMU reports:
/// `M_z = M_z_eq − I_z K sat(s/Φ)` limited to `±M_z_max`, in the model's order of
/// operations, so it must hold bit for bit; and the mode, 1 outside the boundary layer.
fn sliding_mode_law(v: &Values) -> (f64, f64) {
    let wanted = v["M_z_eq"] - v["I_z"] * v["K"] * (v["s"] / v["Phi"]).clamp(-1.0, 1.0);
    let mode = if v["s"].abs() > v["Phi"] { 1.0 } else { 2.0 };
    (wanted.max(-v["M_z_max"]).min(v["M_z_max"]), mode)
}

/// The variability of each real parameter in an FMU's description.
fn parameter_variability(fmu: &Path) -> BTreeMap<String, String> {
    let bytes = std::fs::read(fmu).expect("the FMU");
    let mut archive = zip::ZipArchive::new(std::io::Cursor::new(bytes)).expect("a zip");
    let mut xml = String::new();
    archive
        .by_name("modelDescription.xml")
        .expect("modelDescription.xml")
        .read_to_string(&mut xml)
        .expect("UTF-8");
    let document = roxmltree::Document::parse(&xml).expect("XML");
    document
        .descendants()
        .filter(|n| n.attribute("causality") == Some("parameter"))
        // FMI 2: a ScalarVariable with a Real; FMI 3: a Float64.
        .filter(|n| n.has_tag_name("Float64") || n.children().any(|c| c.has_tag_name("Real")))
        .map(|n| {
            let name = n.attribute("name").expect("a name").to_string();
            (name, n.attribute("variability").unwrap_or("").to_string())
        })
        .collect()
}

/// An FMU of sliding_mode_yaw (hw4_s1's controller) driven by FMPy's low-level API
/// with fixed inputs: K, Phi and M_z_max set between steps change M_z at the next step
/// exactly as the law says, and the old values give the old M_z back; a fixed
/// parameter set while stepping and a tunable value the model refuses are fmiError
/// with the reason logged, the value unchanged. FMPy validates both descriptions.
#[test]
fn tunable_parameters_are_set_between_steps_through_fmpy() {
    let python = common::fmu::fmpy_python();
    let dir = scratch("fmu-tunable");
    register_builtin_kinds();
    let scenario = Scenario::load(&common::config("hw4_s1")).expect("hw4_s1 loads");
    let controller = scenario
        .components
        .iter()
        .find(|c| c.name == "controller")
        .expect("the controller");
    assert_eq!(controller.kind.name(), "sliding_mode_yaw");
    let real = |name: &str| controller.parameters.real(name).expect("a real parameter");
    let (k, phi, m_z_max, v_x) = (real("K"), real("Phi"), real("M_z_max"), real("v_x"));
    let tunable: Vec<String> = controller
        .description
        .tunables()
        .map(|v| v.name.clone())
        .collect();
    assert_eq!(tunable, ["K", "Phi", "rho", "M_z_max"]);
    let set = |name: &str, value: f64| serde_json::json!({ "set": name, "value": value });
    let step = |n: u32| serde_json::json!({ "step": n });
    // Fixed inputs: s = gamma − gamma_des outside the boundary layer, the command
    // within its limit.
    let inputs = serde_json::json!({ "beta": 0.0, "gamma": 0.2, "delta_f": 0.02, "mu": 0.85 });
    let tuning = vec![
        step(3),
        set("K", 2.5),
        step(1),
        set("Phi", 1.0),
        step(1),
        set("M_z_max", 10.0),
        step(1),
        set("K", k),
        set("Phi", phi),
        set("M_z_max", m_z_max),
        step(1),
    ];
    let fixed = vec![step(1), set("v_x", v_x * 2.0), step(1)];
    let refused = vec![step(1), set("K", -1.0), step(1)];
    let record = [
        "time", "K", "Phi", "rho", "M_z_max", "I_z", "v_x", "M_z", "M_z_eq", "s", "mode",
    ];
    for fmi in ["2", "3"] {
        let fmu = dir.join(format!("sliding_mode_yaw-{fmi}.fmu"));
        let (_, said) = export_saying("sliding_mode_yaw", fmi, &settings_of(controller), &fmu);
        assert!(said.contains("parameters (4 tunable)"), "{said}");
        let variability = parameter_variability(&fmu);
        for (name, v) in &variability {
            let expected = if tunable.contains(name) {
                "tunable"
            } else {
                "fixed"
            };
            assert_eq!(v, expected, "FMI {fmi}: {name}");
        }
        assert!(variability.contains_key("v_x") && variability.contains_key("K"));
        let job = dir.join(format!("tune-{fmi}.json"));
        let report = dir.join(format!("tune-{fmi}.report.json"));
        let text = serde_json::json!({
            "fmu": fmu,
            "step_size": scenario.run.step_size,
            "inputs": inputs,
            "record": record,
            "instances": [tuning, fixed, refused],
        });
        std::fs::write(&job, text.to_string()).expect("job");
        let output = Command::new(&python)
            .arg(repo().join("tests/python/fmu_tune.py"))
            .arg(&job)
            .arg(&report)
            .bounded_output()
            .expect("python runs");
        assert!(
            output.status.success(),
            "FMI {fmi}: fmu_tune.py failed:\n{}",
            String::from_utf8_lossy(&output.stderr)
        );
        let report: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&report).expect("report")).expect("JSON");
        assert_eq!(
            report["problems"],
            serde_json::json!([]),
            "FMI {fmi}: FMPy's validation"
        );
        let instances = report["instances"].as_array().expect("instances");

        let run = records(&instances[0]);
        for (i, r) in run.iter().enumerate() {
            assert_eq!(r.status, "ok", "FMI {fmi}, action {i}: {:?}", r.log);
            if r.is_step() {
                let (m_z, mode) = sliding_mode_law(&r.values);
                assert_eq!(
                    r.values["M_z"].to_bits(),
                    m_z.to_bits(),
                    "FMI {fmi}, action {i}: M_z {} where the law gives {m_z} ({:?})",
                    r.values["M_z"],
                    r.values
                );
                assert_eq!(r.values["mode"], mode, "FMI {fmi}, action {i}: mode");
            }
        }
        let m_z = |i: usize| run[i].values["M_z"];
        assert_eq!(run[0].values["K"], k);
        assert!(m_z(0).abs() < m_z_max, "M_z(0) = {} saturates", m_z(0));
        assert!(
            run[0].values["s"].abs() > 1.1 * phi && run[0].values["s"].abs() < 1.0,
            "s = {} is not outside the default layer and inside the wide one",
            run[0].values["s"]
        );
        // A set takes effect at the next step: the outputs are those of the last one.
        assert_eq!(run[1].values["K"], 2.5, "FMI {fmi}: K reads as set");
        assert_eq!(
            m_z(1).to_bits(),
            m_z(0).to_bits(),
            "FMI {fmi}: before the step"
        );
        assert!(m_z(2) != m_z(0), "FMI {fmi}: K = 2.5 changes nothing");
        assert!(m_z(2).abs() < m_z_max, "FMI {fmi}: M_z(K = 2.5) saturates");
        assert!(m_z(4) != m_z(2), "FMI {fmi}: Phi = 1 changes nothing");
        assert_eq!(m_z(6).abs(), 10.0, "FMI {fmi}: the new limit");
        assert_eq!(
            m_z(10).to_bits(),
            m_z(0).to_bits(),
            "FMI {fmi}: the old values give the old command"
        );
        assert_eq!(run[10].values["time"], 7.0 * scenario.run.step_size);
        println!(
            "FMI {fmi}: M_z = {} (K {k}), {} (K 2.5), {} (Phi 1), {} (M_z_max 10), {} (back)",
            m_z(0),
            m_z(2),
            m_z(4),
            m_z(6),
            m_z(10)
        );

        for (actions, variable, old, message) in [
            (
                &instances[1],
                "v_x",
                v_x,
                "fmiSetReal: 'v_x' (parameter) cannot be set in Step: fixed parameters and start values are fixed once initialised (the tunable parameters can: K, Phi, rho, M_z_max)",
            ),
            (
                &instances[2],
                "K",
                k,
                "fmiSetReal: sliding_mode_yaw refuses K = -1 while stepping: parameter K = -1",
            ),
        ] {
            let r = records(actions);
            let setter = if fmi == "2" {
                "fmi2SetReal"
            } else {
                "fmi3SetFloat64"
            };
            let message = message.replace("fmiSetReal", setter);
            assert_eq!(r[0].status, "ok");
            assert!(
                r[1].status.contains("status 3 (error)"),
                "FMI {fmi}: setting {variable} while stepping: {}",
                r[1].status
            );
            assert!(
                r[1].log.iter().any(|l| l.contains(&message)),
                "FMI {fmi}: wanted '{message}' in {:?}",
                r[1].log
            );
            assert_eq!(r[1].values[variable], old, "FMI {fmi}: {variable} unchanged");
            assert_eq!(
                r[1].values["M_z"].to_bits(),
                r[0].values["M_z"].to_bits(),
                "FMI {fmi}: the outputs unchanged"
            );
            // fmiError: the instance is in its error state, as the standard has it.
            assert!(
                r[2].status.contains("status 3 (error)")
                    && r[2].log.iter().any(|l| l.contains("cannot step in Error")),
                "FMI {fmi}: a step after the error: {} {:?}",
                r[2].status,
                r[2].log
            );
        }
    }
}

/// Timed overrides of the controller's tunable parameters in hw4_s1 (the bench calls
/// `fmi2SetReal` / `fmi3SetFloat64` between steps on an FMU).
const TUNED: &str = r#"
[[overrides]]
at = 2.0
signal = "controller.K"
value = 5.0

[[overrides]]
at = 4.0
signal = "controller.Phi"
value = 0.2

[[overrides]]
at = 6.0
signal = "controller.M_z_max"
value = 3000.0
"#;

/// A run that completes (its verdicts may fail by design); its log.
fn completed_log(config: &Path, dir: &Path) -> Vec<u8> {
    let output = orchestrator()
        .arg(config)
        .args(["--in-process", "-q", "--out"])
        .arg(dir)
        .bounded_output()
        .expect("the orchestrator runs");
    assert!(
        matches!(output.status.code(), Some(0) | Some(common::EXIT_VERDICT)),
        "{} failed:\n{}",
        config.display(),
        String::from_utf8_lossy(&output.stderr)
    );
    std::fs::read(dir.join("log.csv")).expect("log.csv")
}

/// hw4_s1's controller exported, FMI 2 and 3, and run back as `kind = "fmu"` with timed
/// overrides of K, Phi and M_z_max: the bench sets the exported FMU's tunable parameters
/// mid-run, and the log is the built-in controller's with the same overrides, byte for
/// byte (and not the log without them).
#[test]
fn an_exported_controller_tuned_mid_run_gives_the_built_in_controllers_log() {
    let dir = scratch("fmu-tuned-run");
    register_builtin_kinds();
    let hw4 = common::config("hw4_s1");
    let scenario = Scenario::load(&hw4).expect("hw4_s1 loads");
    let controller = scenario
        .components
        .iter()
        .find(|c| c.name == "controller")
        .expect("the controller");
    let extends = format!("extends = {:?}\n", hw4.display().to_string());
    let tuned = common::write(&dir, "hw4_tuned.toml", &format!("{extends}{TUNED}"));
    let built_in = completed_log(&tuned, &dir.join("built-in"));
    let plain = completed_log(&hw4, &dir.join("plain"));
    assert!(built_in != plain, "the overrides change nothing");
    let sat_table = repo().join("configs/sat_table.csv");
    for fmi in ["2", "3"] {
        let fmu = dir.join(format!("controller-{fmi}.fmu"));
        export("sliding_mode_yaw", fmi, &settings_of(controller), &fmu);
        let config = common::write(
            &dir,
            &format!("hw4_fmu_{fmi}.toml"),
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
kind = "nonlinear_bicycle"
m = 2450
I_z = 4331.6
L = 2.85
l_f = 1.070
C_f = 73305
C_r = 58850
v_x_kph = 100
sat_table = {:?}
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
kind = "fmu"
fmu = {:?}
{TUNED}"#,
                sat_table.display().to_string(),
                fmu.display().to_string(),
            ),
        );
        let imported = completed_log(&config, &dir.join(format!("fmu-{fmi}")));
        assert!(
            imported == built_in,
            "FMI {fmi}: the exported controller's log with the overrides differs from the built-in's"
        );
    }
}

/// Every real parameter, input and state of the kind with a plausible range carries its
/// finite ends as `min` / `max`; every input has a finite start.
fn assert_ranges(fmu: &Path, spec: &ComponentSpec, name: &str) {
    let bytes = std::fs::read(fmu).expect("the FMU");
    let mut archive = zip::ZipArchive::new(std::io::Cursor::new(bytes)).expect("a zip");
    let mut xml = String::new();
    archive
        .by_name("modelDescription.xml")
        .expect("modelDescription.xml")
        .read_to_string(&mut xml)
        .expect("UTF-8");
    let document = roxmltree::Document::parse(&xml).expect("XML");
    let attribute = |variable: &str, key: &str| -> Option<f64> {
        let node = document
            .descendants()
            .find(|n| n.attribute("name") == Some(variable) && n.has_attribute("valueReference"))?;
        // FMI 2 keeps the typed attributes on the child element, FMI 3 on the variable.
        let typed = node.children().find(|c| c.is_element()).unwrap_or(node);
        let text = typed.attribute(key).or_else(|| node.attribute(key))?;
        Some(text.parse().expect("a number"))
    };
    for v in &spec.description.variables {
        let ranged = matches!(v.causality, Causality::Input)
            || (v.causality == Causality::Parameter && v.ty == cosim::VariableType::Real)
            || v.start_settable;
        if let (true, Some((low, high))) = (ranged, v.range) {
            assert_eq!(
                attribute(&v.name, "min"),
                Some(low),
                "{name}: {} min",
                v.name
            );
            assert_eq!(
                attribute(&v.name, "max"),
                Some(high),
                "{name}: {} max",
                v.name
            );
        }
        if v.causality == Causality::Input {
            let start = attribute(&v.name, "start").expect("an input's start");
            assert!(
                start.is_finite(),
                "{name}: input {} starts at {start}",
                v.name
            );
        }
    }
}

fn entries(fmu: &[u8]) -> Vec<(String, zip::DateTime, Vec<u8>)> {
    let mut archive = zip::ZipArchive::new(std::io::Cursor::new(fmu)).expect("a zip");
    (0..archive.len())
        .map(|i| {
            let mut file = archive.by_index(i).expect("entry");
            let mut bytes = Vec::new();
            file.read_to_end(&mut bytes).expect("entry bytes");
            let time = file.last_modified().unwrap_or_default();
            (file.name().expect("a UTF-8 name").to_string(), time, bytes)
        })
        .collect()
}

#[test]
fn exports_are_deterministic_and_self_contained() {
    let dir = scratch("fmu-determinism");
    let run = bench_run("hw4_s1", None, &dir.join("run"));
    let controller = run
        .scenario
        .components
        .iter()
        .find(|c| c.name == "controller")
        .expect("the controller");
    assert_eq!(controller.kind.name(), "sliding_mode_yaw");
    let settings = settings_of(controller);
    for fmi in ["2", "3"] {
        let first = export(
            "sliding_mode_yaw",
            fmi,
            &settings,
            &dir.join(format!("a{fmi}.fmu")),
        );
        let second = export(
            "sliding_mode_yaw",
            fmi,
            &settings,
            &dir.join(format!("b{fmi}.fmu")),
        );
        assert!(first == second, "FMI {fmi}: two exports differ");
        let listed = entries(&first);
        let names: Vec<&str> = listed.iter().map(|(n, _, _)| n.as_str()).collect();
        let platform = if fmi == "2" {
            "linux64"
        } else {
            "x86_64-linux"
        };
        assert_eq!(
            names,
            [
                "modelDescription.xml".to_string(),
                format!("binaries/{platform}/sliding_mode_yaw.so"),
                "resources/simbench.toml".into(),
                "resources/sat_table/sat_table.csv".into(),
            ]
        );
        let repo_path = repo().display().to_string();
        for (name, time, bytes) in &listed {
            assert_eq!(*time, zip::DateTime::default(), "{name}: timestamp");
            if !name.ends_with(".so") {
                let text = String::from_utf8_lossy(bytes);
                assert!(
                    !text.contains(&repo_path),
                    "{name} names the repository's path"
                );
                assert!(!text.contains("/tmp"), "{name} names a temporary path");
            }
        }
        let table = std::fs::read(repo().join("configs/sat_table.csv")).expect("sat table");
        assert_eq!(listed[3].2, table, "the table travels with the FMU");
        let xml = String::from_utf8_lossy(&listed[0].2).into_owned();
        assert!(xml.contains(&format!("fmiVersion=\"{fmi}.0\"")));
        assert!(
            xml.contains("name=\"surface\""),
            "choices are listed as constants"
        );
        assert!(xml.contains("fixed at export"), "…and say so");
    }
    // A different setting, a different FMU.
    let mut other = settings.clone();
    other.push("surface=\"s2\"".into());
    let a = export("sliding_mode_yaw", "3", &settings, &dir.join("c.fmu"));
    let b = export("sliding_mode_yaw", "3", &other, &dir.join("d.fmu"));
    assert!(a != b);
}

#[test]
fn wrong_exports_exit_2_with_a_clear_error() {
    let dir = scratch("fmu-errors");
    let vehicle = [
        "m=1723.8",
        "I_z=4175",
        "L=2.7",
        "l_f=1.24",
        "C_f=67248",
        "C_r=53248",
        "v_x_kph=50",
    ];
    let attempt = |kind: &str, extra: &[&str]| {
        let out = dir.join("x.fmu");
        let output = orchestrator()
            .args(["export-fmu", kind, "--out"])
            .arg(&out)
            .args(extra.iter().flat_map(|s| ["--set", *s]))
            .bounded_output()
            .expect("orchestrator runs");
        assert!(!out.exists(), "{kind} {extra:?}: an FMU was written");
        (
            output.status.code(),
            String::from_utf8_lossy(&output.stderr).into_owned(),
        )
    };
    let with = |extra: &[&'static str]| -> Vec<&'static str> {
        vehicle
            .iter()
            .copied()
            .chain(extra.iter().copied())
            .collect()
    };
    let expectations: Vec<(&str, Vec<&str>, &str)> = vec![
        (
            "warp_drive",
            vec![],
            "unknown component kind 'warp_drive'; known kinds: linear_bicycle",
        ),
        (
            "linear_bicycle",
            with(&["foo=1"]),
            "--set foo=1: 'linear_bicycle' has no parameter 'foo' (it has: m, I_z",
        ),
        (
            "linear_bicycle",
            with(&["delta_f=1"]),
            "'delta_f' is an input of linear_bicycle, not a parameter",
        ),
        (
            "linear_bicycle",
            with(&["m=-5"]),
            "--set m=-5: m = -5 kg is outside its plausible range 10 to 100000 kg",
        ),
        (
            "linear_bicycle",
            with(&["design=\"everything\""]),
            "'everything' is not one of: none, l_f, stiffness_split",
        ),
        (
            "linear_bicycle",
            with(&["L=\"long\""]),
            "'L' must be a number in m",
        ),
        ("linear_bicycle", with(&["v_x=50 km/h"]), "invalid TOML"),
        (
            "linear_bicycle",
            vec!["m"],
            "--set 'm' is not of the form name=value",
        ),
        (
            "linear_bicycle",
            vec![],
            "parameter 'm' [kg] (vehicle mass) is not set",
        ),
    ];
    for (kind, extra, message) in &expectations {
        let (code, stderr) = attempt(kind, extra);
        assert_eq!(code, Some(2), "{kind} {extra:?}:\n{stderr}");
        assert!(
            stderr.contains(message),
            "{kind} {extra:?}: wanted '{message}' in:\n{stderr}"
        );
    }
    let (_, stderr) = attempt("linear_bicycle", &[]);
    assert!(
        stderr.contains("hint: give every parameter without a default"),
        "{stderr}"
    );
    // A version FMI does not have, and a library that is not there.
    let output = orchestrator()
        .args(["export-fmu", "lane_keeping", "--fmi", "4", "--out"])
        .arg(dir.join("y.fmu"))
        .bounded_output()
        .expect("runs");
    assert_eq!(output.status.code(), Some(2));
    let output = orchestrator()
        .args([
            "export-fmu",
            "lane_keeping",
            "--set",
            "K_LK=0.04",
            "--set",
            "delta_max=0.5",
        ])
        .args(["--library", "/nonexistent/libsimbench_fmu.so", "--out"])
        .arg(dir.join("z.fmu"))
        .bounded_output()
        .expect("runs");
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("cargo build --release --workspace"),
        "{stderr}"
    );
    assert!(!dir.join("z.fmu").exists());
}

/// The built-in kinds, registered once, as the orchestrator registers them at its start.
fn register_builtin_kinds() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let builtin = scenario::kinds::builtin::BuiltinKinds::new(simbench_fmu::builtin_kinds());
        scenario::kinds::register(std::sync::Arc::new(builtin));
    });
}

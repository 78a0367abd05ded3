//! `orchestrator export-ssp`: shipped scenarios as SSP 1.0 packages, checked two ways.
//!
//! * **Round trip**: `orchestrator run X.ssp` (the bench importing its own export) gives
//!   the original config's log byte for byte.
//! * **Peer**: FMPy (pinned in tests/python/requirements.txt) validates the SSD and the
//!   SSV against the SSP 1.0 schemas and simulates the package with
//!   `fmpy.ssp.simulation.simulate_ssp`, parameters from the package's SSV, start, stop
//!   and step from the SSD; its results are compared with the bench's log.
//!
//! Why FMPy cannot match exactly, and the bound: FMPy's master is Jacobi-type. It steps
//! every FMU with the inputs the connections last handed on, then applies the
//! connections; its connectors start at 0, not at the outputs after initialisation. The
//! bench steps discrete components (controllers, sources) in dependency levels at the
//! same instant, so a controller's output at `t_k` reaches the plant within step `k`;
//! in FMPy it arrives one step (h) later. Every closed loop therefore runs with an extra
//! delay of one step, and the first steps run on zero inputs. A mode switch one step
//! apart (hw5's `scc.mode`) or the start's zero inputs differ by the signal's full size
//! for a step, so the worst instant says nothing; we bound the RMS over the run (from
//! step SKIP) of each output's difference at the same instant (FMPy's row `k` holds a
//! plant's state at `t_{k+1}` and a discrete output at `t_k`) relative to the signal's
//! largest magnitude in the bench. A wrong export is caught: the same simulation with
//! one parameter of the SSV 20 % off must exceed the bound.

mod common;

use std::path::Path;

use common::{orchestrator, python, scratch, Bounded, Log};
use cosim::{Causality, StepTiming};
use scenario::Scenario;

/// The largest RMS difference allowed between FMPy's outputs and the bench's, relative
/// to each signal's largest magnitude. Measured (worst output of each config, h as
/// configured): hw1_step_50kph 2.4e-3 (plant.beta_dot), hw2_lp10 8.3e-3
/// (plant.beta_dot), hw4_s1 2.8e-3 (plant.gamma_dot), hw5_follow 7.5e-3
/// (scc.actuator); with the tampered parameter 8.2e-2, 3.8e-2, 1.6e-2 and 6.6e-2. Both
/// runs are deterministic, so the margins hold on any machine.
const BOUND: f64 = 1.2e-2;

/// FMPy's first step runs on connectors at 0 and its second on the outputs of that
/// step: left out of the RMS.
const SKIP: usize = 2;

struct Case {
    config: &'static str,
    /// A parameter of the SSV (qualified name) that the wrong export changes by 20 %.
    tampered: &'static str,
}

const CASES: &[Case] = &[
    Case {
        config: "hw1_step_50kph",
        tampered: "plant.C_f",
    },
    Case {
        config: "hw2_lp10",
        tampered: "controller.K_LK",
    },
    Case {
        config: "hw4_s1",
        tampered: "plant.I_z",
    },
    Case {
        config: "hw5_follow",
        tampered: "plant.m",
    },
];

/// Validates the package's SSD and SSV (FMPy validates both against the SSP 1.0
/// schemas it ships), then simulates it and writes the results as CSV. Start and stop
/// come from the SSD's DefaultExperiment and the step from its OMSimulator annotation:
/// FMPy reads neither itself.
const SIMULATE: &str = r#"
import sys, zipfile
import xml.etree.ElementTree as ET
from fmpy.ssp.ssd import read_ssd, read_ssv
from fmpy.ssp.simulation import simulate_ssp

ssp, out = sys.argv[1], sys.argv[2]
tamper = sys.argv[3] if len(sys.argv) > 3 else None
read_ssd(ssp)
parameters = read_ssv(ssp, resource='parameters.ssv')
if tamper:
    name, factor = tamper.split('=')
    found = [p for p in parameters.parameters if p.name == name]
    assert found, 'no parameter ' + name
    found[0].value = str(float(found[0].value) * float(factor))
with zipfile.ZipFile(ssp) as z:
    root = ET.fromstring(z.read('SystemStructure.ssd'))
experiment = [e for e in root if e.tag.endswith('}DefaultExperiment')][0]
master = [e for e in root.iter() if e.tag.endswith('}FixedStepMaster')][0]
result = simulate_ssp(ssp, start_time=float(experiment.get('startTime')),
                      stop_time=float(experiment.get('stopTime')),
                      step_size=float(master.get('stepSize')), parameter_set=parameters)
with open(out, 'w') as f:
    f.write(','.join(result.dtype.names) + '\n')
    for row in result:
        f.write(','.join(repr(float(x)) for x in row) + '\n')
"#;

fn register_builtin_kinds() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let builtin = scenario::kinds::builtin::BuiltinKinds::new(simbench_fmu::builtin_kinds());
        scenario::kinds::register(std::sync::Arc::new(builtin));
        scenario::kinds::register(std::sync::Arc::new(kind_fmu::FmuKinds));
    });
}

/// Every output of every component logged: the columns FMPy records too.
fn log_all(scenario: &Scenario) -> String {
    let all: Vec<String> = scenario
        .components
        .iter()
        .map(|c| format!("\"{}.*\"", c.name))
        .collect();
    format!("log.signals=[{}]", all.join(", "))
}

/// A run in-process, every output logged; the exit code must be 0 or, for a config
/// whose verdicts fail by design, 4.
fn bench_run(config: &Path, log: &str, out: &Path, verdicts_may_fail: bool) -> Vec<u8> {
    let mut command = orchestrator();
    command
        .arg(config)
        .args(["--in-process", "-q", "--set", log, "--out"])
        .arg(out);
    let output = command.bounded_output().expect("the orchestrator runs");
    let code = output.status.code();
    assert!(
        code == Some(0) || (verdicts_may_fail && code == Some(common::EXIT_VERDICT)),
        "{command:?} failed ({code:?}):\n{}",
        String::from_utf8_lossy(&output.stderr)
    );
    std::fs::read(out.join("log.csv")).expect("log.csv")
}

fn export(config: &Path, out: &Path) {
    let output = orchestrator()
        .arg("export-ssp")
        .arg(config)
        .arg("--out")
        .arg(out)
        .bounded_output()
        .expect("orchestrator runs");
    assert!(
        output.status.success(),
        "export-ssp {} failed:\n{}",
        config.display(),
        String::from_utf8_lossy(&output.stderr)
    );
}

fn fmpy(python: &Path, ssp: &Path, out: &Path, tamper: Option<&str>) -> Log {
    let mut command = std::process::Command::new(python);
    command.args(["-c", SIMULATE]).arg(ssp).arg(out);
    if let Some(t) = tamper {
        command.arg(t);
    }
    let output = command.bounded_output().expect("python runs");
    assert!(
        output.status.success(),
        "FMPy cannot simulate {}: {}",
        ssp.display(),
        String::from_utf8_lossy(&output.stderr)
    );
    Log::read(out)
}

/// The largest RMS difference of FMPy's outputs from the bench's at the same instant,
/// relative to each signal's largest magnitude in the bench: (difference, signal).
fn worst(scenario: &Scenario, bench: &Log, fmpy: &Log) -> (f64, String) {
    worst_of(scenario, bench, fmpy, &|_| true)
}

/// [`worst`] over the outputs `compared` takes.
fn worst_of(
    scenario: &Scenario,
    bench: &Log,
    fmpy: &Log,
    compared: &dyn Fn(&str) -> bool,
) -> (f64, String) {
    let mut worst = (0.0, String::new());
    for spec in &scenario.components {
        // FMPy's row k is after doStep(t_k, h): a plant's state at t_{k+1}, a discrete
        // component's output at t_k (held over the step).
        let shift = usize::from(spec.description.timing == StepTiming::Continuous);
        for v in spec.description.with_causality(Causality::Output) {
            let name = format!("{}.{}", spec.name, v.name);
            if !compared(&name) {
                continue;
            }
            let expected = bench.column(&name);
            let actual = fmpy.column(&name);
            let scale = expected.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
            let scale = if scale > 0.0 { scale } else { 1.0 };
            let steps = (expected.len() - shift).min(actual.len());
            assert!(
                steps + 2 >= expected.len() && steps > SKIP,
                "FMPy made {} steps, the bench {}",
                actual.len(),
                expected.len() - 1
            );
            let squares: f64 = (SKIP..steps)
                .map(|k| ((actual[k] - expected[k + shift]) / scale).powi(2))
                .sum();
            let rms = (squares / (steps - SKIP) as f64).sqrt();
            if rms.is_nan() || rms > worst.0 {
                worst = (if rms.is_nan() { f64::INFINITY } else { rms }, name);
            }
        }
    }
    worst
}

#[test]
fn exported_systems_run_back_identically_and_in_fmpy_within_the_bound() {
    register_builtin_kinds();
    let python = python::venv("python-venv", "requirements.txt", "FMPy (SSP simulation)")
        .expect("the test venv");
    let mut table = String::new();
    let mut failures = Vec::new();
    for case in CASES {
        let config = common::config(case.config);
        let dir = scratch(&format!("ssp-export-{}", case.config));
        let plain = Scenario::load(&config).expect("the shipped config loads");
        let log = log_all(&plain);
        let scenario = Scenario::load_with(&config, std::slice::from_ref(&log)).expect("loads");
        let by_design = !common::failing_by_design(case.config).is_empty();
        let original = bench_run(&config, &log, &dir.join("original"), by_design);

        let ssp = dir.join(format!("{}.ssp", case.config));
        export(&config, &ssp);
        // The SSP has no verdicts: its run exits 0.
        let back = bench_run(&ssp, &log, &dir.join("imported"), false);
        assert!(
            back == original,
            "{}: the imported SSP's log differs from the config's",
            case.config
        );

        let bench = Log::read(&dir.join("original/log.csv"));
        let peer = fmpy(&python, &ssp, &dir.join("fmpy.csv"), None);
        let (right, signal) = worst(&scenario, &bench, &peer);
        let tamper = format!("{}=1.2", case.tampered);
        let wrong = fmpy(&python, &ssp, &dir.join("fmpy-wrong.csv"), Some(&tamper));
        let (off, off_signal) = worst(&scenario, &bench, &wrong);
        table.push_str(&format!(
            "{:16} FMPy {right:.3e} ({signal}); with {tamper}: {off:.3e} ({off_signal})\n",
            case.config
        ));
        if right > BOUND {
            failures.push(format!("{}: {right:e} at {signal}", case.config));
        }
        if off <= BOUND {
            failures.push(format!(
                "{}: {tamper} gives {off:e}, within the bound: the bound catches no wrong parameter",
                case.config
            ));
        }
    }
    println!("{table}");
    assert!(
        failures.is_empty(),
        "beyond {BOUND:e}:\n{}\n{table}",
        failures.join("\n")
    );
}

/// A scenario of Reference FMUs (FMI 2, Co-Simulation) and a built-in source: the FMUs
/// go into the package as their files are, the values the config sets in the SSV.
const WITH_FMUS: &str = r#"
connections = [{ from = "road.mu", to = "ft.Float64_continuous_input" }]

[run]
stop_time = 1.0
step_size = 0.001

[components.road]
kind = "road_friction"
form = "ramp"
initial = 1.0
target = 0.3
start_time = 0.2
end_time = 0.6

[components.ft]
kind = "fmu"
fmu = "FEEDTHROUGH"
Float64_fixed_parameter = 3

[components.ft.start]
Float64_discrete_input = 0.25
Int32_input = 4

[components.dq]
kind = "fmu"
fmu = "DAHLQUIST"
k = 2

[components.dq.start]
x = 0.5
"#;

/// FMPy sets every input connector at each step, an unconnected one to 0, so only
/// the outputs of what is connected (or has no inputs) are compared.
const COMPARED: [&str; 3] = ["road.mu", "ft.Float64_continuous_output", "dq.x"];

#[test]
fn fmu_components_go_in_as_they_are_and_run_back_identically_and_in_fmpy() {
    register_builtin_kinds();
    let python = python::venv("python-venv", "requirements.txt", "FMPy (SSP simulation)")
        .expect("the test venv");
    let dir = scratch("ssp-export-fmus");
    let fmus = common::repo().join("tests/fixtures/fmus/fmi2");
    let text = WITH_FMUS
        .replace(
            "FEEDTHROUGH",
            &fmus.join("Feedthrough.fmu").display().to_string(),
        )
        .replace(
            "DAHLQUIST",
            &fmus.join("Dahlquist.fmu").display().to_string(),
        );
    let config = common::write(&dir, "with_fmus.toml", &text);
    let log = r#"log.signals=["road.*", "ft.*", "dq.*"]"#;
    let original = bench_run(&config, log, &dir.join("original"), false);
    let ssp = dir.join("with_fmus.ssp");
    export(&config, &ssp);

    let mut archive = zip::ZipArchive::new(std::fs::File::open(&ssp).unwrap()).unwrap();
    let mut entry = |name: &str| {
        let mut bytes = Vec::new();
        std::io::Read::read_to_end(&mut archive.by_name(name).unwrap(), &mut bytes).unwrap();
        bytes
    };
    assert!(
        entry("resources/ft.fmu") == std::fs::read(fmus.join("Feedthrough.fmu")).unwrap(),
        "the FMU is not copied as it is"
    );
    let ssd = String::from_utf8(entry("SystemStructure.ssd")).unwrap();
    for connector in [
        r#"<ssd:Connector name="Int32_input" kind="input"><ssc:Integer/></ssd:Connector>"#,
        r#"<ssd:Connector name="k" kind="parameter"><ssc:Real/></ssd:Connector>"#,
    ] {
        assert!(ssd.contains(connector), "{connector} missing:\n{ssd}");
    }
    let ssv = String::from_utf8(entry("parameters.ssv")).unwrap();
    for value in [
        r#"<ssv:Parameter name="ft.Float64_fixed_parameter"><ssv:Real value="3.0"/>"#,
        r#"<ssv:Parameter name="ft.Int32_input"><ssv:Integer value="4"/>"#,
        r#"<ssv:Parameter name="dq.k"><ssv:Real value="2.0"/>"#,
        r#"<ssv:Parameter name="dq.x"><ssv:Real value="0.5"/>"#,
    ] {
        assert!(ssv.contains(value), "{value} missing:\n{ssv}");
    }
    // Values the config leaves at the FMU's own are not repeated.
    assert!(!ssv.contains("Float64_tunable_parameter"), "{ssv}");

    let back = bench_run(&ssp, log, &dir.join("imported"), false);
    assert!(
        back == original,
        "the imported SSP's log differs from the config's"
    );

    let scenario = Scenario::load(&config).expect("loads");
    let bench = Log::read(&dir.join("original/log.csv"));
    let compared = |name: &str| COMPARED.contains(&name);
    let peer = fmpy(&python, &ssp, &dir.join("fmpy.csv"), None);
    let (right, signal) = worst_of(&scenario, &bench, &peer, &compared);
    let wrong = fmpy(&python, &ssp, &dir.join("fmpy-wrong.csv"), Some("dq.k=1.2"));
    let (off, off_signal) = worst_of(&scenario, &bench, &wrong, &compared);
    println!("FMPy {right:.3e} ({signal}); with dq.k=1.2: {off:.3e} ({off_signal})");
    assert!(right <= BOUND, "FMPy differs by {right:e} at {signal}");
    assert!(
        off > BOUND,
        "dq.k 20 % off gives {off:e}, within the bound: the FMU's parameter is not checked"
    );
}

/// What an SSP 1.0 export cannot carry is refused, naming the component and why.
#[test]
fn what_the_export_cannot_carry_is_refused_by_name() {
    let dir = scratch("ssp-export-refused");
    let fmus = common::repo().join("tests/fixtures/fmus");
    let cases = [
        (
            format!(
                "[components.dq]\nkind = \"fmu\"\nfmu = {:?}\ninterface = \"model-exchange\"\n",
                fmus.join("fmi2/Dahlquist.fmu").display().to_string()
            ),
            "component 'dq' (an FMU): the config runs it through Model Exchange",
        ),
        (
            format!(
                "[components.ss]\nkind = \"fmu\"\nfmu = {:?}\n",
                fmus.join("fmi3/StateSpace.fmu").display().to_string()
            ),
            "component 'ss' (an FMU): it is an FMI 3.0 FMU",
        ),
    ];
    for (i, (component, expected)) in cases.iter().enumerate() {
        let config = common::write(
            &dir,
            &format!("refused{i}.toml"),
            &format!("[run]\nstop_time = 1\nstep_size = 0.1\n\n{component}"),
        );
        let out = dir.join(format!("x{i}.ssp"));
        let output = orchestrator()
            .arg("export-ssp")
            .arg(&config)
            .arg("--out")
            .arg(&out)
            .bounded_output()
            .expect("orchestrator runs");
        let stderr = String::from_utf8_lossy(&output.stderr);
        // 2: a config the command cannot take.
        assert_eq!(output.status.code(), Some(2), "{stderr}");
        assert!(stderr.contains(expected), "{expected}:\n{stderr}");
        assert!(!out.exists());
    }
}

/// A connection with factor and offset goes out as `ssc:LinearTransformation` and comes
/// back as the same map: the round trip is byte-identical.
#[test]
fn a_transformed_connection_survives_the_round_trip() {
    let dir = scratch("ssp-export-linear");
    let vehicle = common::repo().join("configs/base/hw1_vehicle.toml");
    let config = common::write(
        &dir,
        "linear.toml",
        &format!(
            r#"extends = {:?}
connections = [{{ from = "driver.delta_f", to = "plant.delta_f", factor = 0.5, offset = 0.01 }}]

[run]
stop_time = 2.0

[components.plant]
v_x_kph = 50

[components.driver]
kind = "steering_maneuver"
i_s = 15
form = "ramp"
target_deg = 20
start_time = 1.0
end_time = 1.2
"#,
            vehicle.display().to_string()
        ),
    );
    let ssp = dir.join("linear.ssp");
    export(&config, &ssp);
    let ssd = {
        let mut archive = zip::ZipArchive::new(std::fs::File::open(&ssp).unwrap()).unwrap();
        let mut text = String::new();
        std::io::Read::read_to_string(
            &mut archive.by_name("SystemStructure.ssd").unwrap(),
            &mut text,
        )
        .unwrap();
        text
    };
    assert!(
        ssd.contains(r#"<ssc:LinearTransformation factor="0.5" offset="0.01"/>"#),
        "{ssd}"
    );
    let log = r#"log.signals=["plant.*", "driver.*"]"#;
    let original = bench_run(&config, log, &dir.join("original"), false);
    let back = bench_run(&ssp, log, &dir.join("imported"), false);
    assert!(back == original, "the imported SSP's log differs");
    // The offset is applied: before the ramp (t = 1 s) the driver steers 0, and the
    // plant, steered 0.01 rad, already slips.
    let log = Log::read(&dir.join("imported/log.csv"));
    let time = log.column("time");
    let before = time.iter().position(|t| *t >= 0.5).expect("t = 0.5 s");
    assert_eq!(log.column("driver.delta_f")[before], 0.0);
    assert!(
        log.column("plant.beta")[before] != 0.0,
        "the offset is lost"
    );
}

//! A kind of component the engine has never heard of: defined here, registered, read from
//! a scenario and run, without a line of the core changed. This is all a new kind takes
//! (docs/ARCHITECTURE.md, "Adding a kind").

use std::ffi::OsString;
use std::sync::Arc;

use cosim::typed::{params, ports, Model};
use cosim::{Component, ComponentError, Kind, ModelDescription, Parameters, Role, StepTiming};
use engine::execution::{execute, Ending, RunOptions};
use scenario::kinds::{self, ComponentKind, KindError, KindProvider, ProcessEntry};
use scenario::{Context, Entry, Scenario, Table};

cosim::parameters! {
    pub struct RampParams {
        slope: f64 = params::real("slope", "rad/s", "how fast the angle grows").default(1.0),
    }
}

cosim::ports! {
    pub struct RampOutputs {
        angle: f64 = ports::output("angle", "rad", "slope · t"),
    }
}

/// The model: an angle that grows linearly with time.
struct Ramp {
    slope: f64,
}

impl Model for Ramp {
    const NAME: &'static str = "ramp";
    const ROLE: Role = Role::Source;
    const TIMING: StepTiming = StepTiming::Discrete;
    const SUMMARY: &'static str = "an angle growing at a constant rate";
    type Params = RampParams;
    type Calculated = ();
    type Inputs = ();
    type Outputs = RampOutputs;

    fn new(p: RampParams) -> Result<Self, ComponentError> {
        Ok(Ramp { slope: p.slope })
    }

    fn step(&mut self, t: f64, _h: f64, _inputs: ()) -> Result<RampOutputs, ComponentError> {
        Ok(RampOutputs {
            angle: self.slope * t,
        })
    }
}

const RAMP: Kind = cosim::typed::kind::<Ramp>();

/// The kind, as a scenario resolves it.
#[derive(Debug)]
struct RampKind {
    description: ModelDescription,
}

impl RampKind {
    fn shared() -> Arc<dyn ComponentKind> {
        Arc::new(RampKind {
            description: (RAMP.describe)(),
        })
    }
}

impl ComponentKind for RampKind {
    fn name(&self) -> &str {
        RAMP.name
    }
    fn label(&self) -> String {
        RAMP.name.to_string()
    }
    fn description(&self) -> &ModelDescription {
        &self.description
    }
    fn checked_in_orchestrator(&self) -> bool {
        true
    }
    fn instantiate(&self, _instance: &str) -> Box<dyn Component> {
        (RAMP.instantiate)()
    }
    fn process(&self) -> ProcessEntry {
        ProcessEntry::Own {
            arguments: Vec::new(),
        }
    }
}

/// The provider: answers to `kind = "ramp"`.
struct RampKinds;

impl KindProvider for RampKinds {
    fn names(&self) -> Vec<String> {
        vec![RAMP.name.to_string()]
    }
    fn read(
        &self,
        _name: &str,
        _cx: &mut Context,
        _table: &Table,
        _entry: &Entry,
        _path: &str,
    ) -> Option<Arc<dyn ComponentKind>> {
        Some(RampKind::shared())
    }
    fn descriptions(&self) -> Vec<ModelDescription> {
        vec![(RAMP.describe)()]
    }
    fn in_component_process(
        &self,
        _name: &str,
        _arguments: &[OsString],
        _parameters: &Parameters,
    ) -> Result<Arc<dyn ComponentKind>, KindError> {
        Ok(RampKind::shared())
    }
}

#[test]
fn a_kind_registered_from_outside_is_read_validated_and_run() {
    kinds::register(Arc::new(RampKinds));
    let dir = std::env::temp_dir().join(format!("simbench-plugin-kind-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let config = dir.join("ramp.toml");
    let toml = "[run]\nstop_time = 0.01\nstep_size = 0.001\nhosting = \"in-process\"\n\
                [components.source]\nkind = \"ramp\"\nslope = 2.0\n";
    std::fs::write(&config, toml).unwrap();

    // Validation goes through the kind's description: a parameter it lacks is refused.
    let wrong = Scenario::load_with(&config, &["components.source.gain=1".to_string()]);
    let errors = wrong
        .expect_err("an unknown parameter is refused")
        .to_string();
    assert!(errors.contains("components.source.gain"), "{errors}");

    let scenario = Scenario::load(&config).expect("the scenario loads");
    let options = RunOptions {
        out_dir: Some(dir.join("run")),
        ..RunOptions::default()
    };
    let report = execute(&scenario, &options).expect("the run goes");
    assert!(
        matches!(report.ending, Ending::Completed),
        "{:?}",
        report.ending
    );
    let log = std::fs::read_to_string(dir.join("run").join("log.csv")).unwrap();
    let mut lines = log.lines();
    let header = lines.next().unwrap();
    assert!(header.contains("source.angle"), "{header}");
    let rows: Vec<(f64, f64)> = lines
        .map(|l| {
            let mut cells = l.split(',').map(|c| c.parse::<f64>().unwrap());
            (cells.next().unwrap(), cells.next().unwrap())
        })
        .collect();
    assert_eq!(rows.len(), 11, "{log}");
    for (t, angle) in rows {
        assert!((angle - 2.0 * t).abs() < 1e-12, "angle {angle} at t = {t}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

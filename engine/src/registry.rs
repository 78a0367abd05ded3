//! Every component kind the bench knows: those compiled into it, by name, FMUs,
//! programs in other languages (external components) and recordings played back.

use std::sync::OnceLock;

use cosim::{Component, Kind, ModelDescription};

use crate::external::{ExternalKind, NotInProcess, EXTERNAL_KIND};
use crate::fmu::FmuKind;
use crate::replay::ReplayKind;

/// What a component of a scenario is.
#[derive(Debug, Clone)]
pub enum ComponentKind {
    /// Compiled into the bench.
    Builtin(Kind),
    /// A Co-Simulation FMU (`kind = "fmu"`).
    Fmu(FmuKind),
    /// A program that speaks the wire protocol (`kind = "external"`).
    External(ExternalKind),
    /// Recorded columns of a CSV played back (`kind = "replay"`): its outputs are the
    /// config's, so its description is made when the scenario is loaded, as an FMU's.
    Replay(ReplayKind),
}

impl ComponentKind {
    /// The kind's name as a config writes it (`linear_bicycle`, `fmu`).
    pub fn name(&self) -> &str {
        match self {
            ComponentKind::Builtin(k) => k.name,
            ComponentKind::Fmu(_) => crate::fmu::FMU_KIND,
            ComponentKind::External(_) => EXTERNAL_KIND,
            ComponentKind::Replay(_) => crate::replay::REPLAY_KIND,
        }
    }

    /// The kind as messages name it (`linear_bicycle`, `FMU BouncingBall`).
    pub fn label(&self) -> String {
        match self {
            ComponentKind::Builtin(k) => k.name.to_string(),
            ComponentKind::Fmu(f) => f.label(),
            ComponentKind::External(e) => e.label(),
            ComponentKind::Replay(r) => r.label(),
        }
    }

    /// How long loading the kind took beyond reading its config (an FMU's unpacking).
    pub fn unpack_time(&self) -> std::time::Duration {
        match self {
            ComponentKind::Fmu(f) => f.unpacked_in,
            ComponentKind::Builtin(_) | ComponentKind::External(_) | ComponentKind::Replay(_) => {
                std::time::Duration::ZERO
            }
        }
    }

    pub fn describe(&self) -> ModelDescription {
        match self {
            ComponentKind::Builtin(k) => (k.describe)(),
            ComponentKind::Fmu(f) => f.map.description.clone(),
            ComponentKind::External(e) => e.description.clone(),
            ComponentKind::Replay(r) => r.description().clone(),
        }
    }

    /// The fingerprint its component process must report in its handshake: the model
    /// description's for the kinds of the bench's own code, the `--describe` output's
    /// for an external component (docs/PROTOCOL.md).
    pub fn fingerprint(&self) -> u64 {
        match self {
            ComponentKind::Builtin(_) | ComponentKind::Fmu(_) | ComponentKind::Replay(_) => {
                self.describe().fingerprint()
            }
            ComponentKind::External(e) => e.fingerprint,
        }
    }

    /// The variables of the kind that are not the bench's, with why (an FMU's strings).
    pub fn unsupported(&self) -> &[(String, String)] {
        match self {
            ComponentKind::Builtin(_) | ComponentKind::External(_) | ComponentKind::Replay(_) => {
                &[]
            }
            ComponentKind::Fmu(f) => &f.map.unsupported,
        }
    }

    /// A new, unconfigured instance.
    pub fn instantiate(&self, instance: &str) -> Box<dyn Component> {
        match self {
            ComponentKind::Builtin(k) => (k.instantiate)(),
            ComponentKind::Fmu(f) => f.instantiate(instance),
            ComponentKind::External(e) => Box::new(NotInProcess::new(e)),
            ComponentKind::Replay(r) => r.instantiate(),
        }
    }

    /// Whether the config check may set the component up in the orchestrator to let it
    /// check its parameters: not an FMU, whose foreign code must not run there, nor an
    /// external component, which runs only as a process of its own.
    pub fn checked_in_orchestrator(&self) -> bool {
        matches!(self, ComponentKind::Builtin(_) | ComponentKind::Replay(_))
    }
}

pub fn all() -> &'static [Kind] {
    static KINDS: OnceLock<Vec<Kind>> = OnceLock::new();
    KINDS.get_or_init(|| {
        let mut kinds = plant::kinds();
        kinds.extend(controllers::kinds());
        kinds
    })
}

/// What is wrong with the registered kinds' units (each message names the kind, the
/// variable and the unit): the command line refuses to work with a registry that has
/// any, since a unit outside the list would pass into logs and conversions unchecked.
pub fn problems() -> Vec<String> {
    unit_problems(all())
}

fn unit_problems(kinds: &[Kind]) -> Vec<String> {
    kinds
        .iter()
        .flat_map(|k| (k.describe)().unit_problems())
        .collect()
}

pub fn find(name: &str) -> Option<Kind> {
    all().iter().find(|k| k.name == name).copied()
}

pub fn names() -> Vec<&'static str> {
    all().iter().map(|k| k.name).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn furlongs() -> ModelDescription {
        ModelDescription {
            kind: "racecourse".into(),
            role: cosim::Role::Plant,
            timing: cosim::StepTiming::Continuous,
            summary: "a plant in furlongs".into(),
            variables: vec![
                cosim::Variable::parameter("length", "furlong", "track length"),
                cosim::Variable::output("angle", "deg", "heading"),
                cosim::Variable::output("x", "m", "position"),
            ],
        }
    }

    fn no_component() -> Box<dyn Component> {
        unreachable!("never instantiated")
    }

    #[test]
    fn a_kind_with_an_unknown_unit_is_refused() {
        let kind = Kind {
            name: "racecourse",
            describe: furlongs,
            instantiate: no_component,
        };
        let problems = unit_problems(&[kind]);
        assert_eq!(problems.len(), 2, "{problems:?}");
        assert!(problems[0].starts_with(
            "component kind 'racecourse': variable 'length': unit 'furlong' is not a unit the bench knows"
        ));
        assert!(problems[1].contains("variable 'angle': unit 'deg' is not SI; declare 'rad'"));
        assert!(super::problems().is_empty(), "{:?}", super::problems());
    }

    #[test]
    fn kinds_are_unique_and_declare_known_units() {
        let mut names = names();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), all().len());
        for kind in all() {
            let d = (kind.describe)();
            assert_eq!(d.kind, kind.name);
            for v in &d.variables {
                assert!(
                    cosim::units::find(&v.unit).is_some(),
                    "{}.{} unit {}",
                    d.kind,
                    v.name,
                    v.unit
                );
            }
        }
    }
}

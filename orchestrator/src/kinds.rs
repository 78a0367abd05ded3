//! The component kinds this binary knows, registered once at its start: the models of
//! `plant` and `controllers`, FMUs, programs in other languages, recordings played back;
//! and the system formats of other tools it reads (SSP). A new kind is one more provider
//! here.

use std::sync::{Arc, OnceLock};

use scenario::kinds::builtin::BuiltinKinds;

/// The built-in models, as the bench compiles them: the same list the FMU library runs.
pub fn builtin() -> BuiltinKinds {
    BuiltinKinds::new(simbench_fmu::builtin_kinds())
}

/// Registers every kind, once however often it is called; returns what is wrong with the
/// built-in models' units (the command line refuses to work with such a build).
pub fn register_all() -> Vec<String> {
    static PROBLEMS: OnceLock<Vec<String>> = OnceLock::new();
    PROBLEMS
        .get_or_init(|| {
            let builtin = builtin();
            let problems = builtin.unit_problems();
            scenario::kinds::register(Arc::new(builtin));
            scenario::kinds::register(Arc::new(kind_fmu::FmuKinds));
            scenario::kinds::register(Arc::new(kind_external::ExternalKinds));
            scenario::kinds::register(Arc::new(kind_replay::ReplayKinds));
            scenario::systems::register(Arc::new(system_ssp::Ssp));
            problems
        })
        .clone()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kinds_are_unique_and_declare_known_units() {
        let builtin = builtin();
        assert!(
            builtin.unit_problems().is_empty(),
            "{:?}",
            builtin.unit_problems()
        );
        let _ = register_all();
        let mut names = scenario::kinds::names();
        let count = names.len();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), count, "a kind name is taken twice");
        for description in scenario::kinds::providers()
            .iter()
            .flat_map(|p| p.descriptions())
        {
            for v in &description.variables {
                assert!(
                    cosim::units::find(&v.unit).is_some(),
                    "{}.{} unit {}",
                    description.kind,
                    v.name,
                    v.unit
                );
            }
        }
    }
}

//! The kinds compiled into the bench (the models of `plant` and `controllers`), as one
//! provider over their [`cosim::Kind`] entries.

use std::ffi::OsString;
use std::sync::Arc;

use cosim::{Component, Kind, ModelDescription, Parameters};

use super::{ComponentKind, KindError, KindProvider, ProcessEntry};
use crate::context::Context;
use crate::document::{Entry, Table};

/// The built-in models, each a kind of its own name.
pub struct BuiltinKinds {
    kinds: Vec<Kind>,
}

impl BuiltinKinds {
    pub fn new(kinds: Vec<Kind>) -> BuiltinKinds {
        BuiltinKinds { kinds }
    }

    fn find(&self, name: &str) -> Option<Kind> {
        self.kinds.iter().find(|k| k.name == name).copied()
    }

    /// What is wrong with the models' units (each message names the kind, the variable
    /// and the unit): a unit outside the bench's list would pass into logs and
    /// conversions unchecked.
    pub fn unit_problems(&self) -> Vec<String> {
        self.kinds
            .iter()
            .flat_map(|k| (k.describe)().unit_problems())
            .collect()
    }
}

impl KindProvider for BuiltinKinds {
    fn names(&self) -> Vec<String> {
        self.kinds.iter().map(|k| k.name.to_string()).collect()
    }

    fn read(
        &self,
        name: &str,
        _cx: &mut Context,
        _table: &Table,
        _entry: &Entry,
        _path: &str,
    ) -> Option<Arc<dyn ComponentKind>> {
        self.find(name).map(Builtin::shared)
    }

    fn descriptions(&self) -> Vec<ModelDescription> {
        self.kinds.iter().map(|k| (k.describe)()).collect()
    }

    fn in_component_process(
        &self,
        name: &str,
        _arguments: &[OsString],
        _parameters: &Parameters,
    ) -> Result<Arc<dyn ComponentKind>, KindError> {
        self.find(name)
            .map(Builtin::shared)
            .ok_or_else(|| KindError(format!("unknown component kind '{name}'")))
    }
}

/// A built-in model as a component's kind.
#[derive(Debug)]
pub struct Builtin {
    kind: Kind,
    description: ModelDescription,
}

impl Builtin {
    pub fn shared(kind: Kind) -> Arc<dyn ComponentKind> {
        Arc::new(Builtin {
            description: (kind.describe)(),
            kind,
        })
    }
}

impl ComponentKind for Builtin {
    fn name(&self) -> &str {
        self.kind.name
    }

    fn label(&self) -> String {
        self.kind.name.to_string()
    }

    fn description(&self) -> &ModelDescription {
        &self.description
    }

    fn checked_in_orchestrator(&self) -> bool {
        true
    }

    fn instantiate(&self, _instance: &str) -> Box<dyn Component> {
        (self.kind.instantiate)()
    }

    fn process(&self) -> ProcessEntry {
        ProcessEntry::Own {
            arguments: Vec::new(),
        }
    }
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
        let kinds = BuiltinKinds::new(vec![Kind {
            name: "racecourse",
            describe: furlongs,
            instantiate: no_component,
        }]);
        let problems = kinds.unit_problems();
        assert_eq!(problems.len(), 2, "{problems:?}");
        assert!(problems[0].starts_with(
            "component kind 'racecourse': variable 'length': unit 'furlong' is not a unit the bench knows"
        ));
        assert!(problems[1].contains("variable 'angle': unit 'deg' is not SI; declare 'rad'"));
    }
}

//! The dataflow of a run: who reads whose outputs, and who wakes whom.
//!
//! Samples go from producer to reader. Who runs when is a fixed order, the step's
//! sequence: the discrete components level by level (a level depends only on the levels
//! before it and on the plants' outputs of the instant), then the continuous ones. The
//! master's release wakes the first; each, once it has published, wakes the next; the
//! last wakes the master. Every component is woken exactly once per step, when everything
//! it reads has been published — no wake-up is wasted on a component that must go back to
//! sleep — and a step costs one hand-off per component plus one, the least a lockstep on
//! one CPU can cost.
//!
//! A component the orchestrator hosts itself (`hosting = "in-process"` on one component of
//! a run of processes) is stepped by the master in its place of the sequence: the one
//! before it wakes the master instead, and the master, once it has stepped it and
//! published its outputs on its service as any component would, wakes the next. Each such
//! component saves two hand-offs of the step.
//!
//! The order is also enforced, not only woken: a component steps `k` only after the one
//! before it in the sequence has published step `k` (it reads that one's samples for
//! this, whether or not it reads its values). Otherwise a component whose inputs happen to
//! be ready could run ahead of its turn — a source that sees the tick before it is woken —
//! and the wake-up it then sends would reach a component that is not yet ready, which
//! would sleep through its own turn.

use serde::{Deserialize, Serialize};

/// Where a component's outputs sit in time (see `cosim::StepTiming`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Timing {
    /// Sampled and held: step `k` reads inputs at `t_k`, writes outputs at `t_k`.
    Discrete,
    /// Integrated: step `k` reads inputs at `t_k`, writes outputs at `t_{k+1}`.
    Continuous,
}

impl From<cosim::StepTiming> for Timing {
    fn from(t: cosim::StepTiming) -> Self {
        match t {
            cosim::StepTiming::Discrete => Timing::Discrete,
            cosim::StepTiming::Continuous => Timing::Continuous,
        }
    }
}

/// How one input of a component is fed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "source", rename_all = "snake_case")]
pub enum InputWire {
    /// Output number `output` (from 0, in description order) of component `from`, as
    /// `transform` transforms it (written only when it is not the identity).
    Connected {
        from: String,
        output: usize,
        #[serde(default, flatten, skip_serializing_if = "Transform::is_identity")]
        transform: Transform,
    },
    /// A constant: the input's start value, never sent.
    Fixed { value: f64 },
}

/// What a connection does to the value on its way: a linear map, or a table of values
/// (an SSP's integer, boolean or enumeration mapping).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Transform {
    Map { map: ValueMap },
    Linear(Linear),
}

impl Default for Transform {
    fn default() -> Self {
        Transform::IDENTITY
    }
}

impl From<Linear> for Transform {
    fn from(linear: Linear) -> Self {
        Transform::Linear(linear)
    }
}

impl Transform {
    pub const IDENTITY: Transform = Transform::Linear(Linear::IDENTITY);

    pub fn is_identity(&self) -> bool {
        matches!(self, Transform::Linear(l) if l.is_identity())
    }

    /// The input's value for the output's `value`; a value the map does not list is an
    /// error (the SSP lists the values a mapping knows and says nothing of the others).
    pub fn apply(&self, value: f64) -> Result<f64, Unmapped> {
        match self {
            Transform::Linear(linear) => Ok(linear.apply(value)),
            Transform::Map { map } => map.get(value).ok_or_else(|| Unmapped {
                connection: map.connection.clone(),
                value,
            }),
        }
    }
}

/// A table of values: each source value to its target, exactly (the values are the
/// integers or booleans, 0 and 1, of the connectors, carried as reals).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ValueMap {
    /// The connection, for messages: `a.y -> b.u`.
    pub connection: String,
    /// `[source, target]`, sorted by source, each source once.
    pub entries: Vec<[f64; 2]>,
}

impl ValueMap {
    /// A map of `entries`; a source listed twice with different targets is returned.
    pub fn new(connection: String, mut entries: Vec<[f64; 2]>) -> Result<ValueMap, f64> {
        entries.sort_by(|a, b| a[0].total_cmp(&b[0]));
        entries.dedup();
        if let Some(w) = entries.windows(2).find(|w| w[0][0] == w[1][0]) {
            return Err(w[0][0]);
        }
        Ok(ValueMap {
            connection,
            entries,
        })
    }

    pub fn get(&self, value: f64) -> Option<f64> {
        let i = self
            .entries
            .binary_search_by(|e| e[0].total_cmp(&value))
            .ok()?;
        Some(self.entries[i][1])
    }
}

/// A value that a connection's map does not list.
#[derive(Debug, Clone, PartialEq)]
pub struct Unmapped {
    pub connection: String,
    pub value: f64,
}

impl std::fmt::Display for Unmapped {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "connection {}: the value {} is not in its mapping",
            self.connection, self.value
        )
    }
}

impl std::error::Error for Unmapped {}

/// A connection's linear transformation (an SSP's `LinearTransformation`): the input is
/// `factor · output + offset`, in SI. The identity hands the value on untouched (not
/// even `-0.0 + 0.0`), so an untransformed connection is bit for bit what it was.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Linear {
    #[serde(default = "one")]
    pub factor: f64,
    #[serde(default)]
    pub offset: f64,
}

fn one() -> f64 {
    1.0
}

impl Default for Linear {
    fn default() -> Self {
        Linear::IDENTITY
    }
}

impl Linear {
    pub const IDENTITY: Linear = Linear {
        factor: 1.0,
        offset: 0.0,
    };

    pub fn is_identity(&self) -> bool {
        *self == Linear::IDENTITY
    }

    pub fn apply(&self, value: f64) -> f64 {
        if self.is_identity() {
            value
        } else {
            self.factor * value + self.offset
        }
    }

    /// `self` after `first`: what a chain of two transformed connections does.
    pub fn after(&self, first: Linear) -> Linear {
        Linear {
            factor: self.factor * first.factor,
            offset: self.factor * first.offset + self.offset,
        }
    }
}

/// A component that reads another's outputs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Reader {
    pub name: String,
    pub timing: Timing,
}

/// One component's place in the dataflow.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ComponentWiring {
    pub name: String,
    pub timing: Timing,
    /// Number of outputs: the length of every output sample's slice.
    pub outputs: usize,
    /// Per input, in description order.
    pub inputs: Vec<InputWire>,
    /// Per input, its value at `t_0`, given to `initialize`.
    pub input_starts: Vec<f64>,
    /// Every component reading this one's outputs, in scenario order (the subscribers of
    /// its output service besides the master).
    pub readers: Vec<Reader>,
    /// Whom to wake after publishing a step's outputs: the next component of the step's
    /// sequence, or `master` after the last.
    pub wakes: String,
    /// The same at the last instant `t_N`, where the continuous components do not step.
    pub wakes_at_last_instant: String,
    /// The component before this one in the step's sequence, or `master` for the first:
    /// this one steps `k` only after that one has published step `k`.
    pub after: String,
}

/// The name that stands for the master where a component is to be woken.
pub const MASTER: &str = "master";

impl ComponentWiring {
    /// The distinct components this one reads values of, in the order of its inputs.
    pub fn producers(&self) -> Vec<&str> {
        let mut names: Vec<&str> = Vec::new();
        for input in &self.inputs {
            if let InputWire::Connected { from, .. } = input {
                if !names.contains(&from.as_str()) {
                    names.push(from);
                }
            }
        }
        names
    }

    /// Every component whose samples this one reads: its producers, and the one before it
    /// in the sequence.
    pub fn upstream(&self) -> Vec<&str> {
        let mut names = self.producers();
        if self.after != MASTER && !names.contains(&self.after.as_str()) {
            names.push(&self.after);
        }
        names
    }
}

/// The dataflow of a whole run.
#[derive(Debug, Clone, PartialEq)]
pub struct Wiring {
    pub components: Vec<ComponentWiring>,
    /// The order of a step, as indices into `components`.
    pub sequence: Vec<usize>,
    /// Per component, whether the master steps it itself (no process of its own).
    pub in_master: Vec<bool>,
}

impl Wiring {
    /// Builds the readers of every component from the inputs of all, and who wakes whom
    /// from `sequence`: the order of a step (discrete levels in order, then the continuous
    /// components), as indices into `components`.
    pub fn new(components: Vec<ComponentWiring>, sequence: &[usize]) -> Wiring {
        let processes = vec![false; components.len()];
        Wiring::with_master_hosting(components, sequence, &processes)
    }

    /// As [`Self::new`], with the components `in_master` marks stepped by the master: a
    /// process whose next in the sequence is one of them wakes the master instead.
    pub fn with_master_hosting(
        mut components: Vec<ComponentWiring>,
        sequence: &[usize],
        in_master: &[bool],
    ) -> Wiring {
        let before: Vec<String> = (0..components.len())
            .map(|c| {
                sequence
                    .iter()
                    .position(|&x| x == c)
                    .and_then(|i| i.checked_sub(1))
                    .map_or_else(
                        || MASTER.to_string(),
                        |i| components[sequence[i]].name.clone(),
                    )
            })
            .collect();
        for (c, after) in components.iter_mut().zip(before) {
            c.after = after;
        }
        let readers: Vec<Vec<Reader>> = components
            .iter()
            .map(|producer| {
                components
                    .iter()
                    .filter(|c| c.upstream().contains(&producer.name.as_str()))
                    .map(|c| Reader {
                        name: c.name.clone(),
                        timing: c.timing,
                    })
                    .collect()
            })
            .collect();
        for (c, r) in components.iter_mut().zip(readers) {
            c.readers = r;
        }
        let discrete: Vec<usize> = sequence
            .iter()
            .copied()
            .filter(|&c| components[c].timing == Timing::Discrete)
            .collect();
        let next_in = |order: &[usize], c: usize| -> String {
            order
                .iter()
                .position(|&x| x == c)
                .and_then(|i| order.get(i + 1))
                .filter(|&&n| !in_master[n])
                .map_or_else(|| MASTER.to_string(), |&n| components[n].name.clone())
        };
        let wakes: Vec<(String, String)> = (0..components.len())
            .map(|c| (next_in(sequence, c), next_in(&discrete, c)))
            .collect();
        for (c, (after_step, at_last)) in components.iter_mut().zip(wakes) {
            c.wakes = after_step;
            c.wakes_at_last_instant = at_last;
        }
        Wiring {
            components,
            sequence: sequence.to_vec(),
            in_master: in_master.to_vec(),
        }
    }

    pub fn index(&self, name: &str) -> Option<usize> {
        self.components.iter().position(|c| c.name == name)
    }

    /// Where component `c` comes in a step (after every component that steps).
    pub fn sequence_position(&self, c: usize) -> usize {
        self.sequence
            .iter()
            .position(|&x| x == c)
            .unwrap_or(self.sequence.len() + c)
    }

    /// The component the master's release of a step wakes: the first of the sequence (of
    /// its discrete part at the last instant); none when nothing steps.
    pub fn first(&self, continuous_stage: bool) -> Option<usize> {
        self.sequence
            .iter()
            .copied()
            .find(|&c| continuous_stage || self.components[c].timing == Timing::Discrete)
    }

    /// Whether the master's release of a step wakes a process: its first component is
    /// one, not one the master steps itself.
    pub fn release_wakes(&self, continuous_stage: bool) -> Option<usize> {
        self.first(continuous_stage).filter(|&c| !self.in_master[c])
    }

    /// How many notifiers wake component `c`: the master's, and that of the process
    /// before it in the sequence, if it wakes `c`.
    pub fn wakers_of(&self, c: usize) -> usize {
        let name = self.components[c].name.as_str();
        let woken_by_a_process = self.components.iter().enumerate().any(|(p, w)| {
            !self.in_master[p] && (w.wakes == name || w.wakes_at_last_instant == name)
        });
        1 + usize::from(woken_by_a_process)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn component(name: &str, timing: Timing, from: &[&str]) -> ComponentWiring {
        ComponentWiring {
            name: name.into(),
            timing,
            outputs: 1,
            inputs: from
                .iter()
                .map(|f| InputWire::Connected {
                    from: f.to_string(),
                    output: 0,
                    transform: Transform::IDENTITY,
                })
                .collect(),
            input_starts: vec![0.0; from.len()],
            readers: Vec::new(),
            wakes: String::new(),
            wakes_at_last_instant: String::new(),
            after: String::new(),
        }
    }

    /// hw4_s1: driver and road (sources), controller (reads all), plant (reads all but
    /// itself); its plan: levels [driver, road], [controller], then the plant.
    fn hw4() -> Wiring {
        Wiring::new(
            vec![
                component(
                    "plant",
                    Timing::Continuous,
                    &["driver", "road", "controller"],
                ),
                component("driver", Timing::Discrete, &[]),
                component("road", Timing::Discrete, &[]),
                component("controller", Timing::Discrete, &["plant", "driver", "road"]),
            ],
            &[1, 2, 3, 0],
        )
    }

    #[test]
    fn readers_are_found_from_the_inputs() {
        let w = hw4();
        let names = |c: usize| -> Vec<&str> {
            w.components[c]
                .readers
                .iter()
                .map(|r| r.name.as_str())
                .collect()
        };
        assert_eq!(names(0), ["controller"]);
        // The road reads the driver's samples too: it steps after the driver.
        assert_eq!(names(1), ["plant", "road", "controller"]);
        assert_eq!(names(3), ["plant"]);
        let after: Vec<&str> = w.components.iter().map(|c| c.after.as_str()).collect();
        assert_eq!(after, ["controller", "master", "driver", "road"]);
    }

    #[test]
    fn each_component_wakes_the_next_of_the_step_and_the_last_the_master() {
        let w = hw4();
        assert_eq!(w.first(true), Some(1));
        let wakes: Vec<&str> = w.components.iter().map(|c| c.wakes.as_str()).collect();
        assert_eq!(wakes, ["master", "road", "controller", "plant"]);
        // At the last instant the plant does not step: the controller ends the step.
        assert_eq!(w.components[3].wakes_at_last_instant, "master");
        assert_eq!(w.components[2].wakes_at_last_instant, "controller");
        assert_eq!(w.wakers_of(1), 1);
        assert_eq!(w.wakers_of(0), 2);
    }

    #[test]
    fn a_component_the_master_steps_is_woken_by_none_and_the_one_before_it_wakes_the_master() {
        let components = hw4().components;
        // The road and the controller stepped by the master.
        let w = Wiring::with_master_hosting(components, &[1, 2, 3, 0], &[false, false, true, true]);
        let wakes: Vec<&str> = w.components.iter().map(|c| c.wakes.as_str()).collect();
        assert_eq!(wakes, ["master", "master", "master", "plant"]);
        // The plant still steps after the controller, whose samples the master publishes.
        assert_eq!(w.components[0].after, "controller");
        assert_eq!(w.release_wakes(true), Some(1));
        assert_eq!(w.wakers_of(0), 1, "only the master wakes the plant");
        // Sources first in the sequence: the release wakes no process.
        let components = hw4().components;
        let w = Wiring::with_master_hosting(components, &[1, 2, 3, 0], &[false, true, true, false]);
        assert_eq!(w.release_wakes(true), None);
        assert_eq!(w.components[3].after, "road");
        // Whom the master wakes once it has stepped the road.
        assert_eq!(w.components[2].wakes, "controller");
    }

    #[test]
    fn a_plant_alone_is_released_by_the_master_and_skipped_at_the_last_instant() {
        let w = Wiring::new(vec![component("plant", Timing::Continuous, &[])], &[0]);
        assert_eq!(w.first(true), Some(0));
        assert_eq!(w.first(false), None);
        assert_eq!(w.components[0].wakes, "master");
    }
}

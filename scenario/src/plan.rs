//! The order in which the master steps components within one communication step.
//!
//! Discrete components (controllers, sources) are sampled at `t_k` and may depend on each
//! other's outputs at `t_k`, so they run in dependency levels: every component of a level
//! depends only on levels before it or on plant outputs. Continuous components (plants)
//! read everything at `t_k` and integrate to `t_{k+1}`; they all step together.

use cosim::StepTiming;
pub use transport::wiring::{Linear, Transform, ValueMap};

/// Where an input's value comes from.
#[derive(Debug, Clone, PartialEq)]
pub enum InputSource {
    /// Output `output` of component `component`, as `transform` transforms it.
    Connected {
        component: usize,
        output: usize,
        transform: Transform,
    },
    /// A constant: the input's start value.
    Fixed(f64),
}

#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Plan {
    pub discrete_levels: Vec<Vec<usize>>,
    pub continuous: Vec<usize>,
}

impl Plan {
    /// Plans the components; a cycle among discrete components (an algebraic loop) is
    /// returned as the components on it, in order.
    pub fn new(timings: &[StepTiming], inputs: &[Vec<InputSource>]) -> Result<Plan, Vec<usize>> {
        let n = timings.len();
        let discrete = |c: usize| timings[c] == StepTiming::Discrete;
        // feeds[a] lists the discrete components reading a discrete component a.
        let mut feeds = vec![Vec::new(); n];
        let mut waiting_on = vec![0usize; n];
        for (c, sources) in inputs.iter().enumerate() {
            if !discrete(c) {
                continue;
            }
            let mut upstream: Vec<usize> = sources
                .iter()
                .filter_map(|s| match *s {
                    InputSource::Connected { component, .. } if discrete(component) => {
                        Some(component)
                    }
                    _ => None,
                })
                .collect();
            upstream.sort_unstable();
            upstream.dedup();
            for u in upstream {
                feeds[u].push(c);
                waiting_on[c] += 1;
            }
        }
        let mut levels = Vec::new();
        let mut ready: Vec<usize> = (0..n)
            .filter(|&c| discrete(c) && waiting_on[c] == 0)
            .collect();
        let mut placed = ready.len();
        while !ready.is_empty() {
            let mut next = Vec::new();
            for &c in &ready {
                for &d in &feeds[c] {
                    waiting_on[d] -= 1;
                    if waiting_on[d] == 0 {
                        next.push(d);
                    }
                }
            }
            next.sort_unstable();
            placed += next.len();
            levels.push(std::mem::replace(&mut ready, next));
        }
        let discrete_count = (0..n).filter(|&c| discrete(c)).count();
        if placed < discrete_count {
            let stuck: Vec<usize> = (0..n)
                .filter(|&c| discrete(c) && waiting_on[c] > 0)
                .collect();
            return Err(find_cycle(&stuck, &feeds));
        }
        Ok(Plan {
            discrete_levels: levels,
            continuous: (0..n).filter(|&c| !discrete(c)).collect(),
        })
    }
}

/// Walks from a stuck component along edges between stuck components until one repeats.
fn find_cycle(stuck: &[usize], feeds: &[Vec<usize>]) -> Vec<usize> {
    let mut path = vec![stuck[0]];
    loop {
        let last = *path.last().expect("non-empty");
        let Some(&next) = feeds[last].iter().find(|d| stuck.contains(d)) else {
            return path;
        };
        if let Some(start) = path.iter().position(|&c| c == next) {
            let mut cycle = path.split_off(start);
            cycle.push(next);
            return cycle;
        }
        path.push(next);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use StepTiming::{Continuous, Discrete};

    fn from(component: usize) -> InputSource {
        InputSource::Connected {
            component,
            output: 0,
            transform: Transform::IDENTITY,
        }
    }

    #[test]
    fn chain_of_controllers_is_levelled() {
        // 0 plant, 1 error calculator (reads plant), 2 controller (reads 1), 3 source.
        let timings = [Continuous, Discrete, Discrete, Discrete];
        let inputs = vec![vec![from(2)], vec![from(0)], vec![from(1)], vec![]];
        let plan = Plan::new(&timings, &inputs).unwrap();
        assert_eq!(plan.discrete_levels, vec![vec![1, 3], vec![2]]);
        assert_eq!(plan.continuous, vec![0]);
    }

    #[test]
    fn algebraic_loops_are_found() {
        let timings = [Discrete, Discrete, Continuous];
        let inputs = vec![vec![from(1)], vec![from(0)], vec![from(0)]];
        let cycle = Plan::new(&timings, &inputs).unwrap_err();
        assert_eq!(cycle.first(), cycle.last());
        assert_eq!(cycle.len(), 3);
    }
}

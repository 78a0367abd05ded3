//! The dataflow of a scenario, as the transport wires it.

use transport::wiring::{ComponentWiring, InputWire, Wiring};

use scenario::{Hosting, InputSource, Scenario};

/// The dataflow of a scenario, as the transport wires it.
pub fn wiring_of(scenario: &Scenario) -> Wiring {
    let components = scenario
        .components
        .iter()
        .map(|c| ComponentWiring {
            name: c.name.clone(),
            timing: c.description.timing.into(),
            outputs: c.description.outputs().count(),
            inputs: c
                .inputs
                .iter()
                .map(|source| match source {
                    InputSource::Connected {
                        component,
                        output,
                        transform,
                    } => InputWire::Connected {
                        from: scenario.components[*component].name.clone(),
                        output: *output,
                        transform: transform.clone(),
                    },
                    &InputSource::Fixed(value) => InputWire::Fixed { value },
                })
                .collect(),
            input_starts: c.input_starts.clone(),
            readers: Vec::new(),
            wakes: String::new(),
            wakes_at_last_instant: String::new(),
            after: String::new(),
        })
        .collect();
    let plan = &scenario.plan;
    let sequence: Vec<usize> = plan
        .discrete_levels
        .iter()
        .flatten()
        .chain(&plan.continuous)
        .copied()
        .collect();
    // A component on another host is stepped by the master too, over the network.
    let in_master: Vec<bool> = (0..scenario.components.len())
        .map(|c| scenario.hosting_of(c) == Hosting::InProcess || scenario.host_of(c).is_some())
        .collect();
    Wiring::with_master_hosting(components, &sequence, &in_master)
}

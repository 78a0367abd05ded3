//! The launch file: everything a component process needs to join a run, written by the
//! orchestrator as `components/<name>.launch.toml` before it starts the process and named
//! on its command line (`--launch FILE`) and in `SIMBENCH_LAUNCH`. A component written in
//! any language reads it (TOML) and follows `docs/PROTOCOL.md`.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::error::TransportError;
use crate::prefix::RunPrefix;
use crate::wait::{EventFlavor, WaitStrategy};
use crate::wiring::{ComponentWiring, Timing};

/// Name of the environment variable that holds the launch file's path.
pub const LAUNCH_ENV: &str = "SIMBENCH_LAUNCH";

/// Largest launch file read [bytes]: it lists one component's wiring.
const MAX_LAUNCH_BYTES: u64 = 1 << 20;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Launch {
    /// [`crate::samples::PROTOCOL_VERSION`] of the orchestrator that wrote it.
    pub protocol: u32,
    /// The run's iceoryx2 file prefix: every service name lives under it.
    pub prefix: String,
    /// The run's private iceoryx2 root folder (iceoryx2's `global.root_path`).
    pub root: PathBuf,
    /// How events are delivered in this run: `semaphore` or `datagram`.
    pub events: String,
    /// How to wait: `blocking`, `yield` or `spin`.
    pub wait: String,
    /// The component's index in the scenario (its order in the master's tables).
    pub index: usize,
    /// The orchestrator's process id: when it is gone, so is the run.
    pub master_pid: u32,
    /// With no tick from the master for this long, the component gives up [s].
    pub idle_timeout: f64,
    /// The component's parameters, SI, as a TOML table of `name = value`.
    pub parameters: PathBuf,
    /// Its place in the dataflow: inputs, their start values, outputs, readers.
    pub wiring: ComponentWiring,
    /// The components it reads, with what a reader must know of each.
    pub producers: Vec<ProducerInfo>,
    /// The run's live file of overrides (`docs/PROTOCOL.md`, section 2.3): named only to a
    /// component that declares a tunable parameter, in a run that can have overrides, so
    /// that a component of another language without one never sees the key.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub overrides: Option<PathBuf>,
}

/// A component whose outputs another one reads.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProducerInfo {
    pub name: String,
    pub timing: Timing,
    /// Number of its outputs: the length of its samples.
    pub outputs: usize,
}

impl Launch {
    pub fn write(&self, path: &Path) -> Result<(), TransportError> {
        let text = toml::to_string(self)
            .map_err(|e| TransportError::setup(format!("cannot encode {}: {e}", path.display())))?;
        std::fs::write(path, text)
            .map_err(|e| TransportError::setup(format!("cannot write {}: {e}", path.display())))
    }

    pub fn read(path: &Path) -> Result<Launch, TransportError> {
        let cannot = |why: String| {
            TransportError::setup(format!("cannot read launch file {}: {why}", path.display()))
        };
        let metadata = std::fs::metadata(path).map_err(|e| cannot(e.to_string()))?;
        if !metadata.is_file() || metadata.len() > MAX_LAUNCH_BYTES {
            return Err(cannot(format!(
                "not a regular file of at most {MAX_LAUNCH_BYTES} bytes"
            )));
        }
        let text = std::fs::read_to_string(path).map_err(|e| cannot(e.to_string()))?;
        let launch: Launch = toml::from_str(&text).map_err(|e| cannot(e.to_string()))?;
        if launch.protocol != crate::samples::PROTOCOL_VERSION {
            return Err(cannot(format!(
                "protocol {} where this component speaks {}",
                launch.protocol,
                crate::samples::PROTOCOL_VERSION
            )));
        }
        Ok(launch)
    }

    pub fn run_prefix(&self) -> Result<RunPrefix, TransportError> {
        RunPrefix::join(&self.prefix, &self.root)
    }

    pub fn event_flavor(&self) -> Result<EventFlavor, TransportError> {
        EventFlavor::parse(&self.events)
            .ok_or_else(|| TransportError::setup(format!("unknown events '{}'", self.events)))
    }

    pub fn wait_strategy(&self) -> Result<WaitStrategy, TransportError> {
        WaitStrategy::parse(&self.wait)
            .ok_or_else(|| TransportError::setup(format!("unknown wait '{}'", self.wait)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::wiring::{InputWire, Reader};

    #[test]
    fn a_launch_file_round_trips() {
        let launch = Launch {
            protocol: crate::samples::PROTOCOL_VERSION,
            prefix: "simbench_1_2_".into(),
            root: "/dev/shm/simbench-1-0".into(),
            events: "semaphore".into(),
            wait: "blocking".into(),
            index: 3,
            master_pid: 42,
            idle_timeout: 12.5,
            parameters: "/tmp/run dir/controller.params.toml".into(),
            wiring: ComponentWiring {
                name: "controller".into(),
                timing: Timing::Discrete,
                outputs: 2,
                inputs: vec![
                    InputWire::Connected {
                        from: "plant".into(),
                        output: 4,
                        transform: crate::wiring::Transform::IDENTITY,
                    },
                    InputWire::Fixed { value: 0.85 },
                ],
                input_starts: vec![0.0, 0.85],
                readers: vec![Reader {
                    name: "plant".into(),
                    timing: Timing::Continuous,
                }],
                wakes: "plant".into(),
                wakes_at_last_instant: "master".into(),
                after: "road".into(),
            },
            producers: vec![ProducerInfo {
                name: "plant".into(),
                timing: Timing::Continuous,
                outputs: 9,
            }],
            overrides: Some("/tmp/run dir/overrides.live".into()),
        };
        let dir = std::env::temp_dir().join(format!("launch-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("controller.launch.toml");
        launch.write(&path).unwrap();
        assert_eq!(Launch::read(&path).unwrap(), launch);
        std::fs::write(&path, "protocol = 1\n").unwrap();
        assert!(Launch::read(&path).is_err());
        let _ = std::fs::remove_dir_all(&dir);
    }
}

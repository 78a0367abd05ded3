//! A worker process of the hand-off floor: `orchestrator bench-worker …`, started by the
//! bench itself ([`crate::process::spawn`]), serving one link of [`crate::chain`].

use std::ffi::OsString;

use transport::{EventFlavor, RunPrefix, WaitStrategy};

use crate::candidates::{Candidate, Cpus};

/// Runs a worker from the command line after `orchestrator bench-worker` (written by
/// [`crate::process::spawn`] and its callers: `--prefix`, `--root`, `--index`, `--count`, `--events`,
/// `--wait`).
pub fn main(args: &[OsString]) -> i32 {
    transport::quiet_iceoryx_logging();
    let value = |key: &str| -> String {
        args.iter()
            .position(|a| a == key)
            .and_then(|i| args.get(i + 1))
            .map(|v| v.to_string_lossy().into_owned())
            .unwrap_or_default()
    };
    let index: usize = value("--index").parse().unwrap_or(0);
    let count: usize = value("--count").parse().unwrap_or(0);
    let candidate = match (
        EventFlavor::parse(&value("--events")),
        WaitStrategy::parse(&value("--wait")),
    ) {
        (Some(events), Some(wait)) => Candidate {
            events,
            wait,
            cpus: Cpus::Any,
        },
        _ => {
            eprintln!("bench worker {index}: bad --events or --wait");
            return 2;
        }
    };
    let root = std::path::PathBuf::from(value("--root"));
    let result = RunPrefix::join(&value("--prefix"), &root)
        .map_err(crate::chain::ChainError::from)
        .and_then(|prefix| crate::chain::serve(&prefix, index, count, &candidate));
    match result {
        Ok(()) => 0,
        Err(e) => {
            eprintln!("bench worker {index}: {e}");
            1
        }
    }
}

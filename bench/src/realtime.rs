//! `orchestrator bench --realtime`: what real-time pacing achieves on this machine,
//! measured, never asserted.
//!
//! * the **wake-up latency** of each way of waiting for a deadline
//!   ([`master::pacing::WakeMethod`]): a 1 kHz schedule of absolute deadlines, how
//!   late each wake-up is, at normal priority and under `SCHED_FIFO` where permitted;
//! * a **soak**: the scenario (default `configs/hw4_s1.toml`) paced at real time for a
//!   bounded time, once per `realtime_priority` asked (`off`, then `auto`), each as a
//!   user runs it, with its run folder kept (`timing.csv` for `orchestrator plot`).

use std::path::PathBuf;

use engine::execution::{self, Ending, RunOptions};
use hosting::latency::LatencyRecorder;
use hosting::realtime;
use master::pacing::{self, WakeMethod};
use scenario::Scenario;

use crate::error::BenchError;

/// What to measure.
#[derive(Debug, Clone)]
pub struct RealtimeOptions {
    pub config: PathBuf,
    /// Wall-clock length of each soak run [s].
    pub duration_s: f64,
    /// Wake-ups measured per method and scheduling (0: none).
    pub wake_samples: u64,
    /// `realtime_priority` of each soak run, in order (`off`, `auto`, a number).
    pub priorities: Vec<String>,
    /// Config values laid over the scenario for the soak runs (`run.cpus="any"`).
    pub overrides: Vec<String>,
    /// Folder of the soak runs' folders.
    pub out: PathBuf,
}

/// The period of the wake-up measurement's schedule [ns] (1 kHz, as hw4_s1).
const WAKE_PERIOD_NS: u64 = 1_000_000;
/// The longest soak run [s]: a day.
pub const MAX_DURATION_S: f64 = 86_400.0;

/// Measures and prints.
pub fn run(options: &RealtimeOptions) -> Result<(), BenchError> {
    transport::quiet_iceoryx_logging();
    if options.wake_samples > 0 {
        print_wake_latency(options.wake_samples);
    }
    for priority in &options.priorities {
        soak(options, priority)?;
    }
    Ok(())
}

/// Spin budgets measured beside the default [ns], to choose the default from.
const SPIN_BUDGETS_NS: [u64; 3] = [50_000, pacing::SPIN_BUDGET_NS, 200_000];

/// How late each of `samples` wake-ups on a 1 kHz absolute schedule is, by `method`
/// spinning at most `spin` [ns].
pub fn wake_latency(method: WakeMethod, spin: u64, samples: u64) -> LatencyRecorder {
    let mut late = LatencyRecorder::new();
    pacing::tighten_timer_slack();
    let origin = pacing::now_ns() + WAKE_PERIOD_NS;
    for k in 0..samples {
        let due = origin + k * WAKE_PERIOD_NS;
        pacing::wait_until(due, method, spin, &|| false);
        late.record_ns(pacing::now_ns().saturating_sub(due));
    }
    late
}

fn print_wake_latency(samples: u64) {
    println!(
        "wake-up latency: {samples} deadlines at 1 kHz per row, how late the waiter wakes [us] (nanosleep+spin N: waking N us early to spin)"
    );
    println!(
        "{:<20} {:<14} {:>8} {:>8} {:>8} {:>8} {:>9}",
        "method", "scheduling", "p50", "p99", "p99.9", "max", "mean"
    );
    let fifo = scenario::DEFAULT_REALTIME_PRIORITY;
    let fifo_permitted = realtime::probe(fifo).is_ok();
    let rows = [WakeMethod::Sleep, WakeMethod::Nanosleep]
        .map(|m| (m, 0))
        .into_iter()
        .chain(SPIN_BUDGETS_NS.map(|b| (WakeMethod::NanosleepSpin, b)));
    for (method, spin) in rows {
        let label = if method == WakeMethod::NanosleepSpin {
            format!("{} {}", method.as_str(), spin / 1000)
        } else {
            method.as_str().to_string()
        };
        for under_fifo in [false, true] {
            if under_fifo && !fifo_permitted {
                continue;
            }
            // On a thread of its own, so that its scheduling is its own.
            let measured = std::thread::spawn(move || {
                if under_fifo && realtime::set_fifo(fifo).is_err() {
                    return None;
                }
                Some(wake_latency(method, spin, samples))
            })
            .join()
            .ok()
            .flatten();
            let Some(late) = measured else { continue };
            let p = late.percentiles();
            let scheduling = if under_fifo {
                format!("SCHED_FIFO {fifo}")
            } else {
                "normal".to_string()
            };
            println!(
                "{:<20} {:<14} {:>8.1} {:>8.1} {:>8.1} {:>8.1} {:>9.1}",
                label, scheduling, p.p50_us, p.p99_us, p.p999_us, p.max_us, p.mean_us
            );
        }
    }
    if !fifo_permitted {
        println!(
            "(SCHED_FIFO {fifo} not permitted here: {})",
            realtime::scheduling_refused(
                nix::libc::EPERM,
                fifo,
                &realtime::Facts::of_this_process()
            )
        );
    }
    println!(
        "paced runs use {} {} (master::pacing: DEFAULT_WAKE, SPIN_BUDGET_NS; at most a quarter of the step period)\n",
        pacing::DEFAULT_WAKE.as_str(),
        pacing::SPIN_BUDGET_NS / 1000
    );
}

/// One paced run of the scenario for the soak's duration, `realtime_priority = priority`.
fn soak(options: &RealtimeOptions, priority: &str) -> Result<(), BenchError> {
    let probe =
        Scenario::load_with(&options.config, &options.overrides).map_err(BenchError::Config)?;
    let stop = probe.run.start_time + options.duration_s;
    let value = match priority.parse::<u8>() {
        Ok(n) => n.to_string(),
        Err(_) => format!("\"{priority}\""),
    };
    let mut overrides = options.overrides.clone();
    overrides.extend([
        "run.realtime_factor=1.0".to_string(),
        format!("run.stop_time={stop}"),
        format!("run.realtime_priority={value}"),
    ]);
    let scenario = Scenario::load_with(&options.config, &overrides).map_err(BenchError::Config)?;
    let dir = options.out.join(format!("priority-{priority}"));
    let set = if options.overrides.is_empty() {
        String::new()
    } else {
        format!(", {}", options.overrides.join(", "))
    };
    println!(
        "soak: {} paced at real time for {} s, realtime_priority = {priority}{set} ...",
        scenario.name, options.duration_s
    );
    let report = execution::execute(
        &scenario,
        &RunOptions {
            out_dir: Some(dir.clone()),
            existing: engine::run_dir::Existing::Clear,
            progress: None,
            bench: Default::default(),
            watcher: None,
            control: None,
        },
    )
    .map_err(|e| BenchError::Variant {
        name: format!("{} (realtime_priority = {priority})", scenario.name),
        message: e.to_string(),
    })?;
    // A verdict the scenario fails by design does not stop the soak: only the timing
    // is measured here.
    if report.ending != Ending::Completed {
        return Err(BenchError::Variant {
            name: format!("{} (realtime_priority = {priority})", scenario.name),
            message: report.summary.error.unwrap_or_default(),
        });
    }
    if let Some(r) = &report.summary.realtime {
        print!("{}", r.text());
        for note in &r.privileges.not_granted {
            println!("  not granted: {note}");
        }
    }
    println!(
        "  step time p50 {:.1} us, p99 {:.1} us, max {:.1} us; results: {} (plot: orchestrator plot {}/timing.csv --signals pacing.start_jitter_max,pacing.slack_min)\n",
        report.summary.step_latency.p50_us,
        report.summary.step_latency.p99_us,
        report.summary.step_latency.max_us,
        dir.display(),
        dir.display()
    );
    Ok(())
}

//! `orchestrator bench --fixed-cost`: what a run costs besides its steps, as a user pays
//! it — the orchestrator started as a process, to its exit, minus the stepping its
//! summary reports — for process hosting, beside two baselines measured in the same
//! rounds: the same run in-process (the config, the log and the summary, without any
//! component process), and the bare start and exit of the binary (`--version`). Each
//! round runs all three in turn, so that the machine's noise hits them alike.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use hosting::latency::LatencyRecorder;
use hosting::phases::Phases;

use crate::error::BenchError;

/// What to measure.
#[derive(Debug, Clone)]
pub struct FixedCostOptions {
    pub config: PathBuf,
    /// Runs of each variant.
    pub runs: usize,
}

/// One variant's figures over every run: the fixed cost, and each phase of it.
struct Figures {
    label: &'static str,
    fixed: LatencyRecorder,
    phases: Vec<Phases>,
}

impl Figures {
    fn new(label: &'static str) -> Figures {
        Figures {
            label,
            fixed: LatencyRecorder::new(),
            phases: Vec::new(),
        }
    }
}

/// Measures and prints the table.
pub fn run(options: &FixedCostOptions) -> Result<(), BenchError> {
    let exe = std::env::current_exe().map_err(BenchError::Io)?;
    let dir = std::env::temp_dir().join(format!("simbench-fixed-cost-{}", std::process::id()));
    std::fs::create_dir_all(&dir).map_err(BenchError::Io)?;
    let mut floor = Figures::new("process start and exit (--version)");
    let mut local = Figures::new("run in-process");
    let mut processes = Figures::new("run as processes (defaults)");
    let result = (|| {
        for round in 0..options.runs.max(1) {
            if hosting::signals::interrupted() {
                break;
            }
            let started = Instant::now();
            let status = Command::new(&exe)
                .arg("--version")
                .stdout(Stdio::null())
                .status()
                .map_err(BenchError::Io)?;
            floor.fixed.record(started.elapsed());
            if !status.success() {
                return Err(variant("--version", format!("exited with {status}")));
            }
            for (figures, extra) in [(&mut local, Some("--in-process")), (&mut processes, None)] {
                let out = dir.join(format!("{round}-{}", extra.unwrap_or("processes")));
                let (took, phases) = run_once(&exe, &options.config, &out, extra)?;
                let stepping = Duration::from_secs_f64(phases.stepping_s);
                figures.fixed.record(took.saturating_sub(stepping));
                figures.phases.push(phases);
                let _ = std::fs::remove_dir_all(&out);
            }
        }
        Ok(())
    })();
    let _ = std::fs::remove_dir_all(&dir);
    result?;
    print(&options.config, &floor, &local, &processes);
    Ok(())
}

fn variant(name: &str, message: String) -> BenchError {
    BenchError::Variant {
        name: name.to_string(),
        message,
    }
}

/// One run of `config` into `out`: its wall time from the start of the process to its
/// exit, and its phases.
fn run_once(
    exe: &Path,
    config: &Path,
    out: &Path,
    extra: Option<&str>,
) -> Result<(Duration, Phases), BenchError> {
    let name = extra.unwrap_or("processes");
    let started = Instant::now();
    let output = Command::new(exe)
        .arg("run")
        .arg(config)
        .arg("--out")
        .arg(out)
        .args(["-q", "--force"])
        .args(extra)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .output()
        .map_err(BenchError::Io)?;
    let took = started.elapsed();
    // A completed run, or one whose verdicts failed (4): either ran every step.
    if !engine::variant_process::completed(output.status.code()) {
        return Err(variant(
            name,
            format!(
                "exited with {}: {}",
                output.status,
                String::from_utf8_lossy(&output.stderr).trim()
            ),
        ));
    }
    let summary =
        engine::summary::Summary::of_run(out).map_err(|e| variant(name, e.to_string()))?;
    Ok((took, summary.phases))
}

/// One phase's seconds, read from a run's phases.
type PhaseOf = fn(&Phases) -> f64;

fn print(config: &Path, floor: &Figures, local: &Figures, processes: &Figures) {
    let runs = floor.fixed.count();
    println!(
        "{}: fixed cost of a run (process start to exit, minus its stepping), {runs} runs of each, alternating; ms",
        config.display()
    );
    println!(
        "{:<36} {:>8} {:>8} {:>8} {:>8} {:>10}",
        "", "p50", "p90", "p99", "max", "x floor p50"
    );
    let floor_p50 = floor.fixed.percentiles().p50_us.max(1.0);
    for f in [floor, local, processes] {
        let p = f.fixed.percentiles();
        println!(
            "{:<36} {:>8.1} {:>8.1} {:>8.1} {:>8.1} {:>10.1}",
            f.label,
            p.p50_us / 1e3,
            p.p90_us / 1e3,
            p.p99_us / 1e3,
            p.max_us / 1e3,
            p.p50_us / floor_p50
        );
    }
    println!("phases of the run as processes, p50 / p99 ms:");
    let phase = |get: PhaseOf| {
        let mut r = LatencyRecorder::new();
        for p in &processes.phases {
            r.record(Duration::from_secs_f64(get(p)));
        }
        let p = r.percentiles();
        format!("{:.1} / {:.1}", p.p50_us / 1e3, p.p99_us / 1e3)
    };
    let rows: [(&str, PhaseOf); 8] = [
        ("validation", |p| p.validation_s),
        ("sweep", |p| p.sweep_s),
        ("services", |p| p.services_s),
        ("spawn", |p| p.spawn_s),
        ("handshake", |p| p.handshake_s),
        ("shutdown", |p| p.shutdown_s),
        ("results", |p| p.results_s),
        ("stepping (not counted)", |p| p.stepping_s),
    ];
    for (name, get) in rows {
        println!("  {name:<24} {}", phase(get));
    }
    let (a, b) = (
        processes.fixed.percentiles().p50_us,
        local.fixed.percentiles().p50_us,
    );
    println!(
        "process hosting adds {:.1} ms at p50 to the in-process run's fixed cost ({:.1}x)",
        (a - b) / 1e3,
        a / b.max(1.0)
    );
}

//! The run summary: `summary.json` in the run folder, and the same figures printed.
//! What the bench writes it reads back as a [`Summary`] too ([`Summary::read`]): a
//! summary of an older bench (without the fields added since) or of a crashed run (a few
//! fields only) reads with those fields empty.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::Write;
use std::os::unix::fs::FileExt;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Deserializer, Serialize};

use crate::owner::Owner;
use crate::run_dir::RunFolderError;
use hosting::latency::{Histogram, Percentiles};
use hosting::realtime::Privileges;
use master::timing::{SlackPercentiles, WorstStep};
use master::NonFinite;

#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(default)]
pub struct ComponentSummary {
    pub name: String,
    pub kind: String,
    pub role: String,
    /// Where it ran: `processes` (a process of its own) or `in-process` (inside the
    /// orchestrator).
    #[serde(default)]
    pub hosting: String,
    /// Process id under process hosting.
    pub pid: Option<u32>,
    /// Time each of its lifecycle calls took (`do_step`), measured where it runs.
    pub compute_time: Percentiles,
    pub compute_time_histogram: Histogram,
    /// Design results and other calculated parameters, SI.
    #[serde(deserialize_with = "non_finite_as_null")]
    pub calculated_parameters: BTreeMap<String, f64>,
    /// Every output at the end of a completed run (counters such as clamped inputs too).
    #[serde(deserialize_with = "non_finite_as_null")]
    pub final_outputs: BTreeMap<String, f64>,
    /// The SI unit of each calculated parameter and output, for the printed summary
    /// (`summary.json` keeps the SI numbers and leaves these out).
    #[serde(skip)]
    pub units: BTreeMap<String, String>,
}

#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(default)]
pub struct RealtimeSummary {
    /// Simulated seconds per wall-clock second the run was paced to.
    pub factor: f64,
    pub overrun: String,
    /// Steps that ended after their wall-clock deadline.
    pub deadline_misses: u64,
    pub worst_miss_us: f64,
    /// `(step, by how much [µs])` of the first misses.
    pub first_misses: Vec<(u64, f64)>,
    /// How late steps started against their wall-clock time.
    pub start_jitter: Percentiles,
    pub start_jitter_histogram: Histogram,
    /// The slack left before each deadline: the lower tail (`p99_us`: 99 % of the steps
    /// had at least this much), and the histogram of every step's slack.
    pub slack: SlackPercentiles,
    pub slack_histogram: Histogram,
    /// The steps with the least slack (negative: a miss), least first.
    pub worst_steps: Vec<WorstStep>,
    /// Wall time given up by `overrun = "skip"` re-basing the schedule [µs].
    pub slipped_us: f64,
    /// How the master waited for each step's time, and how long it spun at most [µs].
    pub wake: String,
    pub spin_us: f64,
    /// The `SCHED_FIFO` priority the run asked for (none: `off`, or a polling wait).
    pub requested_priority: Option<u8>,
    /// What the master was granted (scheduler, memory lock), and what not and why.
    pub privileges: Privileges,
    /// The per-second series of the run's timing (`orchestrator plot RUN/timing.csv`).
    pub timing_file: String,
    pub timing_rows_dropped: u64,
}

#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(default)]
pub struct Summary {
    pub scenario: String,
    pub config_file: String,
    /// SHA-256 over the config file and every base it extends.
    pub config_hash: String,
    pub hosting: String,
    /// `completed`, `failed`, `interrupted` or `stopped` (by its control handle).
    pub status: String,
    pub error: Option<String>,
    /// A completed run that a component asked to end before its stop time.
    pub ended_by: Option<EndedBy>,
    pub start_time_s: f64,
    pub step_size_s: f64,
    pub steps_planned: u64,
    /// Steps whose every signal was logged (the log has this many rows when it keeps
    /// every step, `log_every` = 1).
    pub rows_logged: u64,
    /// `[log] decimate`: log.csv keeps every `log_every`-th step, step 0 first (0 in a
    /// summary from before it was told: every step).
    pub log_every: u64,
    /// Rows in log.csv.
    pub log_rows: u64,
    pub simulated_time_s: f64,
    pub wall_time_s: f64,
    /// Simulated seconds per wall-clock second.
    pub real_time_factor: f64,
    /// Exchange time of each step, all components together.
    pub step_latency: Percentiles,
    pub step_latency_histogram: Histogram,
    /// How the processes waited: `blocking`, `yield` or `spin` (empty in-process).
    pub wait: String,
    /// What carried their notifications: `semaphore` or `datagram` (empty in-process).
    pub events: String,
    /// Why: `the config`, or the external component that needs datagram events.
    pub events_chosen_by: String,
    /// CPUs the run was pinned to (empty: not pinned), and why.
    pub cpus: Vec<usize>,
    pub cpus_chosen_by: String,
    /// Outputs that were NaN or infinite.
    pub non_finite: Vec<NonFinite>,
    /// Real-time pacing, if the run was paced.
    pub realtime: Option<RealtimeSummary>,
    pub components: Vec<ComponentSummary>,
    pub log_file: String,
    /// The scenario's verdicts, evaluated after the run (empty without any).
    pub verdicts: Vec<observers::verdicts::Outcome>,
    /// The wall time of each phase of the run.
    pub phases: hosting::phases::Phases,
    /// The overrides applied, in order (as `overrides.csv` lists them); left out when none.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub overrides: Vec<OverrideSummary>,
    /// Per host of components on other machines: the network part of their hand-offs
    /// beside zenoh's own round trip over the same link; left out when none.
    #[serde(skip_serializing_if = "BTreeMap::is_empty")]
    pub network: BTreeMap<String, NetworkSummary>,
}

/// The hand-offs to one other host: each one's round trip minus the remote component's
/// compute time (from its sample's header), and zenoh's round trip over the same link
/// measured at the start of the run.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct NetworkSummary {
    pub endpoint: String,
    pub hand_offs: u64,
    pub p50_us: f64,
    pub p99_us: f64,
    pub floor_p50_us: f64,
    pub floor_p99_us: f64,
    pub floor_round_trips: u64,
    /// p50 over floor_p50 (the target is at most 1.5).
    pub ratio: f64,
}

/// One override applied: from `step` (at `time_s`) on, `signal` held at `value`
/// (`null`: released), asked for by `who`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct OverrideSummary {
    pub step: u64,
    pub time_s: f64,
    pub signal: String,
    pub value: Option<f64>,
    pub who: String,
}

/// The component that asked to end the simulation, when, and why.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct EndedBy {
    pub component: String,
    /// Where its outputs were valid when it asked [s].
    pub time_s: f64,
    pub reason: String,
    /// The last instant of the log [s]: `time_s`, or the instant before when the
    /// component stopped within a step.
    pub last_logged_s: f64,
}

/// A map of numbers as `serde_json` writes it: a NaN or an infinity is written `null`,
/// read back as NaN.
fn non_finite_as_null<'de, D: Deserializer<'de>>(
    deserializer: D,
) -> Result<BTreeMap<String, f64>, D::Error> {
    let values: BTreeMap<String, Option<f64>> = Deserialize::deserialize(deserializer)?;
    Ok(values
        .into_iter()
        .map(|(k, v)| (k, v.unwrap_or(f64::NAN)))
        .collect())
}

impl Summary {
    /// Reads the `summary.json` at `path`. A reservation (a run still going, or killed)
    /// reads as a summary of status `running` with its scenario only.
    pub fn read(path: &Path) -> Result<Summary, RunFolderError> {
        let text = std::fs::read_to_string(path).map_err(|source| RunFolderError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        Summary::parse(&text, path)
    }

    /// The summary `text` (read from `path`) holds: a run's summary names its status.
    pub fn parse(text: &str, path: &Path) -> Result<Summary, RunFolderError> {
        let summary: Summary =
            serde_json::from_str(text).map_err(|source| RunFolderError::Malformed {
                path: path.to_path_buf(),
                source,
            })?;
        if summary.status.is_empty() {
            return Err(RunFolderError::NoStatus {
                path: path.to_path_buf(),
            });
        }
        Ok(summary)
    }

    /// The summary in run folder `dir` ([`crate::run_dir::SUMMARY_FILE`]).
    pub fn of_run(dir: &Path) -> Result<Summary, RunFolderError> {
        Summary::read(&dir.join(crate::run_dir::SUMMARY_FILE))
    }
}

/// `summary.json`, reserved when the run starts so that a disk that fills during the run
/// still has room for it: the summary is written over the reservation at the end. Until
/// then the file reads `{"status": "running", "scenario": …, "owner": {…}}` (and stays so
/// if the orchestrator is killed): the owner names the orchestrator by pid, start time
/// and boot ([`crate::owner::Owner`]), so that `clean` can tell a run still going from one
/// that was killed, even once its pid is reused. The first bytes are always
/// `{"status": "running"` (what older readers look for).
pub struct SummaryFile {
    file: File,
    path: PathBuf,
}

/// What a reservation records (see [`SummaryFile`]).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Reservation {
    pub scenario: Option<String>,
    /// `None` in a reservation of an older bench, or where `/proc` could not be read.
    pub owner: Option<Owner>,
}

/// How every reservation begins.
pub const RESERVATION_PREFIX: &str = "{\"status\": \"running\"";

impl Reservation {
    /// The reservation `text` holds; `None` if it is not one (a finished summary).
    pub fn parse(text: &str) -> Option<Reservation> {
        if !text.starts_with(RESERVATION_PREFIX) {
            return None;
        }
        let value: serde_json::Value = serde_json::from_str(text.trim_end()).ok()?;
        if value.get("status")?.as_str()? != "running" {
            return None;
        }
        Some(Reservation {
            scenario: value
                .get("scenario")
                .and_then(|s| s.as_str())
                .map(str::to_string),
            owner: value
                .get("owner")
                .and_then(|o| serde_json::from_value(o.clone()).ok()),
        })
    }

    /// The reservation's text: valid JSON, `RESERVATION_PREFIX` first.
    fn text(&self) -> String {
        let mut text = String::from(RESERVATION_PREFIX);
        if let Some(scenario) = &self.scenario {
            text.push_str(", \"scenario\": ");
            text.push_str(&serde_json::Value::from(scenario.as_str()).to_string());
        }
        if let Some(owner) = &self.owner {
            text.push_str(", \"owner\": ");
            text.push_str(&serde_json::to_string(owner).expect("an owner serializes"));
        }
        text.push('}');
        text
    }
}

impl SummaryFile {
    /// Bytes set aside: a summary takes a few KiB (more with many components).
    const RESERVED_BYTES: usize = 16 << 10;

    /// Creates `path` holding a reservation; the error is the file's (the caller names it).
    pub fn reserve(path: &Path, scenario: &str) -> std::io::Result<SummaryFile> {
        let reservation = Reservation {
            scenario: Some(scenario.to_string()),
            owner: Owner::this_process(),
        };
        let mut text = reservation.text();
        // A scenario name long enough to fill the room is cut from the reservation only.
        if text.len() + 1 > Self::RESERVED_BYTES {
            text = Reservation {
                scenario: None,
                ..reservation
            }
            .text();
        }
        text.push_str(&" ".repeat(Self::RESERVED_BYTES.saturating_sub(text.len() + 1)));
        text.push('\n');
        let mut file = File::create(path)?;
        if let Err(e) = file.write_all(text.as_bytes()) {
            // A full disk: no half-written reservation is left to pass for a summary.
            let _ = std::fs::remove_file(path);
            return Err(e);
        }
        Ok(SummaryFile {
            file,
            path: path.to_path_buf(),
        })
    }

    /// The file, for [`hosting::signals::arm_crash_summary`].
    pub fn fd(&self) -> std::os::fd::RawFd {
        std::os::fd::AsRawFd::as_raw_fd(&self.file)
    }

    /// Writes the summary over the reservation; on failure no half summary is left.
    pub fn write(self, summary: &Summary) -> Result<(), SummaryWriteError> {
        hosting::signals::disarm_crash_summary();
        let text = serde_json::to_string_pretty(summary).expect("a summary serializes") + "\n";
        let written = self
            .file
            .write_all_at(text.as_bytes(), 0)
            .and_then(|()| self.file.set_len(text.len() as u64));
        written.map_err(|source| {
            let _ = std::fs::remove_file(&self.path);
            SummaryWriteError {
                path: self.path.clone(),
                source,
            }
        })
    }
}

/// The summary could not be written over its reservation (which is removed).
#[derive(Debug, thiserror::Error)]
#[error("cannot write the summary {}: {source}", path.display())]
pub struct SummaryWriteError {
    pub path: PathBuf,
    pub source: std::io::Error,
}

impl Drop for SummaryFile {
    /// Its file closes: a crash must not write into whatever file gets its number next.
    fn drop(&mut self) {
        hosting::signals::disarm_crash_summary();
    }
}

impl RealtimeSummary {
    /// The pacing figures for the terminal, as a rig reports them.
    pub fn text(&self) -> String {
        let j = &self.start_jitter;
        let s = &self.slack;
        let mut out = format!(
            "realtime   x{} ({}, {}, memory locked: {}): {} of {} deadlines missed (worst by {:.1} us)\n",
            self.factor,
            self.overrun,
            self.privileges.scheduler,
            self.privileges.memory_locked,
            self.deadline_misses,
            j.count,
            self.worst_miss_us
        );
        out.push_str(&format!(
            "  start jitter p50 {:.1} us, p90 {:.1}, p99 {:.1}, p99.9 {:.1}, p99.99 {:.1}, max {:.1} us\n",
            j.p50_us, j.p90_us, j.p99_us, j.p999_us, j.p9999_us, j.max_us
        ));
        out.push_str(&format!(
            "  slack     p50 {:.1} us, p90 {:.1}, p99 {:.1}, p99.9 {:.1}, p99.99 {:.1}, min {:.1} us (at least, for that share of steps)\n",
            s.p50_us, s.p90_us, s.p99_us, s.p999_us, s.p9999_us, s.min_us
        ));
        if self.slipped_us > 0.0 {
            out.push_str(&format!(
                "  skipped   {:.1} us of wall time given up after overruns\n",
                self.slipped_us
            ));
        }
        if !self.worst_steps.is_empty() {
            out.push_str("  worst steps (least slack first):\n");
        }
        for w in &self.worst_steps {
            out.push_str(&format!(
                "    step {:<8} t = {:<10} slack {:>9.1} us, started {:>8.1} us late, step time {:>8.1} us\n",
                w.step,
                format!("{} s", master::time_text(w.time_s)),
                w.slack_us,
                w.start_jitter_us,
                w.step_time_us
            ));
        }
        out
    }
}

impl Summary {
    /// A few lines for the terminal.
    pub fn text(&self) -> String {
        let l = &self.step_latency;
        let mut out = format!(
            "scenario   {} ({})\nstatus     {}\nsteps      {} of {} logged, h = {} s, {} s simulated\nwall time  {:.3} s, real-time factor {:.1}\nstep time  p50 {:.1} us, p99 {:.1} us, max {:.1} us ({})\n",
            self.scenario,
            self.hosting,
            self.status,
            self.rows_logged,
            self.steps_planned + 1,
            self.step_size_s,
            self.simulated_time_s,
            self.wall_time_s,
            self.real_time_factor,
            l.p50_us,
            l.p99_us,
            l.max_us,
            self.hosting
        );
        if self.log_every > 1 {
            out.push_str(&format!(
                "log        every {}-th step kept: {} rows in {}\n",
                self.log_every, self.log_rows, self.log_file
            ));
        }
        if let Some(ended) = &self.ended_by {
            out.push_str(&format!(
                "ended      by component '{}' at t = {} s: {}\n",
                ended.component,
                cosim::display::time_text(ended.time_s),
                ended.reason
            ));
        }
        if !self.events.is_empty() {
            let cpus = if self.cpus.is_empty() {
                "any".to_string()
            } else {
                format!("{:?}", self.cpus)
            };
            let why = if self.events_chosen_by == "the config" {
                String::new()
            } else {
                format!(" ({})", self.events_chosen_by)
            };
            out.push_str(&format!(
                "transport  {} events{why}, {} wait, CPUs {cpus} ({})\n",
                self.events, self.wait, self.cpus_chosen_by
            ));
        }
        if let Some(r) = &self.realtime {
            out.push_str(&r.text());
        }
        for e in &self.non_finite {
            out.push_str(&format!(
                "non-finite {} = {} first at t = {} s, {} times\n",
                e.signal, e.first_value, e.first_time, e.count
            ));
        }
        for c in &self.components {
            if c.compute_time.count > 0 {
                out.push_str(&format!(
                    "{:<10} do_step p50 {:.1} us, p99 {:.1} us, max {:.1} us{}\n",
                    c.name,
                    c.compute_time.p50_us,
                    c.compute_time.p99_us,
                    c.compute_time.max_us,
                    c.pid.map_or(String::new(), |p| format!(" (pid {p})"))
                ));
            }
            if !c.calculated_parameters.is_empty() {
                let values: Vec<String> = c
                    .calculated_parameters
                    .iter()
                    .map(|(k, v)| {
                        let unit = c.units.get(k).map_or("", String::as_str);
                        format!("{k} = {}", cosim::display::sheet_value(*v, unit))
                    })
                    .collect();
                out.push_str(&format!("{:<10} {}\n", c.name, values.join(", ")));
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_reservation_is_json_naming_this_process_and_reads_back() {
        let dir = std::env::temp_dir().join(format!("summary-reserve-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("summary.json");
        let reserved = SummaryFile::reserve(&path, "hw1 \"quoted\"").unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        assert_eq!(text.len(), SummaryFile::RESERVED_BYTES);
        assert!(text.starts_with("{\"status\": \"running\", "), "{text}");
        let value: serde_json::Value = serde_json::from_str(&text).unwrap();
        assert_eq!(value["status"], "running");
        assert_eq!(value["owner"]["pid"], std::process::id());
        let read = Reservation::parse(&text).unwrap();
        assert_eq!(read.scenario.as_deref(), Some("hw1 \"quoted\""));
        assert_eq!(read.owner, Owner::this_process());
        drop(reserved);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn older_reservations_and_finished_summaries() {
        let old = format!("{{\"status\": \"running\"}}{}\n", " ".repeat(100));
        assert_eq!(
            Reservation::parse(&old),
            Some(Reservation {
                scenario: None,
                owner: None
            })
        );
        assert_eq!(
            Reservation::parse("{\n  \"scenario\": \"x\",\n  \"status\": \"completed\"\n}\n"),
            None
        );
        assert_eq!(Reservation::parse("{\"status\": \"running\", broken"), None);
    }
}

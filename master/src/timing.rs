//! How a paced run kept to the wall clock, reported the way a real-time rig reports it:
//! deadline misses, the distribution of step start jitter and of the slack left before
//! each deadline, the worst ten steps, and a per-second series for a figure of jitter over
//! time (`timing.csv`). Every part streams in bounded memory: two histograms, a heap of
//! ten, and at most [`MAX_TIMING_ROWS`] one-second rows.

use std::collections::BinaryHeap;
use std::io::Write;
use std::path::Path;
use std::time::Duration;

use serde::{Deserialize, Serialize};

use hosting::latency::LatencyRecorder;

/// How many misses a paced run lists one by one, in order.
const LISTED_MISSES: usize = 20;
/// How many of the worst steps (least slack) a paced run keeps.
pub const WORST_STEPS: usize = 10;
/// Wall-clock length of one row of `timing.csv` [ns].
const ROW_NS: u64 = 1_000_000_000;
/// The most rows `timing.csv` gets: 36 hours of one-second rows (a few MB). Later
/// seconds are counted, not kept.
pub const MAX_TIMING_ROWS: usize = 1 << 17;

/// One step's timing [ns]: how late it started, how long its exchange took, and the slack
/// left before its deadline (negative: missed by that much).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub struct StepTiming {
    /// First, so that the heap orders by it.
    pub slack_ns: i64,
    pub step: u64,
    pub start_jitter_ns: u64,
    pub exchange_ns: u64,
}

/// One second of wall time.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Row {
    second: u64,
    steps: u64,
    misses: u64,
    jitter_max_ns: u64,
    jitter_sum_ns: u64,
    slack_min_ns: i64,
    exchange_max_ns: u64,
}

/// The pacing figures of one run.
#[derive(Debug, Clone, Default)]
pub struct PacingRecord {
    /// How late each step started against its wall-clock time.
    pub start_lateness: LatencyRecorder,
    /// The slack left before each deadline (a missed deadline counts as none).
    pub slack: LatencyRecorder,
    /// Steps that finished after their deadline (the next step's wall-clock time).
    pub miss_count: u64,
    pub worst_miss: Duration,
    /// The first misses: `(step, by how much)`.
    pub first_misses: Vec<(u64, Duration)>,
    /// The steps with the least slack: a max-heap on slack, at most [`WORST_STEPS`].
    worst: BinaryHeap<StepTiming>,
    rows: Vec<Row>,
    /// The second the last step fell in.
    row_second: Option<u64>,
    /// Seconds beyond [`MAX_TIMING_ROWS`] not kept as rows.
    pub rows_dropped: u64,
    /// Wall time given up by the `skip` catch-up rule.
    pub slipped: Duration,
}

impl PacingRecord {
    /// Records step `timing`, which was due `due_offset_ns` after pacing began.
    pub fn record(&mut self, due_offset_ns: u64, timing: StepTiming) {
        self.start_lateness.record_ns(timing.start_jitter_ns);
        self.slack.record_ns(timing.slack_ns.max(0) as u64);
        if timing.slack_ns < 0 {
            let late = Duration::from_nanos(timing.slack_ns.unsigned_abs());
            self.miss_count += 1;
            self.worst_miss = self.worst_miss.max(late);
            if self.first_misses.len() < LISTED_MISSES {
                self.first_misses.push((timing.step, late));
            }
        }
        if self.worst.len() < WORST_STEPS {
            self.worst.push(timing);
        } else if self.worst.peek().is_some_and(|top| timing < *top) {
            self.worst.pop();
            self.worst.push(timing);
        }
        self.add_to_row(due_offset_ns / ROW_NS, &timing);
    }

    fn add_to_row(&mut self, second: u64, t: &StepTiming) {
        if self.row_second != Some(second) {
            self.row_second = Some(second);
            if self.rows.len() < MAX_TIMING_ROWS {
                self.rows.push(Row {
                    second,
                    ..Row::empty()
                });
            } else {
                self.rows_dropped += 1;
            }
        }
        if self.rows_dropped > 0 {
            return;
        }
        let row = self.rows.last_mut().expect("a row");
        row.steps += 1;
        row.misses += u64::from(t.slack_ns < 0);
        row.jitter_max_ns = row.jitter_max_ns.max(t.start_jitter_ns);
        row.jitter_sum_ns = row.jitter_sum_ns.saturating_add(t.start_jitter_ns);
        row.slack_min_ns = row.slack_min_ns.min(t.slack_ns);
        row.exchange_max_ns = row.exchange_max_ns.max(t.exchange_ns);
    }

    /// The worst steps, least slack first.
    pub fn worst_steps(&self) -> Vec<StepTiming> {
        let mut v = self.worst.clone().into_sorted_vec();
        v.truncate(WORST_STEPS);
        v
    }

    /// Writes the per-second series as a CSV that `orchestrator plot` reads: `time [s]`
    /// (the start of the second, from the first step), then `pacing.*` columns.
    pub fn write_series(&self, path: &Path) -> std::io::Result<()> {
        let named =
            |e: std::io::Error| std::io::Error::new(e.kind(), format!("{}: {e}", path.display()));
        let mut out = std::io::BufWriter::new(std::fs::File::create(path).map_err(named)?);
        writeln!(
            out,
            "time [s],pacing.steps [1],pacing.misses [1],pacing.start_jitter_max [us],pacing.start_jitter_mean [us],pacing.slack_min [us],pacing.step_time_max [us]"
        )
        .map_err(named)?;
        let us = |ns: f64| ns / 1e3;
        for r in &self.rows {
            writeln!(
                out,
                "{},{},{},{},{},{},{}",
                r.second,
                r.steps,
                r.misses,
                us(r.jitter_max_ns as f64),
                us(r.jitter_sum_ns as f64 / r.steps.max(1) as f64),
                us(r.slack_min_ns as f64),
                us(r.exchange_max_ns as f64)
            )
            .map_err(named)?;
        }
        out.flush().map_err(named)
    }
}

impl Row {
    fn empty() -> Row {
        Row {
            second: 0,
            steps: 0,
            misses: 0,
            jitter_max_ns: 0,
            jitter_sum_ns: 0,
            slack_min_ns: i64::MAX,
            exchange_max_ns: 0,
        }
    }
}

/// The lower tail of the slack [µs]: the slack at least 50 %, 90 %, 99 %, 99.9 % and
/// 99.99 % of the steps had, and the least (0 when a deadline was missed).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
pub struct SlackPercentiles {
    pub count: u64,
    pub p50_us: f64,
    pub p90_us: f64,
    pub p99_us: f64,
    pub p999_us: f64,
    pub p9999_us: f64,
    pub min_us: f64,
    pub mean_us: f64,
}

impl SlackPercentiles {
    pub fn of(slack: &LatencyRecorder) -> SlackPercentiles {
        if slack.count() == 0 {
            return SlackPercentiles::default();
        }
        let p = slack.percentiles();
        SlackPercentiles {
            count: p.count,
            p50_us: slack.quantile_us(0.5),
            p90_us: slack.quantile_us(0.1),
            p99_us: slack.quantile_us(0.01),
            p999_us: slack.quantile_us(0.001),
            p9999_us: slack.quantile_us(0.0001),
            min_us: slack.min_us(),
            mean_us: p.mean_us,
        }
    }
}

/// One of the worst steps, for the summary.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct WorstStep {
    pub step: u64,
    /// Its simulated start time [s].
    pub time_s: f64,
    pub start_jitter_us: f64,
    pub step_time_us: f64,
    /// Negative: the deadline was missed by that much.
    pub slack_us: f64,
}

impl WorstStep {
    pub fn of(t: &StepTiming, time_s: f64) -> WorstStep {
        WorstStep {
            step: t.step,
            time_s,
            start_jitter_us: t.start_jitter_ns as f64 / 1e3,
            step_time_us: t.exchange_ns as f64 / 1e3,
            slack_us: t.slack_ns as f64 / 1e3,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn timing(step: u64, slack_ns: i64) -> StepTiming {
        StepTiming {
            slack_ns,
            step,
            start_jitter_ns: 1_000,
            exchange_ns: 5_000,
        }
    }

    #[test]
    fn keeps_the_ten_steps_with_least_slack_and_counts_misses() {
        let mut r = PacingRecord::default();
        for k in 0..1000u64 {
            let slack = if k % 97 == 0 {
                -(k as i64)
            } else {
                k as i64 * 10
            };
            r.record(k * 1_000_000, timing(k, slack));
        }
        let worst = r.worst_steps();
        assert_eq!(worst.len(), WORST_STEPS);
        assert_eq!(worst[0].step, 970);
        assert!(worst.windows(2).all(|w| w[0].slack_ns <= w[1].slack_ns));
        // 0, 97, …, 970: eleven multiples, of which step 0 has slack 0 (not a miss).
        assert_eq!(r.miss_count, 10);
        assert_eq!(r.worst_miss, Duration::from_nanos(970));
        assert_eq!(r.rows.len(), 1);
        assert_eq!(r.rows[0].steps, 1000);
        assert_eq!(r.rows[0].misses, 10);
    }

    #[test]
    fn rows_are_bounded() {
        let mut r = PacingRecord::default();
        for k in 0..(MAX_TIMING_ROWS as u64 + 5) {
            r.record(k * ROW_NS, timing(k, 1));
        }
        assert_eq!(r.rows.len(), MAX_TIMING_ROWS);
        assert_eq!(r.rows_dropped, 5);
    }

    #[test]
    fn slack_tail_reads_the_low_end() {
        let mut slack = LatencyRecorder::new();
        for us in 1..=1000u64 {
            slack.record_ns(us * 1000);
        }
        let s = SlackPercentiles::of(&slack);
        assert!((s.p50_us - 500.0).abs() < 1.0, "{s:?}");
        assert!((s.p99_us - 10.0).abs() < 0.1, "{s:?}");
        assert_eq!(s.min_us, 1.0);
    }
}

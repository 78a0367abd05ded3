//! The live feed of a run: what the master's thread hands over each step, and what the
//! page's event streams read.
//!
//! The master's thread never waits for the web: [`LiveObserver`] copies each step's
//! signals into a batch of its own and, about [`FRAMES_PER_S`] times a second, reduces
//! the batch to at most [`BUCKETS`] min/max pairs (a frame) and hands it over with a
//! `try_lock`. If a reader holds the lock just then, the batch grows and is handed over
//! at a later step; a batch that grew past [`MAX_BATCH_ROWS`] (a reader that held the
//! lock for seconds) is dropped and counted. The ring of frames is bounded: a slow
//! page misses the oldest frames, and its stream says how many.
//!
//! The observer also runs a verdict observer of its own, publishing to a
//! [`Board`]: each verdict's result shows as soon as it can no longer change (the run's
//! own verdicts, and its summary, are judged apart and are the same as without a view).

use std::collections::VecDeque;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex, OnceLock, TryLockError};
use std::time::{Duration, Instant};

use master::{ObserverError, StepObserver};
use observers::verdicts::{Board, VerdictObserver, VerdictSpec};
use scenario::Scenario;
use serde_json::{json, Value};

/// Frames made per second of wall time, at most: what a screen shows.
pub const FRAMES_PER_S: u64 = 60;
/// Min/max pairs per frame, at most.
pub const BUCKETS: usize = 16;
/// Frames kept for the streams; a page further behind misses the oldest.
pub const RING_FRAMES: usize = 512;
/// Steps a batch may hold while the ring is locked; beyond, the batch is dropped.
pub const MAX_BATCH_ROWS: usize = 1 << 16;
/// Signals fed, at most (every output of every component, in order, up to this).
pub const MAX_SIGNALS: usize = 256;

const FRAME_INTERVAL: Duration = Duration::from_nanos(1_000_000_000 / FRAMES_PER_S);
/// The clock is read every this many steps only (a fast run makes thousands a frame).
const CLOCK_EVERY: u64 = 8;

/// A signal the feed carries: an output of a component.
#[derive(Debug, Clone)]
pub struct LiveSignal {
    pub name: String,
    pub unit: String,
    pub description: String,
    component: usize,
    output: usize,
}

/// What the page's override picker offers: a variable an override of this run can hold
/// (an input, an output or a tunable parameter), from the components' descriptions.
#[derive(Debug, Clone, PartialEq)]
pub struct Overridable {
    pub name: String,
    pub unit: String,
    /// `input`, `output` or `tunable parameter`.
    pub what: &'static str,
    pub description: String,
}

/// Every variable of the scenario's components that the run accepts an override of, in
/// the components' order, each component's inputs, then outputs, then tunable parameters.
fn overridables(scenario: &Scenario) -> Vec<Overridable> {
    let table = scenario.override_table();
    scenario
        .components
        .iter()
        .flat_map(|spec| {
            let d = &spec.description;
            let inputs = d.inputs().map(|v| (v, "input"));
            let outputs = d.outputs().map(|v| (v, "output"));
            let tunables = d.tunables().map(|v| (v, "tunable parameter"));
            inputs
                .chain(outputs)
                .chain(tunables)
                .map(|(v, what)| Overridable {
                    name: format!("{}.{}", spec.name, v.name),
                    unit: v.unit.to_string(),
                    what,
                    description: v.description.to_string(),
                })
                .collect::<Vec<_>>()
        })
        .filter(|o| table.target(&o.name).is_ok())
        .collect()
}

/// The steps between two hand-overs reduced to min/max pairs: for each bucket two
/// points, its first and last time, each signal's extremes in the order they came (one
/// point for a bucket of one step).
#[derive(Debug, Clone)]
pub struct Frame {
    pub seq: u64,
    /// Two times per bucket (one for a bucket of one step).
    pub t: Vec<f64>,
    /// Per signal, a value per time.
    pub v: Vec<Vec<f64>>,
}

#[derive(Default)]
struct Ring {
    next_seq: u64,
    frames: VecDeque<Arc<Frame>>,
}

impl Ring {
    /// Numbers `frame` and keeps it, the oldest given up when the ring is full.
    fn push(&mut self, mut frame: Frame) {
        frame.seq = self.next_seq;
        self.next_seq += 1;
        if self.frames.len() == RING_FRAMES {
            self.frames.pop_front();
        }
        self.frames.push_back(Arc::new(frame));
    }
}

/// What is known of the run as it goes; shared by the master's observer and the server.
pub struct Feed {
    scenario: String,
    signals: Vec<LiveSignal>,
    /// Signals of the run beyond [`MAX_SIGNALS`], not fed.
    signals_left_out: usize,
    overridable: Vec<Overridable>,
    components: Vec<(String, String, String)>,
    verdicts: Vec<VerdictSpec>,
    /// What is known of the verdicts before the end.
    board: Arc<Board>,
    start_time: f64,
    step_size: f64,
    steps_planned: u64,
    pacing: Option<f64>,
    ring: Mutex<Ring>,
    /// First step's wall-clock instant.
    started: OnceLock<Instant>,
    steps_seen: AtomicU64,
    last_step: AtomicU64,
    last_time: AtomicU64,
    /// Wall time of the last step since `started` [ns].
    last_wall_ns: AtomicU64,
    deadline_misses: AtomicU64,
    batches_dropped: AtomicU64,
    ended: AtomicBool,
    summary: Mutex<Option<Value>>,
}

impl Feed {
    pub fn new(scenario: &Scenario) -> Arc<Feed> {
        let all: Vec<LiveSignal> = scenario
            .components
            .iter()
            .enumerate()
            .flat_map(|(c, spec)| {
                spec.description
                    .outputs()
                    .enumerate()
                    .map(move |(o, v)| LiveSignal {
                        name: format!("{}.{}", spec.name, v.name),
                        unit: v.unit.to_string(),
                        description: v.description.to_string(),
                        component: c,
                        output: o,
                    })
            })
            .collect();
        let left_out = all.len().saturating_sub(MAX_SIGNALS);
        let signals = all.into_iter().take(MAX_SIGNALS).collect();
        Arc::new(Feed {
            scenario: scenario.name.clone(),
            signals,
            signals_left_out: left_out,
            overridable: overridables(scenario),
            components: scenario
                .components
                .iter()
                .enumerate()
                .map(|(i, c)| {
                    (
                        c.name.clone(),
                        c.kind.label(),
                        scenario.hosting_of(i).as_str().to_string(),
                    )
                })
                .collect(),
            verdicts: scenario.verdicts.clone(),
            board: Board::new(&scenario.verdicts),
            start_time: scenario.run.start_time,
            step_size: scenario.run.step_size,
            steps_planned: scenario.run.steps,
            pacing: scenario.run.pacing.map(|p| p.factor),
            ring: Mutex::new(Ring::default()),
            started: OnceLock::new(),
            steps_seen: AtomicU64::new(0),
            last_step: AtomicU64::new(0),
            last_time: AtomicU64::new(scenario.run.start_time.to_bits()),
            last_wall_ns: AtomicU64::new(0),
            deadline_misses: AtomicU64::new(0),
            batches_dropped: AtomicU64::new(0),
            ended: AtomicBool::new(false),
            summary: Mutex::new(None),
        })
    }

    /// The observer the master's thread gives every step.
    pub fn observer(self: &Arc<Feed>) -> LiveObserver {
        LiveObserver {
            feed: self.clone(),
            batch_t: Vec::new(),
            batch_v: vec![Vec::new(); self.signals.len()],
            last_frame: None,
            since_clock: 0,
            verdicts: VerdictObserver::new(&self.verdicts).publishing(self.board.clone()),
        }
    }

    pub fn signals(&self) -> &[LiveSignal] {
        &self.signals
    }

    /// The run ended: its summary (as `summary.json` holds it) is the last status.
    pub fn finish(&self, summary: Value) {
        *lock(&self.summary) = Some(summary);
        self.ended.store(true, Ordering::Release);
    }

    pub fn ended(&self) -> bool {
        self.ended.load(Ordering::Acquire)
    }

    pub fn overridable(&self) -> &[Overridable] {
        &self.overridable
    }

    /// The signals, for the page's picker, and what its override picker offers.
    pub fn signals_json(&self) -> Value {
        let list: Vec<Value> = self
            .signals
            .iter()
            .enumerate()
            .map(|(i, s)| {
                json!({"index": i, "name": s.name, "unit": s.unit, "description": s.description})
            })
            .collect();
        let overridable: Vec<Value> = self
            .overridable
            .iter()
            .map(|o| {
                json!({"name": o.name, "unit": o.unit, "what": o.what, "description": o.description})
            })
            .collect();
        json!({"signals": list, "left_out": self.signals_left_out, "overridable": overridable})
    }

    /// The run's state now.
    pub fn status_json(&self) -> Value {
        let steps_seen = self.steps_seen.load(Ordering::Acquire);
        let time = f64::from_bits(self.last_time.load(Ordering::Acquire));
        let wall = self.last_wall_ns.load(Ordering::Acquire) as f64 / 1e9;
        let simulated = time - self.start_time;
        let summary = lock(&self.summary).clone();
        let state = match (&summary, steps_seen) {
            (Some(s), _) => s
                .get("status")
                .and_then(Value::as_str)
                .unwrap_or("ended")
                .to_string(),
            (None, 0) => "starting".into(),
            (None, _) => "running".into(),
        };
        // A verdict's result: the summary's at the end; before, what the board knows
        // (a verdict that can no longer change), else pending.
        let verdicts: Vec<Value> = self
            .verdicts
            .iter()
            .enumerate()
            .map(|(i, spec)| {
                let name = &spec.name;
                let outcome = summary.as_ref().and_then(|s| {
                    s.get("verdicts")?
                        .as_array()?
                        .iter()
                        .find(|v| v.get("name").and_then(Value::as_str) == Some(name))
                });
                let known = self.board.known(i);
                if let Some(o) = outcome {
                    let mut v = json!({
                        "name": name,
                        "state": o.get("status").cloned().unwrap_or(Value::Null),
                        "shown": o.get("shown").cloned().unwrap_or(Value::Null),
                        "expect": o.get("expect").cloned().unwrap_or(Value::Null),
                        "message": o.get("message").cloned().unwrap_or(Value::Null),
                        "final": true,
                    });
                    // Known before the end: the summary has the same result (it could
                    // no longer change), and the page says when it was known.
                    if let Some(k) = known {
                        v["known_at_s"] = json!(k.time);
                    }
                    return v;
                }
                match known {
                    Some(known) => json!({
                        "name": name,
                        "state": known.outcome.status,
                        "shown": known.outcome.shown,
                        "expect": known.outcome.expect,
                        "message": known.outcome.message,
                        "final": false,
                        "known_at_step": known.step,
                        "known_at_s": known.time,
                    }),
                    None => json!({"name": name, "state": "pending", "final": false}),
                }
            })
            .collect();
        let components: Vec<Value> = self
            .components
            .iter()
            .map(|(name, kind, hosting)| {
                json!({"name": name, "kind": kind, "hosting": hosting, "state": state})
            })
            .collect();
        json!({
            "scenario": self.scenario,
            "state": state,
            "step": self.last_step.load(Ordering::Acquire),
            "steps_planned": self.steps_planned,
            "time_s": time,
            "end_time_s": self.start_time + self.steps_planned as f64 * self.step_size,
            "step_size_s": self.step_size,
            "wall_s": wall,
            "real_time_factor": if wall > 0.0 { Value::from(simulated / wall) } else { Value::Null },
            "paced_factor": self.pacing,
            "deadline_misses": self.pacing.map(|_| self.deadline_misses.load(Ordering::Acquire)),
            "batches_dropped": self.batches_dropped.load(Ordering::Acquire),
            "components": components,
            "verdicts": verdicts,
            "error": summary.as_ref().and_then(|s| s.get("error").cloned()),
        })
    }

    /// The frames after `after` (a sequence number; `None`: from the oldest kept), and
    /// how many of those were no longer kept.
    pub fn frames_after(&self, after: Option<u64>) -> (Vec<Arc<Frame>>, u64) {
        let ring = lock(&self.ring);
        let first = ring.frames.front().map_or(ring.next_seq, |f| f.seq);
        let wanted = after.map_or(first, |a| a + 1);
        let missed = first.saturating_sub(wanted);
        let frames = ring
            .frames
            .iter()
            .filter(|f| f.seq >= wanted)
            .cloned()
            .collect();
        (frames, missed)
    }
}

/// The master-side end of the feed: see the module's text.
pub struct LiveObserver {
    feed: Arc<Feed>,
    batch_t: Vec<f64>,
    batch_v: Vec<Vec<f64>>,
    last_frame: Option<Instant>,
    since_clock: u64,
    /// The live view's own copy of the run's verdicts, publishing to the feed's board.
    verdicts: VerdictObserver,
}

impl LiveObserver {
    /// The batch as a frame (its sequence number given when it is handed over).
    fn frame(&self) -> Frame {
        let rows = self.batch_t.len();
        let per = rows.div_ceil(BUCKETS).max(1);
        let mut t = Vec::with_capacity(2 * BUCKETS);
        let mut v: Vec<Vec<f64>> = vec![Vec::with_capacity(2 * BUCKETS); self.batch_v.len()];
        for start in (0..rows).step_by(per) {
            let end = (start + per).min(rows);
            if end - start == 1 {
                // A step of its own: one point.
                t.push(self.batch_t[start]);
                for (column, out) in self.batch_v.iter().zip(&mut v) {
                    out.push(column[start]);
                }
                continue;
            }
            t.push(self.batch_t[start]);
            t.push(self.batch_t[end - 1]);
            for (column, out) in self.batch_v.iter().zip(&mut v) {
                let (lo, hi) = extremes(&column[start..end]);
                // The extreme that came first is drawn first, so a peak keeps its side.
                let (a, b) = if lo.0 <= hi.0 {
                    (lo.1, hi.1)
                } else {
                    (hi.1, lo.1)
                };
                out.push(a);
                out.push(b);
            }
        }
        Frame { seq: 0, t, v }
    }

    fn clear(&mut self) {
        self.batch_t.clear();
        for column in &mut self.batch_v {
            column.clear();
        }
    }

    /// Hands the batch over if the ring is free; never waits for it.
    fn hand_over(&mut self) {
        if self.batch_t.is_empty() {
            return;
        }
        let feed = self.feed.clone();
        let mut ring = match feed.ring.try_lock() {
            Ok(ring) => ring,
            Err(TryLockError::Poisoned(p)) => p.into_inner(),
            Err(TryLockError::WouldBlock) => {
                if self.batch_t.len() >= MAX_BATCH_ROWS {
                    feed.batches_dropped.fetch_add(1, Ordering::Relaxed);
                    self.clear();
                }
                return;
            }
        };
        ring.push(self.frame());
        drop(ring);
        self.clear();
    }
}

/// Points `(t, v)` reduced to what a chart of `bucket` seconds per pixel shows: per
/// pixel, each signal's lowest and highest value in the order they came (one point for a
/// pixel of one point). The page asks for its own resolution; the frames keep more.
pub fn per_pixel(t: &[f64], v: &[Vec<f64>], bucket: f64) -> (Vec<f64>, Vec<Vec<f64>>) {
    if bucket.is_nan() || bucket <= 0.0 || t.is_empty() {
        return (t.to_vec(), v.to_vec());
    }
    let mut out_t = Vec::new();
    let mut out_v: Vec<Vec<f64>> = vec![Vec::new(); v.len()];
    let mut start = 0;
    while start < t.len() {
        let pixel = (t[start] / bucket).floor();
        let mut end = start + 1;
        while end < t.len() && (t[end] / bucket).floor() == pixel {
            end += 1;
        }
        if end - start == 1 {
            out_t.push(t[start]);
            for (column, out) in v.iter().zip(&mut out_v) {
                out.push(column[start]);
            }
        } else {
            out_t.push(t[start]);
            out_t.push(t[end - 1]);
            for (column, out) in v.iter().zip(&mut out_v) {
                let (lo, hi) = extremes(&column[start..end]);
                let (a, b) = if lo.0 <= hi.0 {
                    (lo.1, hi.1)
                } else {
                    (hi.1, lo.1)
                };
                out.push(a);
                out.push(b);
            }
        }
        start = end;
    }
    (out_t, out_v)
}

/// `(index, value)` of the lowest and the highest of `values` (NaN never wins).
fn extremes(values: &[f64]) -> ((usize, f64), (usize, f64)) {
    let mut lo = (0, values[0]);
    let mut hi = (0, values[0]);
    for (i, &x) in values.iter().enumerate().skip(1) {
        if x < lo.1 || lo.1.is_nan() {
            lo = (i, x);
        }
        if x > hi.1 || hi.1.is_nan() {
            hi = (i, x);
        }
    }
    (lo, hi)
}

impl StepObserver for LiveObserver {
    fn observe(&mut self, step: u64, time: f64, outputs: &[Vec<f64>]) -> Result<(), ObserverError> {
        let feed = &self.feed;
        let started = *feed.started.get_or_init(Instant::now);
        self.batch_t.push(time);
        for (signal, column) in feed.signals.iter().zip(&mut self.batch_v) {
            let value = outputs
                .get(signal.component)
                .and_then(|o| o.get(signal.output))
                .copied()
                .unwrap_or(f64::NAN);
            column.push(value);
        }
        feed.last_step.store(step, Ordering::Relaxed);
        feed.last_time.store(time.to_bits(), Ordering::Relaxed);
        self.verdicts.observe(step, time, outputs)?;
        self.since_clock += 1;
        let first = self.last_frame.is_none();
        if first || self.since_clock >= CLOCK_EVERY || step >= feed.steps_planned {
            self.since_clock = 0;
            let now = Instant::now();
            feed.last_wall_ns.store(
                now.duration_since(started).as_nanos() as u64,
                Ordering::Relaxed,
            );
            let due = self
                .last_frame
                .is_none_or(|last| now.duration_since(last) >= FRAME_INTERVAL);
            if due || step >= feed.steps_planned {
                self.last_frame = Some(now);
                self.hand_over();
            }
        }
        // Released last: a reader that sees the count sees the step's time.
        self.feed.steps_seen.fetch_add(1, Ordering::Release);
        Ok(())
    }

    fn paced(&mut self, _step: u64, misses: u64) {
        self.feed.deadline_misses.store(misses, Ordering::Relaxed);
    }
}

impl Drop for LiveObserver {
    /// What is left of the batch when the run ends: its last steps.
    fn drop(&mut self) {
        if !self.batch_t.is_empty() {
            let frame = self.frame();
            lock(&self.feed.ring).push(frame);
        }
    }
}

pub(crate) fn lock<T>(mutex: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    mutex.lock().unwrap_or_else(|p| p.into_inner())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_pixel_keeps_its_extremes_in_order() {
        let t: Vec<f64> = (0..1000).map(|i| i as f64 * 0.001).collect();
        let x: Vec<f64> = (0..1000).map(|i| ((i * 37) % 101) as f64).collect();
        let (rt, rv) = per_pixel(&t, std::slice::from_ref(&x), 0.1);
        // Ten pixels, two points each.
        assert_eq!(rt.len(), 20, "{rt:?}");
        assert_eq!(rv[0].len(), 20);
        let peak = x.iter().cloned().fold(f64::MIN, f64::max);
        assert!(rv[0].contains(&peak));
        assert!(rt.windows(2).all(|w| w[0] <= w[1]));
        // No reduction asked: as given.
        assert_eq!(per_pixel(&t, std::slice::from_ref(&x), 0.0).0.len(), 1000);
    }
}

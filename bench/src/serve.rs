//! `bench --serve-cost`: what a live view costs the run it watches. The scenario runs
//! unpaced, rounds alternating, without and with a live view (`run --serve`: the feed's
//! observer, the server, and one page's stream of 20 signals read as fast as it comes).
//! The figures: p50 step time both ways; p50 of the live observer's own call on the
//! master's thread, as a share of the p50 step (the target: under 2 %); wall time per
//! step both ways; and what the page got (frames per second, frames missed).

use std::io::{Read, Write};
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use engine::execution::{self, Ending, RunOptions, Watcher};
use hosting::latency::LatencyRecorder;
use master::{ObserverError, StepObserver};
use scenario::Scenario;
use web::control::NoControl;
use web::live::Feed;
use web::{Site, WebServer};

use crate::BenchError;

/// Signals the page's stream carries (the figure), or all the run has if fewer.
const PAGE_SIGNALS: usize = 20;

/// Times each call of the observer it wraps.
struct Timed<O> {
    inner: O,
    calls: Arc<Mutex<LatencyRecorder>>,
}

impl<O: StepObserver> StepObserver for Timed<O> {
    fn observe(&mut self, step: u64, time: f64, outputs: &[Vec<f64>]) -> Result<(), ObserverError> {
        let started = Instant::now();
        let result = self.inner.observe(step, time, outputs);
        let took = started.elapsed();
        // Recorded outside the interval measured.
        self.calls
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .record(took);
        result
    }
}

/// What a page read of a stream: frame events, and the frames the stream said it missed.
#[derive(Default)]
struct PageRead {
    frames: u64,
    missed: u64,
    seconds: f64,
}

/// Reads the live stream of `signals` like a page, until the stream ends or `stop`.
fn read_page(addr: std::net::SocketAddr, signals: usize, stop: Arc<AtomicBool>) -> PageRead {
    let mut read = PageRead::default();
    let Ok(mut stream) = std::net::TcpStream::connect(addr) else {
        return read;
    };
    let _ = stream.set_read_timeout(Some(Duration::from_millis(200)));
    let list: Vec<String> = (0..signals).map(|i| i.to_string()).collect();
    let request = format!(
        "GET /api/live/feed?signals={}&bucket=0.001 HTTP/1.1\r\nHost: {addr}\r\n\r\n",
        list.join(",")
    );
    if stream.write_all(request.as_bytes()).is_err() {
        return read;
    }
    let started = Instant::now();
    let mut text = String::new();
    let mut buffer = vec![0u8; 1 << 16];
    loop {
        match stream.read(&mut buffer) {
            Ok(0) => break,
            Ok(n) => text.push_str(&String::from_utf8_lossy(&buffer[..n])),
            Err(_) if stop.load(Ordering::Acquire) => break,
            Err(_) => continue,
        }
        // Whole events only; the rest waits for the next read.
        while let Some(end) = text.find("\n\n") {
            let event: String = text.drain(..end + 2).collect();
            if event.starts_with("event: frame") {
                read.frames += 1;
                if let Some(m) = event.split("\"missed\":").nth(1) {
                    let digits: String = m.chars().take_while(char::is_ascii_digit).collect();
                    read.missed = digits.parse().unwrap_or(read.missed);
                }
            }
            if event.starts_with("event: end") {
                read.seconds = started.elapsed().as_secs_f64();
                return read;
            }
        }
    }
    read.seconds = started.elapsed().as_secs_f64();
    read
}

struct Round {
    step: LatencyRecorder,
    wall_per_step_us: f64,
    observer: Option<LatencyRecorder>,
    page: Option<PageRead>,
}

fn run_round(scenario: &Scenario, round: usize, live: bool) -> Result<Round, BenchError> {
    let dir = std::env::temp_dir().join(format!(
        "simbench-bench-serve-{}-{round}-{live}-{}",
        std::process::id(),
        crate::process::nonce()
    ));
    let calls = Arc::new(Mutex::new(LatencyRecorder::new()));
    let mut watched = None;
    let watcher = if live {
        let feed = Feed::new(scenario);
        let server = WebServer::start(
            "127.0.0.1:0",
            Site::live(feed.clone(), Arc::new(NoControl), None),
        )
        .map_err(|e| BenchError::Variant {
            name: "live view".into(),
            message: e.to_string(),
        })?;
        let stop = Arc::new(AtomicBool::new(false));
        let (addr, page_stop) = (server.addr(), stop.clone());
        let signals = feed.signals().len().min(PAGE_SIGNALS);
        let page = std::thread::spawn(move || read_page(addr, signals, page_stop));
        // The page is connected before the run starts.
        let connected = Instant::now();
        while !feed_has_stream(addr) && connected.elapsed() < Duration::from_secs(5) {
            std::thread::sleep(Duration::from_millis(10));
        }
        let observer = Timed {
            inner: feed.observer(),
            calls: calls.clone(),
        };
        watched = Some((feed, server, stop, page));
        Some(Watcher::new(Box::new(observer)))
    } else {
        None
    };
    let report = execution::execute(
        scenario,
        &RunOptions {
            out_dir: Some(dir.clone()),
            watcher,
            ..Default::default()
        },
    );
    let _ = std::fs::remove_dir_all(&dir);
    let report = report.map_err(|e| BenchError::Variant {
        name: scenario.name.clone(),
        message: e.to_string(),
    })?;
    let page = watched.map(|(feed, server, stop, page)| {
        feed.finish(serde_json::json!({"status": "completed"}));
        let deadline = Instant::now() + Duration::from_secs(5);
        while !page.is_finished() && Instant::now() < deadline {
            std::thread::sleep(Duration::from_millis(10));
        }
        stop.store(true, Ordering::Release);
        let read = page.join().unwrap_or_default();
        drop(server);
        read
    });
    if report.ending != Ending::Completed {
        return Err(BenchError::Variant {
            name: scenario.name.clone(),
            message: report.summary.error.unwrap_or_default(),
        });
    }
    let steps = report.summary.rows_logged.max(1) as f64;
    let observer = live.then(|| calls.lock().unwrap_or_else(|p| p.into_inner()).clone());
    Ok(Round {
        step: report.step_latency,
        wall_per_step_us: report.summary.wall_time_s / steps * 1e6,
        observer,
        page,
    })
}

/// Whether the server answers (the page's stream is opened right after it starts).
fn feed_has_stream(addr: std::net::SocketAddr) -> bool {
    std::net::TcpStream::connect_timeout(&addr, Duration::from_millis(100)).is_ok()
}

/// Measures and prints the cost of a live view on `config`, `steps` steps a run.
pub fn run(config: &Path, steps: u64, rounds: usize) -> Result<(), BenchError> {
    transport::quiet_iceoryx_logging();
    let first = Scenario::load(config).map_err(BenchError::Config)?;
    let stop_time = first.run.start_time + steps as f64 * first.run.step_size;
    let scenario = Scenario::load_with(config, &[format!("run.stop_time={stop_time}")])
        .map_err(BenchError::Config)?;
    println!(
        "{}: {} steps of {} s a run, unpaced; {rounds} rounds, without and with a live view alternating",
        scenario.name, scenario.run.steps, scenario.run.step_size
    );
    let mut without = (LatencyRecorder::new(), Vec::new());
    let mut with = (LatencyRecorder::new(), Vec::new());
    let mut observer = LatencyRecorder::new();
    let (mut frames, mut missed, mut seconds) = (0, 0, 0.0);
    for round in 0..rounds.max(1) {
        for live in [false, true] {
            let r = run_round(&scenario, round, live)?;
            let side = if live { &mut with } else { &mut without };
            side.0.merge(&r.step);
            side.1.push(r.wall_per_step_us);
            if let Some(o) = &r.observer {
                observer.merge(o);
            }
            if let Some(p) = r.page {
                frames += p.frames;
                missed += p.missed;
                seconds += p.seconds;
            }
        }
    }
    let median = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let (p50_without, p50_with) = (without.0.quantile_us(0.5), with.0.quantile_us(0.5));
    let p50_observer = observer.quantile_us(0.5);
    let (wall_without, wall_with) = (median(&mut without.1), median(&mut with.1));
    println!("{:<44} {:>12} {:>12} {:>8}", "", "without", "with", "ratio");
    println!(
        "{:<44} {p50_without:>12.2} {p50_with:>12.2} {:>8.3}",
        "p50 step time (exchange) [us]",
        p50_with / p50_without
    );
    println!(
        "{:<44} {wall_without:>12.2} {wall_with:>12.2} {:>8.3}",
        "wall time per step, median round [us]",
        wall_with / wall_without
    );
    println!(
        "live observer on the master's thread: p50 {p50_observer:.3} us, p99 {:.3} us a step = {:.2} % of the p50 step (target < 2 %)",
        observer.quantile_us(0.99),
        100.0 * p50_observer / p50_without
    );
    println!(
        "the page's stream ({} signals): {frames} frame events in {seconds:.2} s = {:.1} per second, {missed} frames missed",
        scenario.components.iter().map(|c| c.description.outputs().count()).sum::<usize>().min(PAGE_SIGNALS),
        if seconds > 0.0 { frames as f64 / seconds } else { 0.0 }
    );
    Ok(())
}

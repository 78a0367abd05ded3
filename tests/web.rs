//! The browser view: `orchestrator serve` answers what it may and refuses what it must,
//! and `orchestrator run --serve` shows a running hw4_s1 live in a real headless
//! Chromium, driven over WebDriver (skipped, saying why, where Chromium or chromedriver
//! is missing; CI installs them).

mod common;

use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::path::{Path, PathBuf};
use std::process::{Child, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use common::{config, orchestrator, scratch, wait_until};
use serde_json::{json, Value};

/// The longest anything here waits for one event (a busy machine included).
const BOUND: Duration = Duration::from_secs(90);

/// A child process killed (and reaped) when the test ends, however it ends.
struct Reaped(Child);

impl Drop for Reaped {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

impl Reaped {
    /// Its exit code, waited for within [`BOUND`].
    fn exit_code(&mut self) -> Option<i32> {
        let deadline = Instant::now() + BOUND;
        while Instant::now() < deadline {
            if let Some(status) = self.0.try_wait().expect("wait") {
                return status.code();
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        panic!("the process did not end within {BOUND:?}");
    }
}

/// Starts `orchestrator ARGS` and returns it with the address it printed after `label`
/// (`live view: http://...`); the rest of its output goes to the test's output.
fn start_serving(args: &[&str], label: &str) -> (Reaped, String) {
    let mut child = orchestrator()
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .expect("start the orchestrator");
    let stdout = child.stdout.take().expect("its stdout");
    let child = Reaped(child);
    let (tx, rx) = mpsc::channel();
    let prefix = format!("{label}: ");
    std::thread::spawn(move || {
        for line in BufReader::new(stdout).lines().map_while(Result::ok) {
            println!("orchestrator: {line}");
            if let Some(url) = line.strip_prefix(&prefix) {
                let _ = tx.send(url.to_string());
            }
        }
    });
    let url = rx
        .recv_timeout(BOUND)
        .unwrap_or_else(|_| panic!("no '{label}:' address printed within {BOUND:?}"));
    (child, url)
}

/// `http://127.0.0.1:PORT` of a page's address.
fn origin(url: &str) -> String {
    url.split("/?").next().unwrap().to_string()
}

fn token(url: &str) -> String {
    url.split("token=").nth(1).expect("a token").to_string()
}

struct Reply {
    status: u16,
    body: Vec<u8>,
}

impl Reply {
    fn json(&self) -> Value {
        serde_json::from_slice(&self.body)
            .unwrap_or_else(|e| panic!("not JSON ({e}): {}", String::from_utf8_lossy(&self.body)))
    }
}

/// One HTTP/1.1 request, `Connection: close`, the raw `path` sent as given.
fn http(origin: &str, method: &str, path: &str, headers: &[(&str, &str)], body: &str) -> Reply {
    let host = origin.trim_start_matches("http://");
    let mut stream = TcpStream::connect(host).unwrap_or_else(|e| panic!("connect {host}: {e}"));
    stream.set_read_timeout(Some(BOUND)).unwrap();
    stream.set_write_timeout(Some(BOUND)).unwrap();
    let has_host = headers.iter().any(|(k, _)| k.eq_ignore_ascii_case("host"));
    let mut request = format!("{method} {path} HTTP/1.1\r\nConnection: close\r\n");
    if !has_host {
        request.push_str(&format!("Host: {host}\r\n"));
    }
    for (k, v) in headers {
        request.push_str(&format!("{k}: {v}\r\n"));
    }
    request.push_str(&format!(
        "Content-Type: application/json\r\nContent-Length: {}\r\n\r\n{body}",
        body.len()
    ));
    stream.write_all(request.as_bytes()).unwrap();
    // Read as far as the reply goes (a server may keep the connection open).
    let mut raw = Vec::new();
    let mut buffer = [0u8; 16384];
    let complete = |raw: &[u8]| -> Option<(String, Vec<u8>)> {
        let split = raw.windows(4).position(|w| w == b"\r\n\r\n")?;
        let head = String::from_utf8_lossy(&raw[..split]).to_ascii_lowercase();
        let body = &raw[split + 4..];
        let length = head
            .lines()
            .find_map(|l| l.strip_prefix("content-length:"))
            .and_then(|n| n.trim().parse::<usize>().ok());
        if let Some(length) = length {
            return (body.len() >= length).then(|| (head.clone(), body[..length].to_vec()));
        }
        if head.contains("transfer-encoding: chunked") {
            return body
                .ends_with(b"0\r\n\r\n")
                .then(|| (head.clone(), dechunk(body)));
        }
        None
    };
    let (head, body) = loop {
        if let Some(done) = complete(&raw) {
            break done;
        }
        let n = stream.read(&mut buffer).expect("read the reply");
        if n == 0 {
            let split = raw
                .windows(4)
                .position(|w| w == b"\r\n\r\n")
                .expect("a reply's head");
            let head = String::from_utf8_lossy(&raw[..split]).to_ascii_lowercase();
            break (head, raw[split + 4..].to_vec());
        }
        raw.extend_from_slice(&buffer[..n]);
    };
    let status = head
        .split_whitespace()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .expect("a status");
    Reply { status, body }
}

fn dechunk(mut data: &[u8]) -> Vec<u8> {
    let mut out = Vec::new();
    loop {
        let Some(end) = data.windows(2).position(|w| w == b"\r\n") else {
            return out;
        };
        let size_text = String::from_utf8_lossy(&data[..end]);
        let size = usize::from_str_radix(size_text.split(';').next().unwrap().trim(), 16)
            .expect("a chunk size");
        if size == 0 {
            return out;
        }
        out.extend_from_slice(&data[end + 2..end + 2 + size]);
        data = &data[end + 2 + size + 2..];
    }
}

/// A finished run of hw1 in `runs/hw1/a`.
fn finished_run(runs: &Path) {
    let out = runs.join("hw1/a");
    let status = orchestrator()
        .args(["run", "-q", "--out"])
        .arg(&out)
        .arg(config("hw1_step_50kph"))
        .stdout(Stdio::null())
        .status()
        .expect("run hw1");
    assert!(status.success(), "{status}");
}

#[test]
fn serve_shows_runs_and_refuses_what_it_must() {
    let dir = scratch("web-serve");
    let runs = dir.join("runs");
    finished_run(&runs);
    std::fs::write(dir.join("secret.txt"), "outside").unwrap();
    std::os::unix::fs::symlink(dir.join("secret.txt"), runs.join("hw1/a/escape.txt")).unwrap();
    let runs_arg = runs.to_str().unwrap();
    let (mut server, url) = start_serving(&["serve", runs_arg], "finished runs");
    let at = origin(&url);
    assert!(at.starts_with("http://127.0.0.1:"), "{url}");
    let get = |path: &str| http(&at, "GET", path, &[], "");

    // The page and its files.
    let page = get("/");
    assert_eq!(page.status, 200);
    assert!(String::from_utf8_lossy(&page.body).contains("/static/app.js"));
    for asset in [
        "/static/app.js",
        "/static/uPlot.iife.min.js",
        "/static/uPlot.min.css",
    ] {
        let reply = get(asset);
        assert_eq!(reply.status, 200, "{asset}");
        assert!(
            reply.body.len() > 500,
            "{asset}: {} bytes",
            reply.body.len()
        );
    }

    // The runs, a run's summary, a file of it, its log reduced.
    let list = get("/api/runs").json();
    let listed: Vec<&str> = list["runs"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["path"].as_str().unwrap())
        .collect();
    assert_eq!(listed, ["hw1/a"], "{list}");
    let run = get("/api/run?path=hw1%2Fa").json();
    assert_eq!(run["summary"]["scenario"], "hw1_step_50kph", "{run}");
    assert_eq!(run["summary"]["status"], "completed", "{run}");
    let columns = run["columns"].as_array().unwrap();
    assert!(columns.len() > 2, "{run}");
    let summary = get("/files/hw1/a/summary.json");
    assert_eq!(summary.status, 200);
    assert_eq!(
        summary.json()["scenario"],
        "hw1_step_50kph",
        "the file as written"
    );
    let column = columns[1].as_str().unwrap();
    let log = get(&format!(
        "/api/run/log?path=hw1/a&points=50&columns={}",
        column
            .replace(' ', "%20")
            .replace('[', "%5B")
            .replace(']', "%5D")
    ))
    .json();
    let t = log["t"].as_array().unwrap();
    assert!(!t.is_empty() && t.len() <= 50, "{} points", t.len());
    assert_eq!(log["v"][0].as_array().unwrap().len(), t.len());

    // Nothing outside the folder, however asked.
    for (path, status) in [
        ("/files/../secret.txt", 400),
        ("/files/hw1/../../secret.txt", 400),
        ("/files/%2e%2e/secret.txt", 400),
        ("/files/hw1/a/escape.txt", 403),
        ("/api/run?path=..", 400),
        ("/api/run?path=%2Fetc", 400),
        ("/files/hw1/a/nothing.png", 404),
        ("/api/run/log?path=hw1/a&columns=nope", 404),
        ("/api/run?nopath", 400),
        ("/api/live/status", 404),
        ("/no/such/page", 404),
    ] {
        let reply = get(path);
        assert_eq!(
            reply.status,
            status,
            "{path}: {}",
            String::from_utf8_lossy(&reply.body)
        );
        assert!(reply.json()["error"].is_string(), "{path}: a message");
        assert!(
            !String::from_utf8_lossy(&reply.body).contains("outside\""),
            "{path}"
        );
    }
    // A page of another site that points its name here is refused.
    let rebound = http(&at, "GET", "/api/runs", &[("Host", "evil.example:80")], "");
    assert_eq!(rebound.status, 403);

    // Changing anything needs the token; with it, there is no run to change here.
    let stop = r#"{"command": "stop"}"#;
    assert_eq!(http(&at, "POST", "/api/control", &[], stop).status, 401);
    let wrong = http(
        &at,
        "POST",
        "/api/control",
        &[("X-Bench-Token", "0123")],
        stop,
    );
    assert_eq!(wrong.status, 401);
    let token = token(&url);
    let with = http(
        &at,
        "POST",
        "/api/control",
        &[("X-Bench-Token", &token)],
        stop,
    );
    assert_eq!(with.status, 409, "{}", String::from_utf8_lossy(&with.body));
    let bad = http(
        &at,
        "POST",
        "/api/control",
        &[("X-Bench-Token", &token)],
        "{",
    );
    assert_eq!(bad.status, 400);
    assert_eq!(http(&at, "DELETE", "/api/runs", &[], "").status, 405);

    // It is still up after all of that, and ends on Ctrl-C.
    assert_eq!(get("/api/info").status, 200);
    common::send_signal(server.0.id(), "INT");
    assert_eq!(server.exit_code(), Some(0));
}

/// What the browser test needs, or why it is skipped.
fn browser() -> Result<(PathBuf, PathBuf), String> {
    let find = |names: &[&str]| {
        names.iter().find_map(|n| {
            std::env::var_os("PATH")?
                .to_str()?
                .split(':')
                .map(|d| Path::new(d).join(n))
                .find(|p| p.is_file())
        })
    };
    let chromium = find(&["chromium", "chromium-browser"])
        .ok_or("no chromium on PATH (apt-get install chromium chromium-driver)")?;
    let driver = find(&["chromedriver"])
        .ok_or("no chromedriver on PATH (apt-get install chromium-driver)")?;
    Ok((chromium, driver))
}

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

/// A WebDriver session of headless Chromium.
struct Browser {
    origin: String,
    session: String,
    _driver: Reaped,
}

impl Browser {
    fn start(chromium: &Path, driver: &Path, profile: &Path) -> Browser {
        let port = free_port();
        let child = std::process::Command::new(driver)
            .arg(format!("--port={port}"))
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("start chromedriver");
        let driver_process = Reaped(child);
        let origin = format!("http://127.0.0.1:{port}");
        let up = wait_until(BOUND, || {
            TcpStream::connect(("127.0.0.1", port)).is_ok()
                && http(&origin, "GET", "/status", &[], "").json()["value"]["ready"] == true
        });
        assert!(up, "chromedriver did not get ready within {BOUND:?}");
        let args = [
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--window-size=1400,1100",
            &format!("--user-data-dir={}", profile.display()),
        ];
        let capabilities = json!({"capabilities": {"alwaysMatch": {
            "browserName": "chrome",
            "goog:chromeOptions": {"binary": chromium, "args": args},
        }}});
        let reply = http(&origin, "POST", "/session", &[], &capabilities.to_string());
        let value = reply.json();
        let session = value["value"]["sessionId"]
            .as_str()
            .unwrap_or_else(|| panic!("no session: {value}"))
            .to_string();
        Browser {
            origin,
            session,
            _driver: driver_process,
        }
    }

    fn call(&self, method: &str, path: &str, body: Value) -> Value {
        let path = format!("/session/{}{path}", self.session);
        let body = if body.is_null() {
            String::new()
        } else {
            body.to_string()
        };
        let reply = http(&self.origin, method, &path, &[], &body);
        let value = reply.json();
        assert_eq!(reply.status, 200, "{method} {path}: {value}");
        value["value"].clone()
    }

    fn open(&self, url: &str) {
        self.call("POST", "/url", json!({ "url": url }));
    }

    /// The value of a script's `return`.
    fn eval(&self, script: &str) -> Value {
        self.call(
            "POST",
            "/execute/sync",
            json!({"script": script, "args": []}),
        )
    }

    fn click(&self, css: &str) {
        let element = self.call(
            "POST",
            "/element",
            json!({"using": "css selector", "value": css}),
        );
        let id = element
            .as_object()
            .and_then(|o| o.values().next())
            .and_then(Value::as_str)
            .expect("an element id")
            .to_string();
        self.call("POST", &format!("/element/{id}/click"), json!({}));
    }

    fn screenshot(&self, path: &Path) {
        let data = self.call("GET", "/screenshot", Value::Null);
        let png = base64(data.as_str().expect("base64 text"));
        assert!(png.starts_with(b"\x89PNG"), "a PNG");
        std::fs::write(path, png).expect("write the screenshot");
    }
}

impl Drop for Browser {
    fn drop(&mut self) {
        let path = format!("/session/{}", self.session);
        let _ = std::panic::catch_unwind(|| http(&self.origin, "DELETE", &path, &[], ""));
    }
}

fn base64(text: &str) -> Vec<u8> {
    let value = |c: u8| match c {
        b'A'..=b'Z' => c - b'A',
        b'a'..=b'z' => c - b'a' + 26,
        b'0'..=b'9' => c - b'0' + 52,
        b'+' => 62,
        b'/' => 63,
        _ => panic!("not base64: {c}"),
    };
    let digits: Vec<u8> = text
        .bytes()
        .filter(|c| !c.is_ascii_whitespace() && *c != b'=')
        .map(value)
        .collect();
    let mut out = Vec::with_capacity(digits.len() * 3 / 4);
    for chunk in digits.chunks(4) {
        let n = chunk
            .iter()
            .enumerate()
            .fold(0u32, |acc, (i, &d)| acc | (d as u32) << (18 - 6 * i));
        let bytes = [(n >> 16) as u8, (n >> 8) as u8, n as u8];
        out.extend_from_slice(&bytes[..chunk.len() - 1]);
    }
    out
}

/// The simulated time the page shows.
fn shown_time(browser: &Browser) -> f64 {
    browser
        .eval("return document.getElementById('sim-time').textContent;")
        .as_str()
        .and_then(|t| t.parse().ok())
        .unwrap_or(-1.0)
}

#[test]
fn a_running_run_is_seen_live_in_a_browser() {
    let (chromium, driver) = match browser() {
        Ok(found) => found,
        Err(why) => {
            println!("skipped: {why}");
            return;
        }
    };
    let dir = scratch("web-live");
    let out = dir.join("run");
    // Paced at real time and made long (a minute): the page sees it going, and stops it
    // long before its end however slow the machine.
    let hw4 = config("hw4_s1");
    let args = [
        "run",
        hw4.to_str().unwrap(),
        "--realtime",
        "--set",
        "run.stop_time=60",
        "--serve",
        "--out",
        out.to_str().unwrap(),
    ];
    let (mut run, url) = start_serving(&args, "live view");
    let browser = Browser::start(&chromium, &driver, &dir.join("profile"));
    browser.open(&url);

    // The simulated time the page shows goes up.
    let mut first = -1.0;
    assert!(
        wait_until(BOUND, || {
            first = shown_time(&browser);
            first > 0.0
        }),
        "the page never showed a simulated time"
    );
    let mut later = first;
    assert!(
        wait_until(BOUND, || {
            later = shown_time(&browser);
            later > first
        }),
        "the simulated time stayed at {first} s"
    );
    // The charts are drawn: the first series' colour on the first panel's canvas.
    let drawn = "const c = document.querySelector('.panel canvas');
        if (!c) return 0;
        const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
        let n = 0;
        for (let i = 0; i < d.length; i += 4)
            if (Math.abs(d[i] - 30) < 40 && Math.abs(d[i+1] - 136) < 40 && Math.abs(d[i+2] - 229) < 40 && d[i+3] > 100) n++;
        return n;";
    let mut pixels = 0;
    assert!(
        wait_until(BOUND, || {
            pixels = browser.eval(drawn).as_u64().unwrap_or(0);
            pixels > 50
        }),
        "the first chart shows no line ({pixels} pixels of its colour)"
    );
    let panels = browser.eval("return document.querySelectorAll('.panel canvas').length;");
    assert!(panels.as_u64().unwrap_or(0) >= 2, "{panels} panels");
    // The page's own redraw rate, over a few seconds of its clock: printed (a loaded
    // machine's browser draws what it can), but it must draw.
    let count = "return [live.redraws, live.plotDraws, performance.now(), live.panels.length, live.frameEvents];";
    let before = browser.eval(count);
    std::thread::sleep(Duration::from_secs(3));
    let after = browser.eval(count);
    let delta = |i: usize| after[i].as_f64().unwrap() - before[i].as_f64().unwrap();
    let seconds = delta(2) / 1000.0;
    let fps = delta(0) / seconds;
    let canvases = delta(1) / seconds / after[3].as_f64().unwrap().max(1.0);
    // It redraws once per frame event at most: as often as data comes, if it keeps up.
    let events = delta(4) / seconds;
    println!(
        "the page redrew its charts {fps:.1} times a second for {events:.1} frame events a second ({canvases:.1} draws a second per panel, over {seconds:.1} s; load {})",
        std::fs::read_to_string("/proc/loadavg").unwrap_or_default().trim()
    );
    assert!(
        delta(0) > 0.0 && delta(1) > 0.0,
        "the page drew nothing in {seconds} s"
    );
    // Every control is there: the run's control handle carries them out.
    let disabled = browser
        .eval("return [...document.querySelectorAll('button[data-command]')].filter(b => b.disabled).map(b => b.dataset.command).join(',');");
    assert_eq!(disabled, "", "controls shown disabled");
    let shot = dir.join("live-view.png");
    browser.screenshot(&shot);
    println!("screenshot: {}", shot.display());

    // Pause: the run waits at a step boundary, the page says so, and neither the time it
    // shows nor the log moves while the page keeps polling.
    browser.click("button[data-command=pause]");
    let state = || {
        browser
            .eval("return document.getElementById('state').textContent;")
            .as_str()
            .unwrap_or_default()
            .to_string()
    };
    assert!(
        wait_until(BOUND, || state() == "paused"),
        "the page never said paused (it says {})",
        state()
    );
    let log = out.join("log.csv");
    let rows = || std::fs::read_to_string(&log).map_or(0, |t| t.lines().count());
    let paused_at = shown_time(&browser);
    let rows_paused = rows();
    for _ in 0..20 {
        std::thread::sleep(Duration::from_millis(50));
        assert_eq!(
            shown_time(&browser),
            paused_at,
            "the time moved while paused"
        );
    }
    assert_eq!(rows(), rows_paused, "the log grew while paused");

    // Override road.mu from the page, then resume: the override is recorded with the
    // step it applies from, and the log shows the held value from that step on.
    browser.eval(
        "document.getElementById('override-signal').value = 'road.mu';
         document.getElementById('override-value').value = '0.4'; return 0;",
    );
    browser.click("button[data-command=set_override]");
    browser.click("button[data-command=resume]");
    // The page's status lists the override once the run applied it, with its step.
    let at = origin(&url);
    let mut applied = Value::Null;
    assert!(
        wait_until(BOUND, || {
            applied = http(&at, "GET", "/api/live/status", &[], "").json()["overrides"][0].clone();
            applied.is_object()
        }),
        "the run never applied the override"
    );
    assert_eq!(applied["signal"], "road.mu", "{applied}");
    assert_eq!(applied["who"], "web", "{applied}");
    let step = applied["step"].as_u64().expect("the override's step") as usize;
    assert!(
        step + 1 >= rows_paused,
        "the override applies from the step after the pause ({applied}, {rows_paused} rows then)"
    );
    // Rows: the header, then step 0, 1, … — the row of step k is line k + 1.
    assert!(
        wait_until(BOUND, || rows() > step + 20),
        "the run did not go on after resume"
    );
    // beta_small (|beta| <= 10 deg from 5 s on) fails for good soon after 5 s: the page
    // says so while the run goes on.
    let beta = "const r = document.querySelector('#verdicts tr[data-verdict=beta_small]');
        return r ? [r.dataset.state, r.cells[1].textContent, document.getElementById('state').textContent] : null;";
    let mut seen = Value::Null;
    assert!(
        wait_until(BOUND, || {
            seen = browser.eval(beta);
            seen[0] == "fail"
        }),
        "the page never showed beta_small failed ({seen})"
    );
    // Before the run's end (the page's status may be a moment behind the resume).
    assert!(seen[2] == "running" || seen[2] == "paused", "{seen}");
    assert!(seen[1].as_str().unwrap().starts_with("fail (at "), "{seen}");
    let shot = dir.join("live-view-override.png");
    browser.screenshot(&shot);
    println!("screenshot: {}", shot.display());

    // Stop from the page: the run ends at a step boundary, stopped by the web.
    browser.click("button[data-command=stop]");
    assert_eq!(run.exit_code(), Some(130));
    let summary: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["status"], "stopped", "{summary}");
    assert!(
        summary["error"]
            .as_str()
            .unwrap_or_default()
            .contains("stopped by web"),
        "{summary}"
    );
    let stopped_at = summary["simulated_time_s"].as_f64().unwrap();
    // The run's records: overrides.csv has the page's override at its step, and the log
    // holds road.mu at 0.4 from that step on, not before.
    let records = std::fs::read_to_string(out.join("overrides.csv")).expect("overrides.csv");
    let record = format!("{step},");
    let line = records
        .lines()
        .find(|l| l.starts_with(&record))
        .unwrap_or_else(|| panic!("no override at step {step}: {records}"));
    let fields: Vec<&str> = line.split(',').collect();
    assert_eq!(
        (fields[2], fields[3].parse::<f64>().ok(), fields[4]),
        ("road.mu", Some(0.4), "web"),
        "{line}"
    );
    let text = std::fs::read_to_string(out.join("log.csv")).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let mu = header
        .iter()
        .position(|h| h.starts_with("road.mu"))
        .expect("road.mu is logged");
    let value = |k: usize| -> f64 {
        let row = text.lines().nth(k + 1).expect("the row of the step");
        row.split(',').nth(mu).unwrap().parse().unwrap()
    };
    assert_ne!(value(step - 1), 0.4, "held before its step");
    for k in step..step + 20 {
        assert_eq!(value(k), 0.4, "road.mu at step {k}");
    }
    assert!(
        stopped_at >= later && stopped_at < 60.0,
        "stopped at {stopped_at} s, the page saw {later} s"
    );
}

/// The live view's event stream as it comes: its `status` events.
struct Events {
    lines: std::io::Lines<BufReader<TcpStream>>,
    /// The last status read.
    last: Value,
}

impl Events {
    fn open(origin: &str) -> Events {
        let host = origin.trim_start_matches("http://");
        let mut stream = TcpStream::connect(host).unwrap_or_else(|e| panic!("connect {host}: {e}"));
        stream.set_read_timeout(Some(BOUND)).unwrap();
        write!(
            stream,
            "GET /api/live/feed?signals=0 HTTP/1.1\r\nHost: {host}\r\nConnection: close\r\n\r\n"
        )
        .unwrap();
        let mut lines = BufReader::new(stream).lines();
        let status = lines.next().expect("a reply").expect("read the reply");
        assert!(status.contains(" 200 "), "{status}");
        for line in lines.by_ref() {
            if line.expect("read the head").is_empty() {
                break;
            }
        }
        Events {
            lines,
            last: Value::Null,
        }
    }

    /// The next status event; `None` once the stream says `end` (or closes).
    fn next_status(&mut self) -> Option<Value> {
        let mut event = String::new();
        for line in self.lines.by_ref() {
            let line = line.expect("read the stream");
            if let Some(name) = line.strip_prefix("event: ") {
                event = name.to_string();
                if event == "end" {
                    return None;
                }
            } else if let Some(data) = line.strip_prefix("data: ") {
                if event == "status" {
                    self.last = serde_json::from_str(data).expect("a status as JSON");
                    return Some(self.last.clone());
                }
            }
        }
        None
    }

    /// The first status of which `holds` holds, within [`BOUND`].
    fn until(&mut self, what: &str, holds: impl Fn(&Value) -> bool) -> Value {
        let deadline = Instant::now() + BOUND;
        while Instant::now() < deadline {
            match self.next_status() {
                Some(s) if holds(&s) => return s,
                Some(_) => {}
                None => panic!("the stream ended before {what}; last status {}", self.last),
            }
        }
        panic!("not within {BOUND:?}: {what}; last status {}", self.last);
    }

    /// Reads to the stream's end; the last status.
    fn read_to_the_end(&mut self) -> Value {
        let deadline = Instant::now() + BOUND;
        while self.next_status().is_some() {
            assert!(Instant::now() < deadline, "the stream did not end");
        }
        self.last.clone()
    }
}

fn verdict<'a>(status: &'a Value, name: &str) -> &'a Value {
    status["verdicts"]
        .as_array()
        .and_then(|list| list.iter().find(|v| v["name"] == name))
        .unwrap_or_else(|| panic!("no verdict {name} in {status}"))
}

fn command(at: &str, token: &str, body: Value) {
    let reply = http(
        at,
        "POST",
        "/api/control",
        &[("X-Bench-Token", token)],
        &body.to_string(),
    );
    assert_eq!(
        reply.status,
        200,
        "{body}: {}",
        String::from_utf8_lossy(&reply.body)
    );
}

/// On the live view's event stream (no browser): hw4_s1's `beta_small` (|beta| <= 10
/// deg from 5 s on, failing by design) shows `fail` while the run still goes, the
/// verdicts that pass stay pending; then a pause of a few seconds of the paced run adds
/// no deadline miss of its size, and the stream's count of misses is the summary's.
#[test]
fn a_verdict_fails_live_and_a_pause_misses_no_deadline() {
    let dir = scratch("web-verdicts-pause");
    let out = dir.join("run");
    let hw4 = config("hw4_s1");
    // Paced at real time, a minute long (stopped long before), and `skip`: a late step
    // re-bases the schedule, so that a loaded machine's lateness does not pile up and
    // the worst miss is one step's, or what a pause would add were it counted.
    let args = [
        "run",
        hw4.to_str().unwrap(),
        "--realtime",
        "--set",
        "run.stop_time=60",
        "--set",
        "run.overrun=\"skip\"",
        "--serve",
        "--out",
        out.to_str().unwrap(),
    ];
    let (mut run, url) = start_serving(&args, "live view");
    let (at, token) = (origin(&url), token(&url));
    let mut events = Events::open(&at);

    let failed = events.until("beta_small failed", |s| {
        verdict(s, "beta_small")["state"] == "fail"
    });
    let beta = verdict(&failed, "beta_small");
    assert_eq!(failed["state"], "running", "{failed}");
    assert_eq!(beta["final"], false, "{beta}");
    assert_eq!(beta["expect"], "fail", "{beta}");
    let known_at = beta["known_at_s"].as_f64().expect("when it was known");
    assert!((5.0..60.0).contains(&known_at), "{beta}");
    assert!(failed["time_s"].as_f64().unwrap() < 60.0, "{failed}");
    assert!(
        beta["message"].as_str().unwrap().contains("above 10 deg"),
        "{beta}"
    );
    // These pass at the end: nothing before it can say so.
    for name in ["in_boundary_layer", "tracks_gamma_des", "yaw_moment_limit"] {
        assert_eq!(verdict(&failed, name)["state"], "pending", "{failed}");
    }
    println!(
        "beta_small failed at {known_at} s, seen at {} s",
        failed["time_s"]
    );

    command(&at, &token, json!({"command": "pause"}));
    let paused = events.until("paused", |s| s["state"] == "paused");
    let paused_time = paused["time_s"].as_f64().unwrap();
    let pause_began = Instant::now();
    std::thread::sleep(Duration::from_secs(3));
    command(&at, &token, json!({"command": "resume"}));
    let pause = pause_began.elapsed();
    let resumed = events.until("a simulated second after the pause", |s| {
        s["time_s"].as_f64().unwrap() >= paused_time + 1.0
    });
    // An override from the page is in overrides.csv as soon as the run applied it, not
    // only at the end (a killed run keeps it).
    command(
        &at,
        &token,
        json!({"command": "set_override", "signal": "road.mu", "value": 0.3}),
    );
    let applied = events.until("the override applied", |s| s["overrides"][0].is_object());
    let step = applied["overrides"][0]["step"].as_u64().unwrap();
    let records = std::fs::read_to_string(out.join("overrides.csv")).expect("overrides.csv");
    assert!(
        records.starts_with("step,time,signal,value,who\n")
            && records
                .lines()
                .any(|l| l.starts_with(&format!("{step},")) && l.ends_with(",road.mu,0.3,web")),
        "while the run goes: {records}"
    );
    command(&at, &token, json!({"command": "stop"}));
    assert_eq!(run.exit_code(), Some(130));
    let last = events.read_to_the_end();
    assert_eq!(
        std::fs::read_to_string(out.join("overrides.csv")).unwrap(),
        records,
        "the end writes what the run wrote as it went"
    );

    let summary: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let realtime = &summary["realtime"];
    let worst_us = realtime["worst_miss_us"].as_f64().unwrap();
    println!(
        "deadline misses: {} at the pause, {} a second after it, {} at the end; worst {worst_us:.0} us; paused {pause:?}",
        paused["deadline_misses"], resumed["deadline_misses"], realtime["deadline_misses"]
    );
    // Counted, the pause would make the first step after it late by all of it.
    assert!(
        worst_us < pause.as_secs_f64() * 1e6 / 2.0,
        "a step late by {worst_us:.0} us after a pause of {pause:?}: {realtime}"
    );
    assert_eq!(
        last["deadline_misses"], realtime["deadline_misses"],
        "{last}"
    );
    assert_eq!(last["state"], "stopped", "{last}");
    // At the end, the summary's results: stopped before its window's end (the run's),
    // beta_small had failed for good, and the summary says so as the stream did.
    let verdicts = summary["verdicts"].as_array().unwrap();
    let in_summary = verdicts.iter().find(|v| v["name"] == "beta_small").unwrap();
    let beta = verdict(&last, "beta_small");
    assert_eq!(beta["state"], in_summary["status"], "{beta} {in_summary}");
    assert_eq!(beta["final"], true, "{beta}");
    assert_eq!(in_summary["status"], "fail", "{in_summary}");
    assert_eq!(
        (&beta["state"], beta["known_at_s"].as_f64()),
        (&json!("fail"), Some(known_at)),
        "{beta}"
    );
}

/// Over the page's API (no browser needed): a served hw4_s1 takes an override of a
/// tunable parameter (`controller.K`) from the web, applies it at a step boundary and
/// records it with `who = web`; a parameter that is not tunable is refused with the
/// tunable ones named, and the run goes on.
#[test]
fn the_page_overrides_a_tunable_parameter() {
    let dir = scratch("web-tunable");
    let out = dir.join("run");
    let hw4 = config("hw4_s1");
    let args = [
        "run",
        hw4.to_str().unwrap(),
        "--realtime",
        "--set",
        "run.stop_time=60",
        "--serve",
        "--out",
        out.to_str().unwrap(),
    ];
    let (mut run, url) = start_serving(&args, "live view");
    let (at, token) = (origin(&url), token(&url));
    let control = |body: Value| {
        http(
            &at,
            "POST",
            "/api/control",
            &[("X-Bench-Token", token.as_str())],
            &body.to_string(),
        )
    };
    // Overrides are checked against the components: once the run steps.
    assert!(
        wait_until(BOUND, || {
            http(&at, "GET", "/api/live/status", &[], "").json()["state"] == "running"
        }),
        "the run never started stepping"
    );
    // The page's override picker offers the tunable parameters beside the signals, with
    // units, and not a parameter that is not tunable.
    let signals = http(&at, "GET", "/api/live/signals", &[], "").json();
    let offered = signals["overridable"].as_array().expect("overridable");
    let find = |name: &str| offered.iter().find(|o| o["name"] == name).cloned();
    let k = find("controller.K").unwrap_or_else(|| panic!("controller.K not offered: {signals}"));
    assert_eq!(
        (&k["what"], &k["unit"]),
        (&json!("tunable parameter"), &json!("rad/s^2")),
        "{k}"
    );
    assert!(
        find("controller.v_x").is_none(),
        "a fixed parameter offered"
    );
    assert!(
        find("road.mu").is_some_and(|o| o["what"] == "output"),
        "{signals}"
    );
    assert!(
        find("plant.delta_f").is_some_and(|o| o["what"] == "input"),
        "{signals}"
    );
    let refused =
        control(json!({"command": "set_override", "signal": "controller.v_x", "value": 20.0}));
    assert!(
        (400..500).contains(&refused.status),
        "status {}",
        refused.status
    );
    let why = String::from_utf8_lossy(&refused.body).into_owned();
    assert!(
        why.contains("the tunable parameters of component 'controller' are K, Phi, rho, M_z_max"),
        "{why}"
    );
    let set = control(json!({"command": "set_override", "signal": "controller.K", "value": 20.0}));
    assert_eq!(set.status, 200, "{}", String::from_utf8_lossy(&set.body));
    let mut applied = Value::Null;
    assert!(
        wait_until(BOUND, || {
            applied = http(&at, "GET", "/api/live/status", &[], "").json()["overrides"][0].clone();
            applied.is_object()
        }),
        "the run never applied the override"
    );
    assert_eq!(
        (&applied["signal"], &applied["value"], &applied["who"]),
        (&json!("controller.K"), &json!(20.0), &json!("web")),
        "{applied}"
    );
    let step = applied["step"].as_u64().expect("its step");
    assert!(
        wait_until(BOUND, || {
            http(&at, "GET", "/api/live/status", &[], "").json()["step"]
                .as_u64()
                .is_some_and(|k| k > step + 200)
        }),
        "the run did not go on"
    );
    let stop = control(json!({"command": "stop"}));
    assert_eq!(stop.status, 200);
    assert_eq!(run.exit_code(), Some(130));
    let records = std::fs::read_to_string(out.join("overrides.csv")).expect("overrides.csv");
    let lines: Vec<&str> = records.lines().collect();
    assert_eq!(lines.len(), 2, "{records}");
    assert!(
        lines[1].starts_with(&format!("{step},")) && lines[1].ends_with(",controller.K,20.0,web"),
        "{records}"
    );
}

//! The HTTP side: routes, the token, the event stream.
//!
//! `tiny_http` (synchronous, no runtime): a handful of worker threads take requests in
//! turn, and each event stream gets a thread of its own. The live feed is Server-Sent
//! Events, not a WebSocket: it only flows from the run to the page, `EventSource`
//! reconnects by itself, and it needs no framing code on either side; commands are
//! plain POSTs.

use std::io::{Read, Write};
use std::net::SocketAddr;
use std::panic::AssertUnwindSafe;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use serde_json::{json, Value};
use tiny_http::{Header, Method, Request, Response};

use crate::control::{Command, ControlError, RunControl, COMMANDS};
use crate::live::Feed;
use crate::runs::RunsFolder;
use crate::{Reject, WebError};

/// Threads answering requests (an event stream takes one of its own).
const WORKERS: usize = 4;
/// Event streams open at once, at most.
const MAX_STREAMS: usize = 8;
/// Signals one stream carries, at most.
const MAX_STREAM_SIGNALS: usize = 64;
/// Events per second a stream sends, at most.
const STREAM_RATE: u64 = 30;
const STATUS_EVERY: Duration = Duration::from_millis(250);
/// A command's body, at most.
const MAX_BODY: u64 = 64 * 1024;
/// The header or query parameter that carries the token.
pub const TOKEN_HEADER: &str = "X-Bench-Token";

const INDEX_HTML: &str = include_str!("../assets/index.html");
const APP_JS: &str = include_str!("../assets/app.js");
const APP_CSS: &str = include_str!("../assets/app.css");
const UPLOT_JS: &str = include_str!("../assets/uPlot.iife.min.js");
const UPLOT_CSS: &str = include_str!("../assets/uPlot.min.css");
const UPLOT_LICENSE: &str = include_str!("../assets/uPlot.LICENSE");

/// What a server shows: a live run (with its runs folder, if there is one), or a runs
/// folder alone.
pub struct Site {
    live: Option<(Arc<Feed>, Arc<dyn RunControl>)>,
    runs: Option<RunsFolder>,
}

impl Site {
    /// A running run, fed by `feed`, changed through `control`; `runs` is the folder of
    /// finished runs to browse beside it, if any.
    pub fn live(feed: Arc<Feed>, control: Arc<dyn RunControl>, runs: Option<RunsFolder>) -> Site {
        Site {
            live: Some((feed, control)),
            runs,
        }
    }

    /// The finished runs of `runs`.
    pub fn runs(runs: RunsFolder) -> Site {
        Site {
            live: None,
            runs: Some(runs),
        }
    }
}

struct Shared {
    site: Site,
    token: String,
    /// Whether the server listens on loopback only: then a request must name a
    /// loopback host (a page of another site that made its name point here cannot).
    loopback: bool,
    streams: AtomicUsize,
    stopping: AtomicBool,
}

/// A server running on its own threads; stopped when dropped.
pub struct WebServer {
    url: String,
    addr: SocketAddr,
    token: String,
    server: Arc<tiny_http::Server>,
    shared: Arc<Shared>,
    workers: Vec<JoinHandle<()>>,
}

impl WebServer {
    /// Listens on `addr` (`127.0.0.1:0`: loopback, a free port) and serves `site`.
    pub fn start(addr: &str, site: Site) -> Result<WebServer, WebError> {
        let addr = if addr.contains(':') {
            addr.to_string()
        } else {
            format!("{addr}:0")
        };
        let server = tiny_http::Server::http(&addr).map_err(|e| WebError::Bind {
            addr: addr.clone(),
            reason: e.to_string(),
        })?;
        let bound = server.server_addr().to_ip().ok_or_else(|| WebError::Bind {
            addr: addr.clone(),
            reason: "not an IP address".into(),
        })?;
        let token = token().map_err(WebError::Token)?;
        let shown = match bound {
            SocketAddr::V6(a) => format!("[{}]:{}", a.ip(), a.port()),
            SocketAddr::V4(a) => a.to_string(),
        };
        let url = format!("http://{shown}/?token={token}");
        let shared = Arc::new(Shared {
            site,
            token: token.clone(),
            loopback: bound.ip().is_loopback(),
            streams: AtomicUsize::new(0),
            stopping: AtomicBool::new(false),
        });
        let server = Arc::new(server);
        let workers = (0..WORKERS)
            .map(|i| {
                let server = server.clone();
                let shared = shared.clone();
                std::thread::Builder::new()
                    .name(format!("web-{i}"))
                    .spawn(move || work(&server, &shared))
                    .expect("a thread for the web server")
            })
            .collect();
        Ok(WebServer {
            url,
            addr: bound,
            token,
            server,
            shared,
            workers,
        })
    }

    /// The page's address with the token, as printed for the user.
    pub fn url(&self) -> &str {
        &self.url
    }

    pub fn addr(&self) -> SocketAddr {
        self.addr
    }

    pub fn token(&self) -> &str {
        &self.token
    }
}

impl Drop for WebServer {
    fn drop(&mut self) {
        self.shared.stopping.store(true, Ordering::Release);
        for _ in &self.workers {
            self.server.unblock();
        }
        for worker in self.workers.drain(..) {
            let _ = worker.join();
        }
    }
}

/// 16 random bytes as hex.
fn token() -> std::io::Result<String> {
    let mut bytes = [0u8; 16];
    std::fs::File::open("/dev/urandom")?.read_exact(&mut bytes)?;
    Ok(bytes.iter().map(|b| format!("{b:02x}")).collect())
}

fn work(server: &tiny_http::Server, shared: &Arc<Shared>) {
    // Stop signals belong to the run's master thread.
    block_stop_signals();
    while !shared.stopping.load(Ordering::Acquire) {
        let request = match server.recv_timeout(Duration::from_millis(200)) {
            Ok(Some(r)) => r,
            Ok(None) => continue,
            Err(_) => break,
        };
        serve(request, shared);
    }
}

fn block_stop_signals() {
    use nix::sys::signal::{SigSet, Signal};
    let mut set = SigSet::empty();
    for s in [Signal::SIGINT, Signal::SIGTERM, Signal::SIGHUP] {
        set.add(s);
    }
    let _ = set.thread_block();
}

/// What a route answers.
enum Reply {
    Json(u16, Value),
    Text(&'static str, Vec<u8>),
    File(&'static str, std::fs::File, bool),
    /// An event stream of these signals, reduced to buckets of so many seconds (0: as
    /// the frames hold them).
    Stream(Vec<usize>, f64),
}

fn serve(mut request: Request, shared: &Arc<Shared>) {
    // A panic answers 500 for this request; the run and the server go on.
    let reply = std::panic::catch_unwind(AssertUnwindSafe(|| route(&mut request, shared)))
        .unwrap_or_else(|_| Err(Reject::server("internal error (a bug): see the terminal")));
    let reply = match reply {
        Ok(r) => r,
        Err(reject) => Reply::Json(reject.status, json!({"error": reject.message})),
    };
    let header = |name: &str, value: &str| {
        Header::from_bytes(name.as_bytes(), value.as_bytes()).expect("a valid header")
    };
    let _ = match reply {
        Reply::Json(status, value) => request.respond(
            Response::from_data(value.to_string().into_bytes())
                .with_status_code(status)
                .with_header(header("Content-Type", "application/json"))
                .with_header(header("Cache-Control", "no-store")),
        ),
        Reply::Text(kind, bytes) => {
            let mut response = Response::from_data(bytes)
                .with_header(header("Content-Type", kind))
                .with_header(header("X-Content-Type-Options", "nosniff"));
            if kind.starts_with("text/html") {
                response = response.with_header(header(
                    "Content-Security-Policy",
                    "default-src 'self'; style-src 'self' 'unsafe-inline'; img-src 'self' data:",
                ));
            }
            request.respond(response)
        }
        Reply::File(kind, file, attachment) => {
            let mut response = Response::from_file(file)
                .with_header(header("Content-Type", kind))
                .with_header(header("X-Content-Type-Options", "nosniff"))
                .with_header(header("Content-Security-Policy", "default-src 'none'"));
            if attachment {
                response = response.with_header(header("Content-Disposition", "attachment"));
            }
            request.respond(response)
        }
        Reply::Stream(signals, bucket) => {
            let mine = shared.clone();
            let writer = request.into_writer();
            let started = std::thread::Builder::new()
                .name("web-stream".into())
                .spawn(move || {
                    block_stop_signals();
                    let _ = std::panic::catch_unwind(AssertUnwindSafe(|| {
                        stream(writer, &mine, &signals, bucket)
                    }));
                    mine.streams.fetch_sub(1, Ordering::AcqRel);
                });
            if started.is_err() {
                shared.streams.fetch_sub(1, Ordering::AcqRel);
            }
            Ok(())
        }
    };
}

/// `(key, value)` pairs of a URL's query, percent-decoded.
fn query(url: &str) -> Vec<(String, String)> {
    let Some((_, q)) = url.split_once('?') else {
        return Vec::new();
    };
    q.split('&')
        .filter(|p| !p.is_empty())
        .map(|p| {
            let (k, v) = p.split_once('=').unwrap_or((p, ""));
            (decode(k), decode(v))
        })
        .collect()
}

fn decode(text: &str) -> String {
    let bytes = text.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        match bytes[i] {
            b'+' => out.push(b' '),
            b'%' if i + 2 < bytes.len() => {
                let hex = std::str::from_utf8(&bytes[i + 1..i + 3]).unwrap_or("");
                match u8::from_str_radix(hex, 16) {
                    Ok(b) => {
                        out.push(b);
                        i += 2;
                    }
                    Err(_) => out.push(b'%'),
                }
            }
            b => out.push(b),
        }
        i += 1;
    }
    String::from_utf8_lossy(&out).into_owned()
}

fn header_value<'a>(request: &'a Request, name: &str) -> Option<&'a str> {
    request
        .headers()
        .iter()
        .find(|h| h.field.as_str().as_str().eq_ignore_ascii_case(name))
        .map(|h| h.value.as_str())
}

/// Whether the request carries the token (header or query), compared in constant time.
fn has_token(request: &Request, params: &[(String, String)], token: &str) -> bool {
    let given = header_value(request, TOKEN_HEADER)
        .map(str::to_string)
        .or_else(|| {
            params
                .iter()
                .find(|(k, _)| k == "token")
                .map(|(_, v)| v.clone())
        });
    given.is_some_and(|g| {
        g.len() == token.len()
            && g.bytes()
                .zip(token.bytes())
                .fold(0u8, |acc, (a, b)| acc | (a ^ b))
                == 0
    })
}

fn loopback_host(host: &str) -> bool {
    let name = match host.strip_prefix('[') {
        Some(rest) => rest.split(']').next().unwrap_or(""),
        None => host.rsplit_once(':').map_or(host, |(h, _)| h),
    };
    name == "localhost"
        || name
            .parse::<std::net::IpAddr>()
            .is_ok_and(|ip| ip.is_loopback())
}

fn param<'a>(params: &'a [(String, String)], key: &str) -> Option<&'a str> {
    params
        .iter()
        .find(|(k, _)| k == key)
        .map(|(_, v)| v.as_str())
}

fn required<'a>(params: &'a [(String, String)], key: &str) -> Result<&'a str, Reject> {
    param(params, key).ok_or_else(|| Reject::bad(format!("missing query parameter \"{key}\"")))
}

fn route(request: &mut Request, shared: &Arc<Shared>) -> Result<Reply, Reject> {
    if shared.loopback {
        match header_value(request, "Host") {
            Some(host) if loopback_host(host) => {}
            _ => {
                return Err(Reject::forbidden(
                    "this server answers requests for a loopback address only (Host header)",
                ))
            }
        }
    }
    let url = request.url().to_string();
    let path = url.split('?').next().unwrap_or("").to_string();
    let params = query(&url);
    let site = &shared.site;
    match (request.method(), path.as_str()) {
        (Method::Get, "/") | (Method::Get, "/index.html") => {
            Ok(Reply::Text("text/html; charset=utf-8", INDEX_HTML.into()))
        }
        (Method::Get, "/static/app.js") => Ok(Reply::Text("text/javascript", APP_JS.into())),
        (Method::Get, "/static/app.css") => Ok(Reply::Text("text/css", APP_CSS.into())),
        (Method::Get, "/static/uPlot.iife.min.js") => {
            Ok(Reply::Text("text/javascript", UPLOT_JS.into()))
        }
        (Method::Get, "/static/uPlot.min.css") => Ok(Reply::Text("text/css", UPLOT_CSS.into())),
        (Method::Get, "/static/uPlot.LICENSE") => Ok(Reply::Text(
            "text/plain; charset=utf-8",
            UPLOT_LICENSE.into(),
        )),
        (Method::Get, "/api/info") => {
            let controls: serde_json::Map<String, Value> = COMMANDS
                .iter()
                .map(|c| {
                    let available = site.live.as_ref().is_some_and(|(_, ctl)| ctl.available(c));
                    (c.to_string(), Value::from(available))
                })
                .collect();
            Ok(Reply::Json(
                200,
                json!({
                    "mode": if site.live.is_some() { "live" } else { "runs" },
                    "runs_folder": site.runs.as_ref().map(|r| r.root().display().to_string()),
                    "controls": controls,
                    "token_header": TOKEN_HEADER,
                }),
            ))
        }
        (Method::Get, "/api/live/signals") => Ok(Reply::Json(200, live(site)?.signals_json())),
        (Method::Get, "/api/live/status") => {
            live(site)?;
            Ok(Reply::Json(200, live_status(site)))
        }
        (Method::Get, "/api/live/feed") => {
            let feed = live(site)?;
            let signals = match param(&params, "signals") {
                None | Some("") => Vec::new(),
                Some(list) => list
                    .split(',')
                    .map(|s| {
                        s.trim()
                            .parse::<usize>()
                            .ok()
                            .filter(|&i| i < feed.signals().len())
                            .ok_or_else(|| Reject::bad(format!("signals: no signal {s:?}")))
                    })
                    .collect::<Result<Vec<_>, _>>()?,
            };
            if signals.len() > MAX_STREAM_SIGNALS {
                return Err(Reject::bad(format!(
                    "signals: {} asked, at most {MAX_STREAM_SIGNALS} per stream",
                    signals.len()
                )));
            }
            let bucket = match param(&params, "bucket") {
                None => 0.0,
                Some(b) => b
                    .parse::<f64>()
                    .ok()
                    .filter(|b| b.is_finite() && *b >= 0.0)
                    .ok_or_else(|| Reject::bad(format!("bucket: {b:?} is not seconds")))?,
            };
            if shared.streams.fetch_add(1, Ordering::AcqRel) >= MAX_STREAMS {
                shared.streams.fetch_sub(1, Ordering::AcqRel);
                return Err(Reject::new(
                    503,
                    format!("{MAX_STREAMS} live streams are open already"),
                ));
            }
            Ok(Reply::Stream(signals, bucket))
        }
        (Method::Post, "/api/control") => {
            if !has_token(request, &params, &shared.token) {
                return Err(Reject::new(
                    401,
                    format!("changing a run needs the token printed at start (header {TOKEN_HEADER} or ?token=)"),
                ));
            }
            let mut body = String::new();
            request
                .as_reader()
                .take(MAX_BODY)
                .read_to_string(&mut body)
                .map_err(|e| Reject::bad(format!("the request's body: {e}")))?;
            let body: Value = serde_json::from_str(&body)
                .map_err(|e| Reject::bad(format!("the request's body is not JSON: {e}")))?;
            let Some((_, control)) = &site.live else {
                return Err(Reject::new(409, ControlError::NoRun.to_string()));
            };
            let command = Command::from_json(&body).map_err(control_reject)?;
            if !control.available(command.name()) {
                return Err(control_reject(ControlError::NotAvailable(command.name())));
            }
            let done = control.command(&command).map_err(control_reject)?;
            Ok(Reply::Json(200, json!({"ok": done})))
        }
        (Method::Get, "/api/runs") => Ok(Reply::Json(200, runs(site)?.list())),
        (Method::Get, "/api/run") => Ok(Reply::Json(
            200,
            runs(site)?.run(required(&params, "path")?)?,
        )),
        (Method::Get, "/api/run/log") => {
            let columns: Vec<String> = required(&params, "columns")?
                .split('\n')
                .filter(|c| !c.is_empty())
                .map(str::to_string)
                .collect();
            let points = param(&params, "points")
                .map(|p| {
                    p.parse::<usize>()
                        .map_err(|_| Reject::bad(format!("points: {p:?} is not a count")))
                })
                .transpose()?
                .unwrap_or(2000);
            Ok(Reply::Json(
                200,
                runs(site)?.log(required(&params, "path")?, &columns, points)?,
            ))
        }
        (Method::Get, p) if p.starts_with("/files/") => {
            let relative = decode(&p["/files/".len()..]);
            let real = runs(site)?.resolve(&relative)?;
            if !real.is_file() {
                return Err(Reject::bad(format!("{relative:?} is not a file")));
            }
            let (kind, attachment) = content_type(&real);
            let file = std::fs::File::open(&real)
                .map_err(|e| Reject::not_found(format!("{relative:?}: {e}")))?;
            Ok(Reply::File(kind, file, attachment))
        }
        (Method::Get, _) | (Method::Head, _) => Err(Reject::not_found(format!("no page {path:?}"))),
        (method, _) => Err(Reject::new(405, format!("{method} {path}: not allowed"))),
    }
}

fn control_reject(e: ControlError) -> Reject {
    let status = match e {
        ControlError::BadRequest(_) => 400,
        ControlError::NotAvailable(_) => 501,
        ControlError::NoRun | ControlError::Refused(_) => 409,
    };
    Reject::new(status, e.to_string())
}

/// The feed's status with what the run's control adds (paused, overrides) laid over it,
/// until the run's summary, which has the last word.
fn live_status(site: &Site) -> Value {
    let Some((feed, control)) = &site.live else {
        return Value::Null;
    };
    let mut status = feed.status_json();
    if !feed.ended() {
        if let (Some(Value::Object(more)), Value::Object(status)) = (control.status(), &mut status)
        {
            for (key, value) in more {
                status.insert(key, value);
            }
        }
    }
    status
}

fn live(site: &Site) -> Result<&Arc<Feed>, Reject> {
    site.live.as_ref().map(|(f, _)| f).ok_or_else(|| {
        Reject::not_found("no run is live here (orchestrator serve shows finished runs)")
    })
}

fn runs(site: &Site) -> Result<&RunsFolder, Reject> {
    site.runs
        .as_ref()
        .ok_or_else(|| Reject::not_found("no runs folder is served"))
}

/// The type a file is served as: images as images, text as plain text (never HTML or
/// SVG, which could run script), anything else as a download.
fn content_type(path: &std::path::Path) -> (&'static str, bool) {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    match ext.as_str() {
        "png" => ("image/png", false),
        "jpg" | "jpeg" => ("image/jpeg", false),
        "json" => ("application/json", false),
        "csv" | "toml" | "txt" | "md" | "log" | "xml" | "ssd" | "svg" | "html" | "tsv" => {
            ("text/plain; charset=utf-8", false)
        }
        _ => ("application/octet-stream", true),
    }
}

/// An event stream of the live feed: `frame` events (the selected signals' points since
/// the last, per pixel of `bucket` seconds), `status` events, and `end` once the run
/// ended and all was sent.
fn stream(mut out: Box<dyn Write + Send>, shared: &Shared, signals: &[usize], bucket: f64) {
    let Some((feed, _)) = &shared.site.live else {
        return;
    };
    let head = "HTTP/1.1 200 OK\r\nContent-Type: text/event-stream\r\nCache-Control: no-store\r\nConnection: close\r\nX-Accel-Buffering: no\r\n\r\n";
    if out
        .write_all(head.as_bytes())
        .and_then(|()| out.flush())
        .is_err()
    {
        return;
    }
    let mut last = None;
    let mut missed_total = 0u64;
    let mut status_at: Option<Instant> = None;
    let period = Duration::from_nanos(1_000_000_000 / STREAM_RATE);
    while !shared.stopping.load(Ordering::Acquire) {
        let ended = feed.ended();
        let (frames, missed) = feed.frames_after(last);
        missed_total += missed;
        let mut text = String::new();
        if let Some(newest) = frames.last() {
            last = Some(newest.seq);
            let mut t = Vec::new();
            let mut v: Vec<Vec<f64>> = vec![Vec::new(); signals.len()];
            for frame in &frames {
                t.extend_from_slice(&frame.t);
                for (out, &s) in v.iter_mut().zip(signals) {
                    out.extend_from_slice(&frame.v[s]);
                }
            }
            let (t, v) = crate::live::per_pixel(&t, &v, bucket);
            let nulls = |x: &Vec<f64>| -> Vec<Value> {
                x.iter()
                    .map(|&y| {
                        if y.is_finite() {
                            Value::from(y)
                        } else {
                            Value::Null
                        }
                    })
                    .collect()
            };
            let v: Vec<Vec<Value>> = v.iter().map(nulls).collect();
            let data = json!({"t": t, "v": v, "missed": missed_total});
            text.push_str(&format!("event: frame\ndata: {data}\n\n"));
        }
        let now = Instant::now();
        if ended || status_at.is_none_or(|at| now.duration_since(at) >= STATUS_EVERY) {
            status_at = Some(now);
            text.push_str(&format!(
                "event: status\ndata: {}\n\n",
                live_status(&shared.site)
            ));
        }
        if ended && frames.is_empty() {
            text.push_str("event: end\ndata: {}\n\n");
        }
        if !text.is_empty()
            && out
                .write_all(text.as_bytes())
                .and_then(|()| out.flush())
                .is_err()
        {
            return;
        }
        if ended && frames.is_empty() {
            return;
        }
        std::thread::sleep(period);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn queries_are_decoded() {
        assert_eq!(
            query("/a?path=x%2Fy+z&b=&c"),
            vec![
                ("path".to_string(), "x/y z".to_string()),
                ("b".to_string(), String::new()),
                ("c".to_string(), String::new())
            ]
        );
        assert_eq!(decode("%zz%4"), "%zz%4");
        assert_eq!(decode("%e2%82%ac"), "€");
    }

    #[test]
    fn only_loopback_names_pass() {
        for host in ["127.0.0.1:8080", "localhost:1", "[::1]:9", "localhost"] {
            assert!(loopback_host(host), "{host}");
        }
        for host in ["evil.example:8080", "10.0.0.1:80", "[fe80::1]:1"] {
            assert!(!loopback_host(host), "{host}");
        }
    }
}

//! `run --serve` and `serve`: the browser view of a running run and of finished runs.

use std::path::PathBuf;
use std::sync::Arc;
use std::time::Duration;

use web::control::{Command, ControlError, RunControl};
use web::live::Feed;
use web::runs::RunsFolder;
use web::{Site, WebServer};

use super::common::{EXIT_CONFIG, EXIT_IO};

/// The runs folder a live view offers beside the run, and `serve` shows by default.
const RUNS_FOLDER: &str = "runs";

#[derive(Debug, Clone, clap::Args)]
pub struct ServeArgs {
    /// The folder of runs to browse.
    #[arg(default_value = RUNS_FOLDER)]
    runs: PathBuf,
    /// Where to listen: an address (127.0.0.1, a free port) or ADDRESS:PORT. Anything
    /// but loopback lets other machines read the runs.
    #[arg(long, default_value = "127.0.0.1")]
    addr: String,
}

/// The page's commands, carried out by the run's control handle: each takes effect at
/// the next step boundary, and an override is recorded with `who = web`.
struct EngineControl(engine::control::RunControl);

/// Who the run's records name for what the page did.
const WHO: &str = "web";

impl RunControl for EngineControl {
    fn available(&self, _command: &str) -> bool {
        true
    }

    fn command(&self, command: &Command) -> Result<String, ControlError> {
        let refused = |e: engine::control::ControlError| ControlError::Refused(e.to_string());
        if self.0.status().state == engine::control::RunState::Ended {
            return Err(ControlError::NoRun);
        }
        Ok(match command {
            Command::Pause => {
                self.0.pause();
                "pausing at the next step boundary".into()
            }
            Command::Resume => {
                self.0.resume();
                "running".into()
            }
            Command::Step => {
                self.0.step();
                "one step".into()
            }
            Command::RunTo(t) => {
                self.0.run_to(*t);
                format!("running to t = {t} s")
            }
            Command::Stop => {
                self.0.stop(WHO);
                "stopping at the next step boundary".into()
            }
            Command::SetOverride { signal, value } => {
                self.0.set_override(signal, *value, WHO).map_err(refused)?;
                format!("{signal} = {value} from the next step on")
            }
            Command::ReleaseOverride { signal } => {
                self.0.release_override(signal, WHO).map_err(refused)?;
                format!("{signal} released at the next step")
            }
        })
    }

    fn status(&self) -> Option<serde_json::Value> {
        use engine::control::RunState;
        let status = self.0.status();
        let state = match status.state {
            RunState::Starting => "starting",
            RunState::Running => "running",
            RunState::Paused => "paused",
            RunState::Ended => return None,
        };
        let mut more = serde_json::json!({ "state": state, "overrides": status.overrides });
        // The engine's factor leaves the pauses out; the feed's cannot tell them.
        if status.real_time_factor.is_finite() && status.real_time_factor > 0.0 {
            more["real_time_factor"] = status.real_time_factor.into();
        }
        Some(more)
    }
}

/// A live view of `scenario`'s run, started before it: the feed to give the run, the
/// server to keep until it ends.
pub struct LiveView {
    pub feed: Arc<Feed>,
    server: WebServer,
}

impl LiveView {
    pub fn start(
        scenario: &scenario::Scenario,
        addr: &str,
        control: &engine::control::RunControl,
    ) -> Result<LiveView, i32> {
        let feed = Feed::new(scenario);
        let runs = RunsFolder::open(std::path::Path::new(RUNS_FOLDER)).ok();
        let site = Site::live(feed.clone(), Arc::new(EngineControl(control.clone())), runs);
        let server = WebServer::start(addr, site).map_err(|e| {
            eprintln!("error: --serve: {e}");
            EXIT_CONFIG
        })?;
        announce("live view", &server);
        Ok(LiveView { feed, server })
    }

    /// The run ended with `summary`: the page shows it; with `keep`, the page stays
    /// until Ctrl-C.
    pub fn finish(self, summary: serde_json::Value, keep: bool) {
        self.feed.finish(summary);
        if keep {
            println!("the run ended; the page stays until Ctrl-C");
            wait_for_signal();
        } else {
            // Long enough for an open page's stream to send the end (it polls at 30/s).
            std::thread::sleep(Duration::from_millis(300));
        }
        drop(self.server);
    }
}

fn announce(what: &str, server: &WebServer) {
    use std::io::Write;
    println!("{what}: {}", server.url());
    let _ = std::io::stdout().flush();
}

fn wait_for_signal() {
    while !hosting::signals::interrupted() {
        std::thread::sleep(Duration::from_millis(100));
    }
}

pub fn serve(args: &ServeArgs) -> i32 {
    hosting::signals::install();
    let runs = match RunsFolder::open(&args.runs) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("error: {e}");
            return EXIT_CONFIG;
        }
    };
    let server = match WebServer::start(&args.addr, Site::runs(runs)) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e}");
            return if matches!(e, web::WebError::Bind { .. }) {
                EXIT_CONFIG
            } else {
                EXIT_IO
            };
        }
    };
    announce("finished runs", &server);
    wait_for_signal();
    drop(server);
    0
}

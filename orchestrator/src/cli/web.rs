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

/// The commands this build carries out on a run: stop, as a Ctrl-C would (the run ends
/// at the next step boundary, as interrupted). Pause, step and overrides need the
/// engine's run control, which this build does not have.
struct SignalControl;

impl RunControl for SignalControl {
    fn available(&self, command: &str) -> bool {
        command == "stop"
    }

    fn command(&self, command: &Command) -> Result<String, ControlError> {
        match command {
            Command::Stop => {
                // To the process, not a thread: the master's thread takes it.
                nix::sys::signal::kill(nix::unistd::getpid(), nix::sys::signal::Signal::SIGINT)
                    .map_err(|e| ControlError::Refused(format!("cannot stop the run: {e}")))?;
                Ok("stopping at the next step boundary".into())
            }
            other => Err(ControlError::NotAvailable(other.name())),
        }
    }
}

/// A live view of `scenario`'s run, started before it: the feed to give the run, the
/// server to keep until it ends.
pub struct LiveView {
    pub feed: Arc<Feed>,
    server: WebServer,
}

impl LiveView {
    pub fn start(scenario: &scenario::Scenario, addr: &str) -> Result<LiveView, i32> {
        let feed = Feed::new(scenario);
        let runs = RunsFolder::open(std::path::Path::new(RUNS_FOLDER)).ok();
        let site = Site::live(feed.clone(), Arc::new(SignalControl), runs);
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

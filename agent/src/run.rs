//! One run an agent serves: its request checked, its components started, watched until
//! the run ends or its orchestrator is gone, and everything of it removed.

use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{mpsc, Arc};
use std::time::{Duration, Instant};

use net::remote::{self, ComponentStart, Open, OpenReply, Refusal};
use net::{Link, Request, Seen};

use crate::bridge::{self, Bridge};
use crate::AgentConfig;

/// How often the run looks at its orchestrator's presence and its components.
const WATCH_POLL: Duration = Duration::from_millis(100);

/// Answers `request` and serves the run it opens; never panics on what it is sent.
pub(crate) fn serve_run(link: &Link, config: &AgentConfig, request: Request) {
    let mut open = match Open::decode(&request.payload()) {
        Ok(open) => open,
        Err(e) => {
            eprintln!("agent: refused a malformed request: {e}");
            refuse(request, None, Refusal::Malformed, e.to_string());
            return;
        }
    };
    let run = open.run.clone();
    eprintln!(
        "agent: run {run} asks for {} on host '{}'",
        names(&open),
        open.host
    );
    for c in &mut open.components {
        if let Err(detail) = allowed(config, c) {
            eprintln!("agent: run {run}: refused '{}': {detail}", c.wiring.name);
            refuse(
                request,
                Some(c.wiring.name.clone()),
                Refusal::NotAllowed,
                detail,
            );
            return;
        }
    }
    if let Some(c) = open
        .components
        .iter()
        .find(|c| c.wiring.name == bridge::FEED)
    {
        let detail = format!("'{}' is a name this agent uses itself", c.wiring.name);
        refuse(
            request,
            Some(c.wiring.name.clone()),
            Refusal::Malformed,
            detail,
        );
        return;
    }
    let folder = config.work_dir.join(format!("run-{run}"));
    if let Err(e) = crate::make_private_dir(&folder) {
        refuse(request, None, Refusal::Transport, e.to_string());
        return;
    }
    let placed = open
        .components
        .iter_mut()
        .try_for_each(|c| place_file(&folder, c).map_err(|e| (c.wiring.name.clone(), e)));
    match placed {
        Ok(()) => serve_in(link, config, request, &open, &folder),
        Err((name, detail)) => {
            eprintln!("agent: run {run}: refused '{name}': {detail}");
            refuse(request, Some(name), Refusal::File, detail);
        }
    }
    if let Err(e) = std::fs::remove_dir_all(&folder) {
        eprintln!("agent: run {run}: cannot remove {}: {e}", folder.display());
    }
    eprintln!("agent: run {run} is over, its folder and files removed");
}

/// Checks the hash of the file sent for `start` (if one was), writes it in a private
/// folder of its own in the run's, and puts that copy's path in its arguments: the
/// process never sees the run's path. Its bytes are dropped once written.
pub(crate) fn place_file(folder: &Path, start: &mut ComponentStart) -> Result<(), String> {
    use std::io::Write;
    use std::os::unix::fs::OpenOptionsExt;
    let Some(file) = start.file.as_mut() else {
        return Ok(());
    };
    let got = remote::sha256_hex(&file.bytes);
    if got != file.sha256 || file.bytes.len() as u64 != file.size {
        return Err(format!(
            "the {} bytes received for its file {} do not match what the run sent ({} bytes, SHA-256 {}; received SHA-256 {got})",
            file.bytes.len(),
            file.name,
            file.size,
            file.sha256
        ));
    }
    // Two components may be sent files of the same name.
    let own = folder.join(format!("{}.files", start.wiring.name));
    crate::make_private_dir(&own).map_err(|e| e.to_string())?;
    let copy = own.join(&file.name);
    let written = std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .mode(0o600)
        .open(&copy)
        .and_then(|mut f| f.write_all(&file.bytes).and_then(|()| f.sync_all()));
    if let Err(e) = written {
        return Err(format!(
            "cannot write its file {} there ({}): {e}",
            file.name,
            copy.display()
        ));
    }
    let path = copy
        .to_str()
        .ok_or_else(|| format!("the work folder {} is not UTF-8", folder.display()))?
        .to_string();
    let Some(argument) = start.arguments.get_mut(file.argument) else {
        return Err(format!(
            "its file goes in argument {}, which it has not",
            file.argument
        ));
    };
    *argument = path;
    file.bytes = Vec::new();
    Ok(())
}

/// Whether the agent runs `c`: its kind, or its program's command line, on the
/// allowlists. An allowed command is replaced by what it resolves to here: what runs is
/// what was checked.
fn allowed(config: &AgentConfig, c: &mut remote::ComponentStart) -> Result<(), String> {
    match &c.command {
        Some(command) => {
            let resolved = crate::allow::find(&config.allow_commands, command)
                .ok_or_else(|| crate::describe::not_allowed(config, command))?;
            c.command = Some(resolved.argv());
            Ok(())
        }
        None if config.allow.contains(&c.kind) => Ok(()),
        None => Err(format!(
            "kind '{}' is not allowed there (allowed: {})",
            c.kind,
            if config.allow.is_empty() {
                "none".to_string()
            } else {
                config.allow.join(", ")
            }
        )),
    }
}

fn names(open: &Open) -> String {
    open.components
        .iter()
        .map(|c| format!("'{}' ({})", c.wiring.name, c.kind))
        .collect::<Vec<_>>()
        .join(", ")
}

fn refuse(request: Request, component: Option<String>, reason: Refusal, detail: String) {
    let reply = OpenReply::Refused {
        component,
        reason,
        detail,
    };
    if let Err(e) = request.answer(&reply.encode()) {
        eprintln!("agent: cannot answer a run: {e}");
    }
}

/// Starts the components, answers, and watches the run until it ends.
fn serve_in(link: &Link, config: &AgentConfig, request: Request, open: &Open, folder: &Path) {
    let run = &open.run;
    let fail = |request: Request, why: String| refuse(request, None, Refusal::Transport, why);
    // Watched from before anything starts: an orchestrator that goes during the start
    // is seen going.
    let watch = match link.watch(&remote::orchestrator_presence(run)) {
        Ok(w) => w,
        Err(e) => return fail(request, e.to_string()),
    };
    let echo = match net::floor::Echo::start(link, &remote::floor_name(run)) {
        Ok(e) => e,
        Err(e) => return fail(request, e.to_string()),
    };
    let stop = Arc::new(AtomicBool::new(false));
    let (ready_tx, ready_rx) = mpsc::channel();
    let mut threads = Vec::new();
    for start in &open.components {
        let bridge = Bridge {
            link: link.clone(),
            run: run.clone(),
            start: start.clone(),
            folder: folder.to_path_buf(),
            executable: config.executable.clone(),
            stop: stop.clone(),
        };
        let ready = ready_tx.clone();
        let name = start.wiring.name.clone();
        match std::thread::Builder::new()
            .name(format!("bridge-{name}"))
            .spawn(move || bridge.serve(ready))
        {
            Ok(t) => threads.push(t),
            Err(e) => {
                let _ = ready_tx.send((name, Err((Refusal::Transport, e.to_string()))));
            }
        }
    }
    drop(ready_tx);
    // Every component says Ready, or why not, within its start-up timeout (the bridge
    // bounds it); the bound here is a backstop.
    let longest = open
        .components
        .iter()
        .map(|c| c.startup_timeout_s)
        .fold(0.0, f64::max);
    let deadline = Instant::now() + Duration::from_secs_f64(longest) + Duration::from_secs(5);
    let mut refusal = None;
    let mut ready = 0;
    while ready < open.components.len() && refusal.is_none() {
        let left = deadline.saturating_duration_since(Instant::now());
        match ready_rx.recv_timeout(left) {
            Ok((_, Ok(()))) => ready += 1,
            Ok((name, Err((reason, detail)))) => refusal = Some((Some(name), reason, detail)),
            Err(_) => {
                refusal = Some((
                    None,
                    Refusal::TimedOut,
                    "the components did not start in time".into(),
                ))
            }
        }
    }
    let presence = match &refusal {
        Some(_) => None,
        None => match link.announce(&remote::agent_presence(run)) {
            Ok(p) => Some(p),
            Err(e) => {
                refusal = Some((None, Refusal::Transport, e.to_string()));
                None
            }
        },
    };
    match refusal {
        Some((component, reason, detail)) => {
            eprintln!("agent: run {run}: {detail}");
            stop.store(true, Ordering::Relaxed);
            refuse(request, component, reason, detail);
        }
        None => {
            if let Err(e) = request.answer(&OpenReply::Accepted.encode()) {
                eprintln!("agent: run {run}: cannot answer: {e}");
                stop.store(true, Ordering::Relaxed);
            }
        }
    }
    // Until every bridge ended (the run terminated them) or the orchestrator is gone.
    while !threads.iter().all(|t| t.is_finished()) {
        if stop.load(Ordering::Relaxed) {
            break;
        }
        match watch.next(WATCH_POLL) {
            Ok(Some(Seen::Went)) | Err(_) => {
                eprintln!("agent: run {run}: its orchestrator is gone: ending its components");
                stop.store(true, Ordering::Relaxed);
            }
            Ok(_) => {}
        }
    }
    stop.store(true, Ordering::Relaxed);
    for t in threads {
        let _ = t.join();
    }
    drop(presence);
    drop(echo);
}

#[cfg(test)]
mod tests {
    use super::*;
    use net::remote::SentFile;
    use std::os::unix::fs::PermissionsExt;
    use transport::wiring::{ComponentWiring, Timing};

    fn start_with(bytes: &[u8], sha256: String) -> ComponentStart {
        ComponentStart {
            index: 0,
            kind: "fmu".into(),
            role: "fmu".into(),
            arguments: vec!["--fmu-copy".into(), "/the/run's/x.fmu".into()],
            command: None,
            parameters: String::new(),
            wiring: ComponentWiring {
                name: "ball".into(),
                timing: Timing::Continuous,
                outputs: 1,
                inputs: vec![],
                input_starts: vec![],
                readers: vec![],
                wakes: String::new(),
                wakes_at_last_instant: String::new(),
                after: String::new(),
            },
            fingerprint: 1,
            wait: "blocking".into(),
            startup_timeout_s: 1.0,
            step_timeout_s: 1.0,
            idle_timeout_s: 1.0,
            file: Some(SentFile {
                name: "x.fmu".into(),
                size: bytes.len() as u64,
                sha256,
                argument: 1,
                bytes: bytes.to_vec(),
            }),
        }
    }

    fn folder(name: &str) -> std::path::PathBuf {
        let dir = std::env::temp_dir().join(format!("agent-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        crate::make_private_dir(&dir).unwrap();
        dir
    }

    #[test]
    fn a_sent_file_is_checked_written_privately_and_named_in_the_arguments() {
        let dir = folder("placed");
        let bytes = b"PK\x03\x04 an archive".to_vec();
        let mut start = start_with(&bytes, remote::sha256_hex(&bytes));
        place_file(&dir, &mut start).unwrap();
        let copy = dir.join("ball.files").join("x.fmu");
        assert_eq!(start.arguments[1], copy.to_str().unwrap());
        assert_eq!(std::fs::read(&copy).unwrap(), bytes);
        let mode = |p: &Path| std::fs::metadata(p).unwrap().permissions().mode() & 0o777;
        assert_eq!(mode(&copy), 0o600);
        assert_eq!(mode(copy.parent().unwrap()), 0o700);
        assert!(start.file.unwrap().bytes.is_empty());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_file_whose_hash_differs_or_that_cannot_be_written_is_refused() {
        let dir = folder("refused");
        let bytes = b"PK\x03\x04 an archive".to_vec();
        let mut altered = start_with(&bytes, remote::sha256_hex(b"other bytes"));
        let why = place_file(&dir, &mut altered).unwrap_err();
        assert!(
            why.contains("do not match") && why.contains("x.fmu"),
            "{why}"
        );
        assert!(!dir.join("ball.files").join("x.fmu").exists());
        assert_eq!(altered.arguments[1], "/the/run's/x.fmu");
        // A file where its folder would go.
        std::fs::write(dir.join("ball.files"), b"").unwrap();
        let mut start = start_with(&bytes, remote::sha256_hex(&bytes));
        let why = place_file(&dir, &mut start).unwrap_err();
        assert!(why.contains("ball.files"), "{why}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

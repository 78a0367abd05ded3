//! `orchestrator clean` on real results folders: it removes only whole results folders
//! the bench made (a report with its sections, a sweep with its variants), looks only
//! two levels below the folder it is given, asks before removing more than a few, keeps
//! a run still going and recognises a dead one (killed, or its pid reused).

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant, SystemTime};

use crate::common::*;
use crate::support::*;

/// How long `clean` itself may take on these small trees, even at a load of 10.
const CLEAN_BOUND: Duration = Duration::from_secs(60);

/// How a command ended.
struct Finished {
    code: Option<i32>,
    stdout: String,
    stderr: String,
}

impl Finished {
    fn assert_code(&self, code: i32) -> &Self {
        assert_eq!(
            self.code,
            Some(code),
            "stdout:\n{}\nstderr:\n{}",
            self.stdout,
            self.stderr
        );
        self
    }
}

/// Runs `command` with stdin not a terminal (/dev/null), waiting at most `bound` for it
/// to exit; its output goes to files in `dir` (a pipe left unread could block it).
fn finish(mut command: Command, dir: &Path, what: &str, bound: Duration) -> Finished {
    static COUNT: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let n = COUNT.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
    let stdout = dir.join(format!("command-{n}.stdout"));
    let stderr = dir.join(format!("command-{n}.stderr"));
    let mut child = command
        .stdin(Stdio::null())
        .stdout(std::fs::File::create(&stdout).unwrap())
        .stderr(std::fs::File::create(&stderr).unwrap())
        .spawn()
        .unwrap_or_else(|e| panic!("{what}: cannot start: {e}"));
    let deadline = Instant::now() + bound;
    let status = loop {
        if let Some(status) = child.try_wait().expect("wait for the command") {
            break status;
        }
        if Instant::now() > deadline {
            let _ = child.kill();
            let _ = child.wait();
            panic!("{what} did not exit within {bound:?}");
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    Finished {
        code: status.code(),
        stdout: std::fs::read_to_string(&stdout).unwrap_or_default(),
        stderr: std::fs::read_to_string(&stderr).unwrap_or_default(),
    }
}

/// `orchestrator clean ARGS…` run in `cwd`.
fn clean(cwd: &Path, args: &[&str]) -> Finished {
    let mut command = orchestrator();
    command.current_dir(cwd).arg("clean").args(args);
    finish(command, cwd, &format!("clean {args:?}"), CLEAN_BOUND)
}

/// `orchestrator ARGS…` (a study or run) in `cwd`, with the default `runs/` there.
fn bench_command(cwd: &Path, args: &[&str]) -> Finished {
    let mut command = orchestrator();
    command.current_dir(cwd).args(args);
    let ended = finish(command, cwd, &format!("orchestrator {args:?}"), RUN_BOUND);
    ended.assert_code(0);
    ended
}

/// The results folder a command printed (`results: runs/…`), under `cwd`.
fn results_of(cwd: &Path, ended: &Finished) -> PathBuf {
    let line = ended
        .stdout
        .lines()
        .find_map(|l| l.strip_prefix("results: "))
        .unwrap_or_else(|| panic!("no results line in:\n{}", ended.stdout));
    cwd.join(line.trim())
}

/// Dates every file and folder under `dir` (and `dir`) `age` back, as an old folder's.
fn age_all(dir: &Path, age: Duration) {
    let time = SystemTime::now() - age;
    for entry in std::fs::read_dir(dir).unwrap().flatten() {
        let kind = entry.file_type().unwrap();
        if kind.is_dir() {
            age_all(&entry.path(), age);
        } else if kind.is_file() {
            std::fs::File::options()
                .write(true)
                .open(entry.path())
                .unwrap()
                .set_modified(time)
                .unwrap();
        }
    }
    std::fs::File::open(dir)
        .unwrap()
        .set_modified(time)
        .unwrap();
}

/// A run folder as a run of the bench leaves it, its `summary.json` holding `summary`.
fn fake_run(dir: &Path, summary: &str) {
    std::fs::create_dir_all(dir.join("components")).unwrap();
    std::fs::write(dir.join("log.csv"), "time [s]\n0\n").unwrap();
    std::fs::write(dir.join("summary.json"), summary).unwrap();
}

fn completed(scenario: &str) -> String {
    format!("{{\"scenario\": \"{scenario}\", \"status\": \"completed\"}}\n")
}

/// A reservation as a run writes it at its start, padded as the real one.
fn reservation(fields: &str) -> String {
    let text = format!("{{\"status\": \"running\"{fields}}}");
    format!("{text}{}\n", " ".repeat(16 * 1024 - text.len() - 1))
}

/// This process's start time, field 22 of `/proc/self/stat`.
fn own_start_ticks() -> u64 {
    start_ticks(std::process::id()).expect("/proc/self/stat")
}

fn start_ticks(pid: u32) -> Option<u64> {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    let (_, rest) = stat.rsplit_once(')')?;
    rest.split_whitespace().nth(19)?.parse().ok()
}

fn boot_id() -> String {
    std::fs::read_to_string("/proc/sys/kernel/random/boot_id")
        .unwrap()
        .trim()
        .to_string()
}

/// Every image a report page links resolves to a file beside it.
fn assert_images_resolve(report: &Path) {
    let md = std::fs::read_to_string(report.join("report.md")).expect("report.md");
    let links: Vec<&str> = md
        .match_indices("](")
        .filter_map(|(i, _)| md[i + 2..].split(')').next())
        .filter(|l| l.ends_with(".png"))
        .collect();
    assert!(!links.is_empty(), "the page links no figure:\n{md}");
    for link in links {
        assert!(
            report.join(link).is_file(),
            "{link} of {}",
            report.display()
        );
    }
}

/// A small report like the homework's: a sweep (three variants) and a single run.
fn small_report(dir: &Path) -> PathBuf {
    variant(dir, "hw1_step_sweep", "[run]\nstop_time = 0.5\n");
    variant(dir, "hw1_step_50kph", "[run]\nstop_time = 0.5\n");
    write(
        dir,
        "small.toml",
        "[report]\ntitle = \"A small report\"\nhomework = \"hw1\"\n\n\
         [[report.sections]]\ntitle = \"Three speeds\"\nconfig = \"hw1_step_sweep_variant.toml\"\n\n\
         [[report.sections]]\ntitle = \"One run\"\nconfig = \"hw1_step_50kph_variant.toml\"\n",
    )
}

/// Two real reports in `runs/small/`: `clean --keep 1` removes the older one whole (the
/// list names the report, not its sections) and leaves the newer one whole, every figure
/// of its page in place; neither a section nor a run of one is cleaned on its own; with
/// nothing kept the report goes whole with its scenario folder.
#[test]
fn a_report_goes_whole_with_its_sections_or_not_at_all() {
    let dir = scratch("clean-report");
    let config = small_report(&dir);
    let config = config.to_str().unwrap();
    let older = results_of(&dir, &bench_command(&dir, &["report", config]));
    let newer = results_of(&dir, &bench_command(&dir, &["report", config]));
    assert!(older.join("study.json").is_file() && newer.join("study.json").is_file());
    assert!(newer.join("section-1/v_x_kph=30/summary.json").is_file());
    assert!(newer.join("section-2/summary.json").is_file());
    assert_images_resolve(&newer);
    // The older one's page, an hour older.
    for marker in ["study.json", "report.md", "report.html"] {
        std::fs::File::options()
            .write(true)
            .open(older.join(marker))
            .unwrap()
            .set_modified(SystemTime::now() - Duration::from_secs(3600))
            .unwrap();
    }

    let done = clean(&dir, &["--keep", "1"]);
    done.assert_code(0);
    let older_shown = older.strip_prefix(&dir).unwrap().display().to_string();
    assert!(
        done.stdout
            .contains(&format!("removed {older_shown} (report, ")),
        "{}",
        done.stdout
    );
    assert!(
        done.stdout.contains("removed 1 results folder,") && !done.stdout.contains("section-"),
        "{}",
        done.stdout
    );
    assert!(!older.exists(), "the older report is removed whole");
    assert_images_resolve(&newer);
    assert!(newer.join("section-1/v_x_kph=70/log.csv").is_file());

    // A section, or a run in one, is never cleaned on its own.
    for inside in ["section-1", "section-1/v_x_kph=30"] {
        let path = newer.join(inside);
        let refused = clean(&dir, &[path.to_str().unwrap()]);
        refused.assert_code(2);
        assert!(
            refused.stderr.contains("is inside the results folder")
                && refused.stderr.contains("(a report)"),
            "{}",
            refused.stderr
        );
        assert!(path.is_dir());
    }
    let refused = clean(&dir, &[newer.to_str().unwrap()]);
    refused.assert_code(2);
    assert!(refused
        .stderr
        .contains("is itself a results folder (a report)"));
    assert_images_resolve(&newer);

    let all = clean(&dir, &[]);
    all.assert_code(0);
    assert!(!newer.exists() && !dir.join("runs/small").exists());
    assert!(
        all.stdout.contains("removed 1 results folder,"),
        "{}",
        all.stdout
    );
}

/// Two real sweeps and a single run of the same scenario: `--keep 1` keeps the newest
/// sweep whole and the run (a sweep and a run are each their own), and removes the older
/// sweep whole with its variants; an old sweep goes whole too.
#[test]
fn a_sweep_goes_whole_with_its_variants() {
    let dir = scratch("clean-sweep");
    let config = variant(&dir, "hw1_step_sweep", "[run]\nstop_time = 0.5\n");
    let config = config.to_str().unwrap();
    let older = results_of(&dir, &bench_command(&dir, &["sweep", config]));
    let newer = results_of(
        &dir,
        &bench_command(&dir, &["sweep", config, "--jobs", "2"]),
    );
    let single = results_of(&dir, &bench_command(&dir, &["run", config, "-q"]));
    assert_eq!(older.parent(), newer.parent());
    assert_eq!(older.parent(), single.parent());
    let variants = ["v_x_kph=30", "v_x_kph=50", "v_x_kph=70"];
    for v in variants {
        assert!(older.join(v).join("summary.json").is_file());
    }
    age_all(&older, Duration::from_secs(2 * 24 * 3600));

    let done = clean(&dir, &["--keep", "1"]);
    done.assert_code(0);
    assert!(!older.exists(), "{}", done.stdout);
    let shown = older.strip_prefix(&dir).unwrap().display().to_string();
    assert!(
        done.stdout.contains(&format!("removed {shown} (sweep, ")),
        "{}",
        done.stdout
    );
    assert!(!done.stdout.contains("v_x_kph"), "{}", done.stdout);
    for v in variants {
        assert!(newer.join(v).join("log.csv").is_file(), "{v}");
    }
    assert!(newer.join("sweep.json").is_file() && single.join("summary.json").is_file());

    // The remaining sweep, made old: removed whole, with the run.
    age_all(&newer, Duration::from_secs(2 * 24 * 3600));
    let all = clean(&dir, &[]);
    all.assert_code(0);
    assert!(!newer.exists() && !single.exists(), "{}", all.stdout);
    assert!(
        all.stdout.contains("removed 2 results folders,"),
        "{}",
        all.stdout
    );
}

/// `clean` on the parent of a clone: a `target/tmp` of result-like folders (with
/// `summary.json` files), `.git`, and runs deeper than two levels stay; it says it found
/// no results folders and removes nothing.
#[test]
fn a_parent_folder_is_not_searched_below_two_levels_nor_in_target() {
    let dir = scratch("clean-parent");
    let parent = dir.join("work");
    let clone = parent.join("simbench");
    let mut planted = Vec::new();
    for i in 0..300 {
        let run = clone.join(format!("target/tmp/clean-{i}/runs/s/20261201-000000-{i}"));
        fake_run(&run, &completed("s"));
        planted.push(run);
    }
    for deep in [
        "target/tmp/20261201-000000-7",
        "target/release/20261201-000000-8",
        // Where `clean` looks, but in a build tree and a hidden folder.
        "target/20261201-000000-12",
        ".git/20261201-000000-13",
        ".git/objects/20261201-000000-9",
        "runs/hw1/20261201-000000-10",
        "src/a/b/20261201-000000-11",
    ] {
        let run = clone.join(deep);
        fake_run(&run, &completed("s"));
        planted.push(run);
    }
    let count = || {
        planted
            .iter()
            .filter(|p| p.join("summary.json").is_file())
            .count()
    };
    assert_eq!(count(), planted.len());

    for args in [
        vec![parent.to_str().unwrap(), "--yes"],
        vec![clone.to_str().unwrap(), "--yes"],
    ] {
        let done = clean(&dir, &args);
        done.assert_code(0);
        assert!(
            done.stdout
                .contains("nothing to clean: no results folders of the bench"),
            "{}",
            done.stdout
        );
        assert_eq!(count(), planted.len(), "{}", done.stdout);
    }
    // In the clone's `target/tmp` itself (the folder given), two levels down: its own.
    let tmp = clone.join("target/tmp");
    let done = clean(&dir, &[tmp.to_str().unwrap(), "--dry-run"]);
    done.assert_code(0);
    assert!(
        done.stdout.contains("would remove 1 results folder,")
            && done.stdout.contains("20261201-000000-7 (run, "),
        "{}",
        done.stdout
    );
    assert_eq!(count(), planted.len());
}

/// A real test campaign (a sweep's cases in a suite folder) and a real study of two
/// phase planes (one folder each, nothing at the top but the study's marker) each go
/// whole, never their cases or planes on their own.
#[test]
fn a_campaign_and_a_phase_plane_study_go_whole() {
    let dir = scratch("clean-studies");
    let sweep = variant(&dir, "hw1_step_sweep", "[run]\nstop_time = 0.5\n");
    let mut command = orchestrator();
    command
        .current_dir(&dir)
        .args(["test", sweep.to_str().unwrap(), "--jobs", "2"]);
    let ended = finish(command, &dir, "orchestrator test", RUN_BOUND);
    ended.assert_code(0);
    let campaign = results_of(&dir, &ended);
    let planes = results_of(
        &dir,
        &bench_command(
            &dir,
            &[
                "phase-plane",
                config("hw4_phase_plane_s1").to_str().unwrap(),
                config("hw4_phase_plane_s2").to_str().unwrap(),
            ],
        ),
    );
    assert!(campaign
        .join("hw1_step_sweep_variant/v_x_kph=30/summary.json")
        .is_file());
    assert!(planes.join("hw4_phase_plane_s1/phase_plane.json").is_file());
    assert!(!planes.join("phase_plane.json").exists());

    let refused = clean(&dir, &[planes.to_str().unwrap()]);
    refused.assert_code(2);
    let done = clean(&dir, &[]);
    done.assert_code(0);
    let shown = |p: &Path| p.strip_prefix(&dir).unwrap().display().to_string();
    assert!(
        done.stdout
            .contains(&format!("removed {} (test, ", shown(&campaign)))
            && done
                .stdout
                .contains(&format!("removed {} (phase-plane, ", shown(&planes)))
            && done.stdout.contains("removed 2 results folders,"),
        "{}",
        done.stdout
    );
    assert!(!campaign.exists() && !planes.exists());
}

/// More than five folders to remove and stdin not a terminal: refused with exit 2 naming
/// `--yes`, nothing removed; `--dry-run` lists them and asks nothing; `--yes` removes
/// them; five go without asking.
#[test]
fn more_than_a_few_folders_need_yes_when_nobody_can_be_asked() {
    let dir = scratch("clean-ask");
    let runs = dir.join("runs");
    let made: Vec<PathBuf> = (1..=6)
        .map(|i| {
            let run = runs.join(format!("hw1_step_50kph/20261201-00000{i}-{i}"));
            fake_run(&run, &completed("hw1_step_50kph"));
            run
        })
        .collect();
    let all_there = || made.iter().all(|r| r.join("summary.json").is_file());

    let refused = clean(&dir, &[]);
    refused.assert_code(2);
    assert!(
        refused.stderr.contains("would remove 6 results folders")
            && refused.stderr.contains("--yes")
            && refused.stderr.contains("nothing was removed"),
        "{}",
        refused.stderr
    );
    assert!(all_there());

    let dry = clean(&dir, &["--dry-run"]);
    dry.assert_code(0);
    assert!(
        dry.stdout.contains("would remove 6 results folders"),
        "{}",
        dry.stdout
    );
    assert!(all_there());

    // Keeping one leaves five: removed without asking.
    let five = clean(&dir, &["--keep", "1"]);
    five.assert_code(0);
    assert!(
        five.stdout.contains("removed 5 results folders"),
        "{}",
        five.stdout
    );
    assert_eq!(made.iter().filter(|r| r.exists()).count(), 1);

    for i in 7..=12 {
        fake_run(
            &runs.join(format!("hw4_s1/20261201-0000{i:02}-{i}")),
            &completed("hw4_s1"),
        );
    }
    let yes = clean(&dir, &["--yes"]);
    yes.assert_code(0);
    assert!(
        yes.stdout.contains("removed 7 results folders"),
        "{}",
        yes.stdout
    );
    assert!(std::fs::read_dir(&runs).unwrap().next().is_none());
}

/// On a terminal, more than five folders are removed only after a yes: `n` (or just
/// Enter) removes nothing, `y` removes them. The terminal is `script`'s (util-linux).
#[test]
fn on_a_terminal_clean_asks_first() {
    use std::io::Write;
    let dir = scratch("clean-terminal");
    let made: Vec<PathBuf> = (1..=6)
        .map(|i| {
            let run = dir.join(format!("runs/hw1/20261201-00000{i}-{i}"));
            fake_run(&run, &completed("hw1"));
            run
        })
        .collect();
    let answer = |text: &str| {
        let line = format!("'{}' clean", env!("CARGO_BIN_EXE_orchestrator"));
        let mut command = Command::new("script");
        command
            .args(["-qec", &line, "/dev/null"])
            .current_dir(&dir)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::null());
        let Ok(mut child) = command.spawn() else {
            return None;
        };
        child
            .stdin
            .take()
            .unwrap()
            .write_all(text.as_bytes())
            .unwrap();
        let deadline = Instant::now() + CLEAN_BOUND;
        while child.try_wait().unwrap().is_none() {
            if Instant::now() > deadline {
                let _ = child.kill();
                panic!("clean on a terminal did not exit within {CLEAN_BOUND:?} of the answer {text:?}");
            }
            std::thread::sleep(Duration::from_millis(5));
        }
        let output = child.wait_with_output().unwrap();
        Some(String::from_utf8_lossy(&output.stdout).into_owned())
    };
    let Some(no) = answer("n\n") else {
        eprintln!("SKIPPED: `script` (util-linux) is not installed");
        return;
    };
    assert!(
        no.contains("remove these 6 results folders? [y/N]") && no.contains("nothing removed"),
        "{no}"
    );
    assert!(made.iter().all(|r| r.is_dir()));
    let yes = answer("y\n").unwrap();
    assert!(yes.contains("removed 6 results folders"), "{yes}");
    assert!(made.iter().all(|r| !r.exists()));
}

/// A run still going is kept (and goes on logging); once its orchestrator is killed with
/// SIGKILL, its `--out` folder (no pid in its name, its summary still the reservation) is
/// recognised as dead and removed.
#[test]
fn a_live_run_is_kept_and_a_killed_runs_out_folder_removed() {
    let dir = scratch("clean-killed");
    let out = dir.join("runs/mine/long-run");
    std::fs::create_dir_all(out.parent().unwrap()).unwrap();
    // Paced at 10x: 100 s of wall time, far longer than the test needs it.
    let mut run = start(
        &config("hw1_step_50kph"),
        &out,
        &["--set", "run.stop_time=1000", "--realtime=10"],
    );
    let pid = run.pid();
    assert!(
        run.logged_more_than(100, RUN_BOUND),
        "the run did not log 100 rows within 30 s"
    );
    // The reservation names the orchestrator by pid and start time.
    let text = std::fs::read_to_string(out.join("summary.json")).unwrap();
    assert!(text.starts_with("{\"status\": \"running\""), "{text}");
    let reservation: serde_json::Value = serde_json::from_str(&text).expect("valid JSON");
    assert_eq!(reservation["owner"]["pid"], pid);
    assert_eq!(
        reservation["owner"]["process_start_ticks"].as_u64(),
        start_ticks(pid)
    );

    let kept = clean(&dir, &["--yes"]);
    kept.assert_code(0);
    assert!(
        kept.stdout.contains(&format!(
            "kept runs/mine/long-run (still going: its orchestrator, pid {pid}, is running)"
        )),
        "{}",
        kept.stdout
    );
    assert!(out.join("summary.json").is_file());
    let rows = log_rows(&out);
    assert!(
        run.logged_more_than(rows + 100, RUN_BOUND),
        "the run did not go on logging after clean (100 more rows within 30 s)"
    );

    send_signal(pid, "KILL");
    let ended = run.wait(Instant::now());
    assert_eq!(ended.signal, Some(9));
    assert!(std::fs::read_to_string(out.join("summary.json"))
        .unwrap()
        .starts_with("{\"status\": \"running\""));

    let removed = clean(&dir, &["--yes"]);
    removed.assert_code(0);
    assert!(
        removed.stdout.contains("removed runs/mine/long-run (run, "),
        "{}",
        removed.stdout
    );
    assert!(!out.exists());
}

/// A reservation naming a pid that exists (this test's) with another start time is a
/// dead run's (the pid was reused): removed. With the right start time it is live: kept.
#[test]
fn a_reused_pid_is_not_taken_for_the_run() {
    let dir = scratch("clean-reused");
    let me = std::process::id();
    let owner = |ticks: u64| {
        format!(
            ", \"scenario\": \"hw1\", \"owner\": {{\"pid\": {me}, \"process_start_ticks\": {ticks}, \"boot_id\": \"{}\"}}",
            boot_id()
        )
    };
    let reused = dir.join(format!("runs/hw1/20261201-000000-{me}"));
    fake_run(&reused, &reservation(&owner(own_start_ticks() + 1234)));
    let live = dir.join(format!("runs/hw1/20261201-000001-{me}"));
    fake_run(&live, &reservation(&owner(own_start_ticks())));

    let done = clean(&dir, &[]);
    done.assert_code(0);
    assert!(!reused.exists(), "{}", done.stdout);
    assert!(live.join("summary.json").is_file(), "{}", done.stdout);
    assert!(
        done.stdout.contains(&format!(
            "(still going: its orchestrator, pid {me}, is running)"
        )),
        "{}",
        done.stdout
    );
}

/// An older bench's reservation (`{"status": "running"}`, no owner): dead when the pid in
/// the folder's name is gone, or when nothing in it changed for more than a day; kept
/// while it may be going.
#[test]
fn older_reservations_fall_back_to_the_folder_name_and_age() {
    let dir = scratch("clean-older");
    let runs = dir.join("runs/hw1");
    let old = reservation("");
    let me = std::process::id();
    // Above the kernel's largest pid (2^22): no process has it.
    let gone = runs.join("20261201-000000-4194305");
    let named_live = runs.join(format!("20261201-000001-{me}"));
    let stale = runs.join("baseline");
    let fresh = runs.join("current");
    for run in [&gone, &named_live, &stale, &fresh] {
        fake_run(run, &old);
    }
    age_all(&stale, Duration::from_secs(2 * 24 * 3600));

    let done = clean(&dir, &[]);
    done.assert_code(0);
    assert!(!gone.exists() && !stale.exists(), "{}", done.stdout);
    assert!(named_live.is_dir() && fresh.is_dir(), "{}", done.stdout);
    assert!(
        done.stdout
            .contains("kept runs/hw1/current (may still be going")
            && done.stdout.contains("removed 2 results folders"),
        "{}",
        done.stdout
    );
}

/// Symbolic links are neither followed nor removed: a link to a folder of runs, a link
/// in place of a run folder, and a DIR that is a link; a link inside a run folder that
/// is removed goes with it, what it points to stays.
#[test]
fn symbolic_links_are_neither_followed_nor_removed() {
    let dir = scratch("clean-links");
    let runs = dir.join("runs");
    let outside = dir.join("outside");
    let target_run = outside.join("hw1/20261201-000000-1");
    fake_run(&target_run, &completed("hw1"));
    let precious = outside.join("precious.txt");
    std::fs::write(&precious, "keep me").unwrap();
    std::fs::create_dir_all(&runs).unwrap();
    std::os::unix::fs::symlink(&outside, runs.join("linked")).unwrap();
    let real = runs.join("hw1/20261201-000000-2");
    fake_run(&real, &completed("hw1"));
    std::os::unix::fs::symlink(&precious, real.join("components/link.txt")).unwrap();
    let in_place = runs.join("hw1/20261201-000000-3");
    std::os::unix::fs::symlink(&target_run, &in_place).unwrap();
    let linked_runs = dir.join("runs-link");
    std::os::unix::fs::symlink(&runs, &linked_runs).unwrap();

    let refused = clean(&dir, &[linked_runs.to_str().unwrap(), "--yes"]);
    refused.assert_code(2);
    assert!(
        refused.stderr.contains("symbolic link"),
        "{}",
        refused.stderr
    );
    assert!(real.is_dir());

    let done = clean(&dir, &["--yes"]);
    done.assert_code(0);
    assert!(
        done.stdout.contains("left runs/linked (a symbolic link")
            && done.stdout.contains("removed 1 results folder,"),
        "{}",
        done.stdout
    );
    assert!(!real.exists());
    assert_eq!(std::fs::read_to_string(&precious).unwrap(), "keep me");
    assert!(target_run.join("summary.json").is_file());
    for link in [runs.join("linked"), in_place, linked_runs] {
        assert!(
            std::fs::symlink_metadata(&link).is_ok_and(|m| m.file_type().is_symlink()),
            "{}",
            link.display()
        );
    }
}

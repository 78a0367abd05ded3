//! What becomes of the results: a disk that fills mid-run, a results folder that holds
//! an earlier run's files.

use std::time::Instant;

use crate::common::*;
use crate::support::*;

/// On a 64 KiB file system the log fills it within a second: the run stops at once with
/// exit 3 naming the file, keeps every row whole, and still writes its summary (its room
/// was reserved when the run started).
#[test]
fn a_full_disk_stops_the_run_naming_the_file() {
    let dir = scratch("full-disk");
    let config = variant(&dir, "hw1_step_50kph", "[run]\nstop_time = 600.0\n");
    let mount = dir.join("small");
    std::fs::create_dir_all(&mount).unwrap();
    let out = mount.join("run");
    let script = format!(
        "mount -t tmpfs -o size=64k tmpfs {mount}; \"$ORCHESTRATOR\" {config} --out {out} \
         > {dir}/stdout 2> {dir}/stderr || echo $? > {dir}/code; \
         cp -r {out} {dir}/kept",
        mount = mount.display(),
        config = config.display(),
        out = out.display(),
        dir = dir.display()
    );
    let Some(command) = in_private_mounts(&script) else {
        return;
    };
    let finished = finish_within(command, RUN_BOUND, "a run on a 64 KiB disk");
    assert_eq!(
        finished.code,
        Some(0),
        "the namespace script failed: {}",
        finished.stderr
    );
    let code = std::fs::read_to_string(dir.join("code")).unwrap_or_default();
    let stderr = std::fs::read_to_string(dir.join("stderr")).unwrap();
    assert_eq!(code.trim(), "3", "{stderr}");
    let kept = dir.join("kept");
    let log_file = out.join("log.csv").display().to_string();
    assert!(
        stderr.contains(&format!("cannot write the log {log_file}"))
            && stderr.contains("No space left on device"),
        "{stderr}"
    );
    // Every row whole (Log::read checks), far fewer than planned, and the summary agrees.
    let log = Log::read(&kept.join("log.csv"));
    assert!(
        !log.rows.is_empty() && log.rows.len() < 100_000,
        "{}",
        log.rows.len()
    );
    let text = std::fs::read_to_string(kept.join("summary.json")).unwrap();
    let summary: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(summary["status"], "failed");
    assert_eq!(summary["rows_logged"].as_u64(), Some(log.rows.len() as u64));
    assert!(summary["error"].as_str().unwrap().contains(&log_file));
}

/// `--out` onto a folder that holds files is refused (the files of two runs must not
/// mix); `--force` clears it first.
#[test]
fn a_results_folder_in_use_is_refused_unless_forced() {
    let dir = scratch("out-in-use");
    let config = config("hw1_step_30kph");
    let out = dir.join("run");
    let first = start(&config, &out, &[]).wait(Instant::now());
    assert_eq!(first.code, Some(0), "{}", first.stderr);
    let stray = out.join("components/stray.params.toml");
    std::fs::write(&stray, "x = 1\n").unwrap();
    let log_before = std::fs::read(out.join("log.csv")).unwrap();
    let refused = start(&config, &out, &[]).wait(Instant::now());
    assert_eq!(refused.code, Some(2), "{}", refused.stderr);
    assert!(
        refused.stderr.contains("already holds files") && refused.stderr.contains("--force"),
        "{}",
        refused.stderr
    );
    assert_eq!(std::fs::read(out.join("log.csv")).unwrap(), log_before);
    let forced = start(&config, &out, &["--force"]).wait(Instant::now());
    assert_eq!(forced.code, Some(0), "{}", forced.stderr);
    assert!(!stray.exists(), "--force clears the folder first");
    assert_eq!(std::fs::read(out.join("log.csv")).unwrap(), log_before);
}

/// A disk that is full at any moment of the start or the run, paced or not: the run
/// exits 3 naming the file it could not write — never "died", never a failed component —
/// and its summary is either whole and says why, or, when not even its reservation fit,
/// absent: never empty, never still "running".
#[test]
fn a_full_disk_at_any_moment_is_named_and_the_summary_is_never_left_running() {
    let dir = scratch("full-disk-moments");
    let config = variant(&dir, "hw1_step_50kph", "[run]\nstop_time = 600.0\n");
    let mut script = String::new();
    let sizes: Vec<u32> = (1..=16).map(|pages| pages * 4).collect();
    for kib in &sizes {
        for paced in [false, true] {
            let name = format!("{kib}k{}", if paced { "-paced" } else { "" });
            let mount = dir.join(&name);
            std::fs::create_dir_all(&mount).unwrap();
            let pacing = if paced { "--realtime=100" } else { "" };
            script.push_str(&format!(
                "mount -t tmpfs -o size={kib}k tmpfs {mount}; \
                 code=0; \"$ORCHESTRATOR\" {config} --out {mount}/run {pacing} > {dir}/{name}.stdout \
                 2> {dir}/{name}.stderr || code=$?; echo $code > {dir}/{name}.code; \
                 if [ -e {mount}/run/summary.json ]; then cp {mount}/run/summary.json {dir}/{name}.summary; fi\n",
                mount = mount.display(),
                config = config.display(),
                dir = dir.display(),
            ));
        }
    }
    let Some(command) = in_private_mounts(&script) else {
        return;
    };
    let finished = finish_within(command, RUN_BOUND * 4, "32 runs on full disks");
    assert_eq!(finished.code, Some(0), "{}", finished.stderr);
    let (mut no_summary, mut component_files) = (0, 0);
    for kib in &sizes {
        for paced in ["", "-paced"] {
            let name = format!("{kib}k{paced}");
            let read = |suffix: &str| {
                std::fs::read_to_string(dir.join(format!("{name}.{suffix}"))).unwrap_or_default()
            };
            let (code, stderr) = (read("code"), read("stderr"));
            assert_eq!(code.trim(), "3", "{name}: {stderr}");
            assert!(
                stderr.contains("No space left on device"),
                "{name}: {stderr}"
            );
            assert!(!stderr.contains(" died"), "{name}: {stderr}");
            component_files += usize::from(stderr.contains("could not be given its files"));
            match std::fs::read_to_string(dir.join(format!("{name}.summary"))) {
                Err(_) => no_summary += 1,
                Ok(text) => {
                    let summary: serde_json::Value = serde_json::from_str(&text)
                        .unwrap_or_else(|e| panic!("{name}: {e}: {text:?}"));
                    assert_eq!(summary["status"], "failed", "{name}: {summary}");
                    assert!(
                        summary["error"]
                            .as_str()
                            .is_some_and(|e| e.contains("No space left on device")),
                        "{name}: {summary}"
                    );
                }
            }
        }
    }
    // The sizes reach every moment: too small for the summary's room, full while the
    // components' files are written, full during the run.
    assert!(
        no_summary > 0 && component_files > 0,
        "{no_summary} {component_files}"
    );
}

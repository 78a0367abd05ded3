//! A hostile `/dev/shm`: before each run the orchestrator sweeps what dead runs left
//! there, and another local user can put anything in that folder.

use std::path::Path;

use crate::common::*;

/// Symlink loops, a deep tree, thousands of files and a symlink named like a dead run's
/// file that points elsewhere: the run starts at once, removes the dead run's file, and
/// leaves the rest untouched — the sweep never follows nor removes a symlink, so the
/// link and its target stay as they were. (In a private mount namespace
/// with its own `/dev/shm`, so the machine's is never touched.)
#[test]
fn a_hostile_dev_shm_neither_hangs_nor_fools_the_sweep() {
    let dir = scratch("hostile-shm");
    let victim = dir.join("victim.txt");
    std::fs::write(&victim, "not the bench's\n").unwrap();
    let config = config("hw1_step_30kph");
    // iceoryx2's shared default root planted as a link into another user's folder: never
    // used (each run has a private root of its own), so nothing lands there.
    let planted = dir.join("planted");
    std::fs::create_dir_all(&planted).unwrap();
    // A fresh /tmp would hide this checkout if it lies under /tmp (a CI clone there):
    // then the default root cannot be planted, and only that part is left out.
    let hides_checkout = [
        dir.as_path(),
        config.as_path(),
        Path::new(env!("CARGO_BIN_EXE_orchestrator")),
    ]
    .iter()
    .any(|p| p.starts_with("/tmp"));
    let plant = if hides_checkout {
        String::new()
    } else {
        format!(
            "mount -t tmpfs tmpfs /tmp; ln -s {} /tmp/iceoryx2",
            planted.display()
        )
    };
    let script = format!(
        "mount -t tmpfs tmpfs /dev/shm
         {plant}
         ln -s /dev/shm /dev/shm/a; ln -s /dev/shm /dev/shm/b; ln -s a /dev/shm/c
         d=/dev/shm; for i in $(seq 1 64); do d=$d/n; done; mkdir -p $d
         mkdir /dev/shm/many; for i in $(seq 1 5000); do : > /dev/shm/many/f$i; done
         ln -s {victim} /dev/shm/simbench_999999999_dead00_x.data
         : > /dev/shm/simbench_999999999_dead00_y.data
         \"$ORCHESTRATOR\" {config} --out {dir}/run > {dir}/stdout 2> {dir}/stderr
         ls /dev/shm > {dir}/listing
         find /dev/shm -maxdepth 1 -name 'simbench_*' ! -type l > {dir}/bench_files
         test -L /dev/shm/simbench_999999999_dead00_x.data",
        victim = victim.display(),
        config = config.display(),
        dir = dir.display()
    );
    let Some(command) = crate::support::in_private_mounts(&script) else {
        return;
    };
    let finished = crate::support::finish_within(
        command,
        crate::support::RUN_BOUND,
        "a run beside a hostile /dev/shm",
    );
    let stderr = std::fs::read_to_string(dir.join("stderr")).unwrap_or_default();
    assert_eq!(finished.code, Some(0), "{stderr}{}", finished.stderr);
    // The sweep of that /dev/shm took no time to speak of, by the run's own clock.
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("run/summary.json")).unwrap())
            .unwrap();
    let sweep = summary["phases"]["sweep_s"].as_f64().unwrap();
    assert!(sweep < 1.0, "the sweep took {sweep} s");
    let listing = std::fs::read_to_string(dir.join("listing")).unwrap();
    let names: Vec<&str> = listing.lines().collect();
    for kept in ["a", "b", "c", "n", "many"] {
        assert!(names.contains(&kept), "{kept} was removed: {names:?}");
    }
    let bench_files = std::fs::read_to_string(dir.join("bench_files")).unwrap();
    assert_eq!(
        bench_files, "",
        "the dead run's files (and the run's own) are gone"
    );
    assert_eq!(
        std::fs::read_to_string(&victim).unwrap(),
        "not the bench's\n"
    );
    Log::read(&dir.join("run/log.csv"));
    assert_eq!(
        std::fs::read_dir(&planted).unwrap().count(),
        0,
        "files landed in the planted root"
    );
}

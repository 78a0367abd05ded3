//! Components and the orchestrator killed with SIGKILL mid-run.

use std::time::Instant;

use crate::common::*;
use crate::support::*;

/// A long HW1 run (two minutes of simulated time) with a short step timeout.
fn long_hw1(dir: &std::path::Path) -> std::path::PathBuf {
    variant(
        dir,
        "hw1_step_50kph",
        "[run]\nstop_time = 120.0\nstep_timeout = 0.5\n",
    )
}

/// Kills one component of a running HW1 scenario and checks the outcome.
fn kill_and_check(instance: &str) {
    let _machine = crate::support::timed();
    let dir = scratch(&format!("kill-{instance}"));
    let mut run = start(&long_hw1(&dir), &dir.join("run"), &[]);
    let victim = run.component(instance);
    let pid = run.pid();
    let killed = Instant::now();
    send_signal(victim, "KILL");
    let ended = run.wait(killed);
    // Death is seen by the watchdog within a few of its 10 ms ticks.
    assert!(ended.after < PROMPT, "took {:?}", ended.after);
    assert!(
        ended
            .stderr
            .contains(&format!("component '{instance}' died"))
            && ended.stderr.contains("SIGKILL"),
        "{}",
        ended.stderr
    );
    assert_clean_failure(&ended, pid, instance, 1e-3);
    run_ok(&config("hw1_step_30kph"));
}

fn run_ok(config: &std::path::Path) {
    run(config, &[]).assert_ok();
}

#[test]
fn killing_the_plant_stops_the_run_naming_it() {
    kill_and_check("plant");
}

#[test]
fn killing_the_driver_stops_the_run_naming_it() {
    kill_and_check("driver");
}

/// Twenty kills, of each kind of component in turn (plant, controller, sources), each
/// at a random step of an HW4 closed-loop run.
#[test]
fn kill_minus_nine_at_random_steps() {
    let _machine = crate::support::timed();
    let dir = scratch("random-kills");
    let long = variant(
        &dir,
        "hw4_s2",
        "[run]\nstop_time = 600.0\nstep_timeout = 0.5\n",
    );
    let instances = ["plant", "controller", "driver", "road"];
    let mut rng = Rng::new(0x5eed_cafe_f00d_1234);
    for trial in 0..20 {
        let victim = instances[trial % instances.len()];
        let kill_after_rows = 50 + rng.below(20_000) as usize;
        let mut run = start(&long, &dir.join(format!("trial-{trial}")), &[]);
        assert!(
            run.logged_more_than(kill_after_rows, RUN_BOUND),
            "trial {trial}: the run did not log {kill_after_rows} rows within {RUN_BOUND:?}"
        );
        let pid = run.pid();
        let target = component_pid(pid, victim).expect("component process");
        let killed = Instant::now();
        send_signal(target, "KILL");
        let ended = run.wait(killed);
        assert!(
            ended.stderr.contains(&format!("component '{victim}' died")),
            "trial {trial}: {}",
            ended.stderr
        );
        assert!(
            ended.after < PROMPT,
            "trial {trial}: took {:?}",
            ended.after
        );
        assert!(ended.log().rows.len() > kill_after_rows, "trial {trial}");
        assert_clean_failure(&ended, pid, victim, 1e-3);
    }
    run_ok(&config("hw4_s2"));
}

#[test]
fn components_die_with_a_killed_orchestrator_and_the_next_run_sweeps_up() {
    let dir = scratch("kill-orchestrator");
    let mut run = start(&long_hw1(&dir), &dir.join("run"), &[]);
    run.component("plant");
    let pid = run.pid();
    let components: Vec<u32> = children(pid).iter().map(|(p, _)| *p).collect();
    assert_eq!(components.len(), 2, "plant and driver run as processes");
    let out = run.out.clone();
    send_signal(pid, "KILL");
    let ended = run.wait(Instant::now());
    assert_eq!(ended.signal, Some(9));
    let gone = wait_until(RUN_BOUND, || components.iter().all(|p| !alive(*p)));
    assert!(
        gone,
        "components outlived the orchestrator by {RUN_BOUND:?}"
    );
    // The killed run wrote complete rows only (batches of whole rows).
    assert!(!Log::read(&out.join("log.csv")).rows.is_empty());
    // It could not clean up; the next run removes what it left.
    assert!(
        !shared_memory_of(pid).is_empty(),
        "the killed run left nothing to sweep?"
    );
    run_ok(&config("hw1_step_30kph"));
    assert!(
        shared_memory_of(pid).is_empty(),
        "stale shared memory: {:?}",
        shared_memory_of(pid)
    );
}

/// A sweep runs its variants side by side: killing the orchestrator kills them all.
#[test]
fn a_killed_sweep_leaves_no_component_behind() {
    let dir = scratch("kill-sweep");
    let sweep = variant(
        &dir,
        "hw1_step_sweep",
        "[run]\nstop_time = 120.0\nrealtime_factor = 10.0\n",
    );
    let mut command = orchestrator();
    command
        .arg("sweep")
        .arg(&sweep)
        .arg("--out")
        .arg(dir.join("sweep"));
    let run = spawn(command, &dir.join("sweep"));
    let pid = run.pid();
    let started = wait_until(RUN_BOUND, || {
        all_descendants(pid)
            .iter()
            .filter(|(_, cmd)| cmd.contains("--instance"))
            .count()
            >= 2
    });
    assert!(
        started,
        "the sweep's components did not start within {RUN_BOUND:?}"
    );
    let components: Vec<u32> = all_descendants(pid)
        .into_iter()
        .filter(|(_, cmd)| cmd.contains("--instance"))
        .map(|(p, _)| p)
        .collect();
    send_signal(pid, "KILL");
    let _ = run.wait(Instant::now());
    let gone = wait_until(RUN_BOUND, || components.iter().all(|p| !alive(*p)));
    assert!(
        gone,
        "a sweep's component outlived the orchestrator by {RUN_BOUND:?}"
    );
    run_ok(&config("hw1_step_30kph"));
    assert!(
        shared_memory_of(pid).is_empty(),
        "{:?}",
        shared_memory_of(pid)
    );
}

/// Children, grandchildren… of `pid`.
fn all_descendants(pid: u32) -> Vec<(u32, String)> {
    let mut found = Vec::new();
    let mut frontier = vec![pid];
    while let Some(p) = frontier.pop() {
        for (child, cmd) in children(p) {
            frontier.push(child);
            found.push((child, cmd));
        }
    }
    found
}

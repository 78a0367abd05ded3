//! Model Exchange FMUs (`kind = "fmu"`, `interface = "model-exchange"`), integrated by
//! the bench, against FMPy's Model Exchange simulation (pinned in
//! tests/python/requirements.txt, in target/python-venv) and against closed forms:
//!
//! * BouncingBall, FMI 2 and 3, dopri5 and rk4: every bounce (a state event) within
//!   [`BOUNCE_TIME`] of FMPy's (CVode, rtol 1e-10) and of the closed form, the speed after
//!   it within [`BOUNCE_SPEED`], the height at every communication point within
//!   [`HEIGHT`].
//! * Dahlquist (x' = −k x, x(0) = 1, k = 1) against x(t) = e^(−t) over 10 s at h = 0.1 s:
//!   each solver within its stated error.
//! * Van der Pol (our own FMI 2 ME-only FMU, tests/common/fmus/van_der_pol.c), dopri5
//!   and rk4, x0 and x1 at every output point within [`VAN_DER_POL`] of FMPy's.
//! * Stair (time events each second, the end asked for at 9 s): the counter steps at the
//!   right communication points, the run ends cleanly with the t = 9 s row, exit 0.
//!
//! Each run goes both ways, in its own process and `--in-process`: the logs are the same
//! bytes. Wrong settings are config errors at their key.

mod common;

use std::path::Path;

use common::fmu::{assert_refused, fixture, fmpy_model_exchange as fmpy, run_ok, HOSTINGS};
use common::{scratch, write, Log};

/// The largest difference of a bounce time from FMPy's and from the closed form [s]:
/// the bench locates each to 1e-10 s; FMPy's CVode at rtol 1e-10 is within 6e-9 s.
const BOUNCE_TIME: f64 = 2e-8;
/// The largest difference of the speed just after a bounce from FMPy's [m/s]: g times
/// the difference in bounce time, and CVode's own error.
const BOUNCE_SPEED: f64 = 2e-7;
/// The largest difference of the height at a communication point from FMPy's [m].
const HEIGHT: f64 = 1e-8;
/// BouncingBall's gravity and coefficient of restitution (its start values).
const G: f64 = 9.81;
const E: f64 = 0.7;

/// Runs `fmu` as Model Exchange with `settings`, in its own process and in-process;
/// checks that both logs are the same bytes and returns one, with stdout.
fn run_both(dir: &Path, name: &str, fmu: &Path, run: &str, settings: &str) -> (Log, String) {
    let config = write(
        dir,
        &format!("{name}.toml"),
        &format!(
            "[run]\n{run}\n[components.m]\nkind = \"fmu\"\nfmu = {:?}\ninterface = \"model-exchange\"\n{settings}\n",
            fmu.display().to_string()
        ),
    );
    let mut logs = Vec::new();
    let mut stdout = String::new();
    for hosting in HOSTINGS {
        let out = dir.join(format!("{name}-{}", hosting.len()));
        let output = run_ok(&config, &out, hosting, name);
        stdout = String::from_utf8_lossy(&output.stdout).into_owned();
        logs.push(std::fs::read(out.join("log.csv")).expect("log"));
    }
    assert!(
        logs[0] == logs[1],
        "{name}: the logs in a process and in-process differ"
    );
    (
        Log::read(&dir.join(format!("{name}-0")).join("log.csv")),
        stdout,
    )
}

/// The bounces in a log of h and v: at a step where v jumps up, the bounce time and the
/// speed just after it. Between bounces the ball falls freely (exactly, for RK4 and
/// dopri5), so from v before and after the step and v⁺ = −e·v⁻ the bounce is at
/// t_b = (v_{k+1} + e v_k + e g t_k + g t_{k+1}) / (g (1 + e)).
fn bounces(time: &[f64], v: &[f64]) -> Vec<(f64, f64)> {
    let mut found = Vec::new();
    for k in 0..time.len() - 1 {
        let (t0, t1, v0, v1) = (time[k], time[k + 1], v[k], v[k + 1]);
        if v1 > v0 && v1 != 0.0 {
            let t_b = (v1 + E * v0 + E * G * t0 + G * t1) / (G * (1.0 + E));
            found.push((t_b, v1 + G * (t1 - t_b)));
        }
    }
    found
}

/// The closed form: dropped from 1 m, bounces at t_1 = sqrt(2/g), then after each bounce
/// n a flight of 2 v_n / g with v_n = e^n g t_1, until v_n < 0.1 m/s.
fn closed_form_bounces() -> Vec<(f64, f64)> {
    let t1 = (2.0 / G).sqrt();
    let mut v = E * G * t1;
    let mut t = t1;
    let mut found = Vec::new();
    while v >= 0.1 {
        found.push((t, v));
        t += 2.0 * v / G;
        v *= E;
    }
    found
}

#[test]
fn bouncing_ball_bounces_where_fmpy_and_the_closed_form_say_fmi_2_and_3() {
    let dir = scratch("fmu-me-ball");
    let closed = closed_form_bounces();
    for version in ["fmi2", "fmi3"] {
        let peer = fmpy(&dir, &fixture(version, "BouncingBall"), 3.0, 0.01);
        // FMPy's events: two rows of one time; the stop (v = 0 after it) is not a bounce.
        let peer_bounces: Vec<(f64, f64)> = (1..peer.len())
            .filter(|&i| peer[i][0] == peer[i - 1][0] && peer[i][2] != 0.0)
            .map(|i| (peer[i][0], peer[i][2]))
            .collect();
        assert_eq!(
            peer_bounces.len(),
            closed.len(),
            "{version}: FMPy's bounces"
        );
        for (solver, settings) in [("dopri5", ""), ("rk4", "solver = \"rk4\"")] {
            let name = format!("{version}-{solver}");
            let (log, _) = run_both(
                &dir,
                &name,
                &fixture(version, "BouncingBall"),
                "stop_time = 3.0\nstep_size = 0.01",
                settings,
            );
            let (time, h, v) = (log.column("time"), log.column("m.h"), log.column("m.v"));
            let found = bounces(&time, &v);
            assert_eq!(found.len(), closed.len(), "{name}: bounces {found:?}");
            for (n, ((t, speed), (t_peer, speed_peer))) in
                found.iter().zip(&peer_bounces).enumerate()
            {
                let (t_closed, speed_closed) = closed[n];
                assert!(
                    (t - t_peer).abs() <= BOUNCE_TIME && (t - t_closed).abs() <= BOUNCE_TIME,
                    "{name}: bounce {n} at {t} s, FMPy {t_peer} s, closed form {t_closed} s"
                );
                assert!(
                    (speed - speed_peer).abs() <= BOUNCE_SPEED
                        && (speed - speed_closed).abs() <= BOUNCE_SPEED,
                    "{name}: bounce {n} speed {speed}, FMPy {speed_peer}, closed form {speed_closed}"
                );
            }
            // The heights at the communication points (FMPy's rows there, not its
            // event rows).
            let mut compared = 0;
            for row in &peer {
                let k = (row[0] / 0.01).round() as usize;
                if (row[0] - time[k]).abs() < 1e-12 && peer_time_unique(&peer, row[0]) {
                    assert!(
                        (h[k] - row[1]).abs() <= HEIGHT,
                        "{name}: h at {} s: {} vs FMPy {}",
                        row[0],
                        h[k],
                        row[1]
                    );
                    compared += 1;
                }
            }
            assert!(compared >= 290, "{name}: {compared} heights compared");
        }
    }
}

fn peer_time_unique(peer: &[Vec<f64>], t: f64) -> bool {
    peer.iter().filter(|row| row[0] == t).count() == 1
}

#[test]
fn dahlquist_follows_its_closed_form_with_each_solver() {
    let dir = scratch("fmu-me-dahlquist");
    // The largest |x − e^(−t)| over 10 s at h = 0.1 s, as measured, with a margin.
    let cases = [
        ("rk4", "solver = \"rk4\"", 5e-7),
        ("rk4x10", "solver = \"rk4\"\nsubsteps = 10", 5e-11),
        ("euler", "solver = \"euler\"\nsubsteps = 10", 2e-3),
        ("dopri5", "", 2e-9),
        ("dopri5-tight", "rtol = 1e-10\natol = 1e-12", 1e-11),
    ];
    for version in ["fmi2", "fmi3"] {
        for (solver, settings, bound) in cases {
            let name = format!("{version}-{solver}");
            let (log, _) = run_both(
                &dir,
                &name,
                &fixture(version, "Dahlquist"),
                "stop_time = 10.0\nstep_size = 0.1",
                settings,
            );
            let error = log
                .column("time")
                .iter()
                .zip(log.column("m.x"))
                .map(|(t, x)| (x - (-t).exp()).abs())
                .fold(0.0, f64::max);
            assert!(error <= bound, "{name}: error {error:e} > {bound:e}");
            assert_eq!(log.rows.len(), 101, "{name}");
        }
    }
}

/// The largest difference of Van der Pol's x0 or x1 from FMPy's at an output point over
/// 20 s. FMPy's CVode at rtol 1e-10 is within 1.3e-7 of the bench (as measured) and is
/// the larger error: the bench's dopri5 at rtol 1e-10 and rk4 at h = 1 ms agree with each
/// other to 5e-11. 1e-6 leaves a margin for CVode; a mu of 1.01 instead of 1 is off by 0.1.
const VAN_DER_POL: f64 = 1e-6;
/// The largest difference of the bench's two solvers from each other there (measured
/// 4.3e-11).
const VAN_DER_POL_SOLVERS: f64 = 1e-9;

/// Van der Pol (an FMU of our own making, FMI 2.0 Model Exchange only, mu = 1, x0 = 2,
/// x1 = 0) over 20 s at 10 ms: dopri5 with tight tolerances and rk4 with 10 substeps
/// follow FMPy's Model Exchange simulation within [`VAN_DER_POL`], and the same check
/// fails a run with mu = 1.01.
#[test]
fn van_der_pol_follows_fmpys_model_exchange_simulation() {
    let dir = scratch("fmu-me-van-der-pol");
    let fmu = common::fmu::van_der_pol(&dir);
    let peer = fmpy(&dir, &fmu, 20.0, 0.01);
    assert_eq!(
        peer.len(),
        2001,
        "FMPy's rows (no events, one at each point)"
    );
    // The largest difference of x0 or x1 from `reference`'s at the same times.
    let deviation = |log: &Log, reference: &[Vec<f64>]| -> f64 {
        let (time, x0, x1) = (log.column("time"), log.column("m.x0"), log.column("m.x1"));
        assert_eq!(time.len(), reference.len(), "rows");
        let mut largest: f64 = 0.0;
        for (k, row) in reference.iter().enumerate() {
            assert!((time[k] - row[0]).abs() < 1e-9, "{} vs {}", time[k], row[0]);
            largest = largest
                .max((x0[k] - row[1]).abs())
                .max((x1[k] - row[2]).abs());
        }
        largest
    };
    let rows = |log: &Log| -> Vec<Vec<f64>> {
        let (time, x0, x1) = (log.column("time"), log.column("m.x0"), log.column("m.x1"));
        (0..time.len())
            .map(|k| vec![time[k], x0[k], x1[k]])
            .collect()
    };
    let run = "stop_time = 20.0\nstep_size = 0.01";
    let tight = "rtol = 1e-10\natol = 1e-12";
    let (dopri5, _) = run_both(&dir, "dopri5", &fmu, run, tight);
    let (rk4, _) = run_both(&dir, "rk4", &fmu, run, "solver = \"rk4\"\nsubsteps = 10");
    for (solver, log) in [("dopri5", &dopri5), ("rk4", &rk4)] {
        let d = deviation(log, &peer);
        assert!(
            d <= VAN_DER_POL,
            "{solver}: {d:e} from FMPy's, more than {VAN_DER_POL:e}"
        );
    }
    let d = deviation(&rk4, &rows(&dopri5));
    assert!(d <= VAN_DER_POL_SOLVERS, "rk4 is {d:e} from dopri5");
    // A wrong mu is caught: far outside the bound.
    let (wrong, _) = run_both(&dir, "mu", &fmu, run, &format!("{tight}\nmu = 1.01"));
    let d = deviation(&wrong, &peer);
    assert!(
        d > 1000.0 * VAN_DER_POL,
        "mu = 1.01 is only {d:e} from FMPy's mu = 1"
    );
}

#[test]
fn stair_steps_at_its_time_events_and_ends_cleanly_at_9_s() {
    let dir = scratch("fmu-me-stair");
    for version in ["fmi2", "fmi3"] {
        let (log, stdout) = run_both(
            &dir,
            version,
            &fixture(version, "Stair"),
            "stop_time = 10.0\nstep_size = 0.2",
            "",
        );
        let (time, counter) = (log.column("time"), log.column("m.counter"));
        // The row of t = 9 s is the last; at each whole second the counter has stepped
        // (the outputs at t_{k+1} are after the events there), as in the reference.
        assert_eq!(*time.last().unwrap(), 9.0, "{version}: {stdout}");
        for (t, c) in time.iter().zip(&counter) {
            assert_eq!(*c, (t + 1e-9).floor() + 1.0, "{version}: counter at {t} s");
        }
        assert!(stdout.contains("46 of 51"), "{version}: {stdout}");
        // FMPy's ME result, after the events (the second of two rows at a time): the
        // same counter at every point up to 8.8 s; at 9 s it records only the value
        // before the event that ends the simulation (9).
        let mut peer = fmpy(&dir, &fixture(version, "Stair"), 10.0, 0.2);
        peer.dedup_by(|later, earlier| {
            let same = later[0] == earlier[0];
            if same {
                earlier.clone_from(later);
            }
            same
        });
        assert_eq!(peer.len(), time.len(), "{version}: FMPy's rows");
        for (row, (t, c)) in peer
            .iter()
            .zip(time.iter().zip(&counter))
            .take(time.len() - 1)
        {
            assert!((row[0] - t).abs() < 1e-12, "{version}: {} vs {t}", row[0]);
            assert_eq!(row[1], *c, "{version} at {t} s");
        }
        assert_eq!(peer.last().unwrap()[1], 9.0);
    }
}

#[test]
fn model_exchange_settings_are_checked_at_their_keys() {
    let dir = scratch("fmu-me-settings");
    let ball = fixture("fmi3", "BouncingBall").display().to_string();
    let crashing = common::misbehaving_fmu::build(&dir).display().to_string();
    let config = |fmu: &str, lines: &str| {
        format!("[run]\nstop_time = 1.0\n[components.m]\nkind = \"fmu\"\nfmu = {fmu:?}\n{lines}\n")
    };
    let cases = [
        (
            "interface",
            config(&ball, "interface = \"modelexchange\""),
            "components.m.interface",
            "is not one of: co-simulation, model-exchange",
        ),
        (
            "no-me",
            config(&crashing, "interface = \"model-exchange\""),
            "components.m.interface",
            "has no Model Exchange interface (it has: Co-Simulation)",
        ),
        (
            "cs-solver",
            config(&ball, "solver = \"rk4\""),
            "components.m.solver",
            "runs as Co-Simulation",
        ),
        (
            "solver",
            config(&ball, "interface = \"model-exchange\"\nsolver = \"rk45\""),
            "components.m.solver",
            "is not one of: dopri5, rk4, euler",
        ),
        (
            "rtol",
            config(&ball, "interface = \"model-exchange\"\nrtol = 2"),
            "components.m.rtol",
            "must be from 1e-14 to 1e-1, not 2",
        ),
        (
            "substeps",
            config(
                &ball,
                "interface = \"model-exchange\"\nsolver = \"rk4\"\nsubsteps = 0",
            ),
            "components.m.substeps",
            "must be a whole number from 1 to 10000",
        ),
        (
            "substeps-dopri5",
            config(&ball, "interface = \"model-exchange\"\nsubsteps = 4"),
            "components.m.substeps",
            "substeps is for the fixed-step solvers",
        ),
        (
            "atol-rk4",
            config(
                &ball,
                "interface = \"model-exchange\"\nsolver = \"euler\"\natol = 1e-6",
            ),
            "components.m.atol",
            "atol is for the adaptive solver dopri5",
        ),
    ];
    for (name, text, key, expected) in cases {
        assert_refused(&dir, name, &text, &[expected, key]);
    }
}

#[test]
fn inputs_reach_a_model_exchange_fmu_continuous_ones_held_discrete_ones_as_events() {
    let dir = scratch("fmu-me-inputs");
    for version in ["fmi2", "fmi3"] {
        let config = write(
            &dir,
            &format!("{version}.toml"),
            &format!(
                r#"connections = [
    "road.mu -> m.Float64_continuous_input",
    "road.mu -> m.Float64_discrete_input",
    "road.mu -> m.Int32_input",
]
[run]
stop_time = 0.01
step_size = 0.001
[components.m]
kind = "fmu"
fmu = {:?}
interface = "model-exchange"
[components.road]
kind = "road_friction"
form = "table"
table = [[0, 1], [0.004, 5]]
"#,
                fixture(version, "Feedthrough").display().to_string()
            ),
        );
        let mut logs = Vec::new();
        for hosting in HOSTINGS {
            let out = dir.join(format!("{version}-{}", hosting.len()));
            run_ok(&config, &out, hosting, version);
            logs.push(std::fs::read(out.join("log.csv")).expect("log"));
            let log = Log::read(&out.join("log.csv"));
            let mu = log.column("road.mu");
            for name in [
                "m.Float64_continuous_output",
                "m.Float64_discrete_output",
                "m.Int32_output",
            ] {
                // Held over the step: the output of t_{k+1} is the input of t_k.
                let column = log.column(name);
                for k in 0..mu.len() - 1 {
                    assert_eq!(column[k + 1], mu[k], "{version} {name} at row {}", k + 1);
                }
            }
        }
        assert!(logs[0] == logs[1], "{version}: the logs differ");
    }
}

//! The command line's habits: the printed run summary, version, suggestions for typos,
//! help, completions, error messages that name their paths, and `clean`.

mod common;

use common::*;
use std::path::Path;

/// The printed summary shows calculated parameters in the sheets' units, short;
/// `summary.json` keeps the SI numbers.
#[test]
fn summary_prints_calculated_parameters_with_units() {
    let r = run(&config("hw4_s1"), &["--set", "run.stop_time=0.1"]);
    r.assert_ok();
    let out = r.stdout();
    let plant = out
        .lines()
        .find(|l| l.starts_with("plant") && l.contains("K_us"))
        .unwrap_or_else(|| panic!("no calculated line:\n{out}"));
    assert!(plant.contains("K_us = 1.4733 deg/g"), "{plant}");
    assert!(plant.contains("F_zf = 7502.9 N"), "{plant}");
    let summary = r.summary();
    let k = summary["components"][0]["calculated_parameters"]["K_us"]
        .as_f64()
        .expect("K_us in summary.json");
    assert!((k - 0.0026220548239222928).abs() < 1e-15, "{k}");
    assert!(summary["components"][0].get("units").is_none());
}

/// `summary.json` gives the wall time of each phase of a run, so that a slow start-up
/// shows where it waited; they add up to no more than the process's own lifetime.
#[test]
fn the_summary_times_each_phase_of_a_run() {
    for hosting in [&[][..], &["--in-process"][..]] {
        let started = std::time::Instant::now();
        let mut args = vec!["--set", "run.stop_time=0.2"];
        args.extend_from_slice(hosting);
        let r = run(&config("hw1_step_50kph"), &args);
        let lifetime = started.elapsed().as_secs_f64();
        r.assert_ok();
        let phases = r.summary()["phases"].clone();
        let names = [
            "validation_s",
            "unpack_s",
            "sweep_s",
            "services_s",
            "spawn_s",
            "handshake_s",
            "stepping_s",
            "shutdown_s",
            "results_s",
        ];
        let mut total = 0.0;
        for name in names {
            let t = phases[name]
                .as_f64()
                .unwrap_or_else(|| panic!("{hosting:?}: no phase {name}: {phases}"));
            assert!(t >= 0.0, "{hosting:?}: {name} = {t}");
            total += t;
        }
        assert!(
            total <= lifetime,
            "{hosting:?}: {total} s of phases in {lifetime} s"
        );
        assert!(phases["stepping_s"].as_f64().unwrap() > 0.0, "{phases}");
        assert!(phases["validation_s"].as_f64().unwrap() > 0.0, "{phases}");
        let processes = hosting.is_empty();
        for name in ["services_s", "handshake_s"] {
            let t = phases[name].as_f64().unwrap();
            assert_eq!(t > 0.0, processes, "{hosting:?}: {name} = {t}");
        }
    }
}

#[test]
fn version_is_printed() {
    let out = succeed(orchestrator().arg("--version"));
    let text = String::from_utf8_lossy(&out.stdout);
    // The commit the binary was built from (orchestrator/build.rs), as git says it now,
    // or as the build was told.
    let given = std::env::var("BENCH_GIT_COMMIT")
        .ok()
        .filter(|c| !c.is_empty());
    let commit = given.unwrap_or_else(|| {
        std::process::Command::new("git")
            .args(["rev-parse", "--short", "HEAD"])
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .output()
            .ok()
            .filter(|o| o.status.success())
            .map_or_else(
                || "unknown".to_string(),
                |o| String::from_utf8_lossy(&o.stdout).trim().to_string(),
            )
    });
    assert_eq!(
        text.trim(),
        format!(
            "orchestrator {} (commit {commit})",
            env!("CARGO_PKG_VERSION")
        )
    );
}

/// `run` is the default command, so a mistyped subcommand used to be read as a config
/// path; it is named as a subcommand, with the nearest one.
#[test]
fn a_mistyped_subcommand_is_suggested() {
    for (typed, meant) in [("chek", "check"), ("anlyze", "analyze"), ("swep", "sweep")] {
        let out = orchestrator()
            .args([typed, "configs/hw4_s1.toml"])
            .bounded_output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{stderr}");
        assert!(
            stderr.contains(&format!("unrecognized subcommand '{typed}'"))
                && stderr.contains(&format!("did you mean '{meant}'?")),
            "{stderr}"
        );
        assert!(!stderr.contains("cannot be used with"), "{stderr}");
    }
    let out = orchestrator().arg("xyzzy").bounded_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("the subcommands are run, check"),
        "{stderr}"
    );
    let out = orchestrator().arg("hw4_s1").bounded_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("tip: a config is named by its path: orchestrator configs/hw4_s1.toml"),
        "{stderr}"
    );
    // A config path still runs as before (here, one that does not exist).
    let out = orchestrator()
        .arg("configs/nope.toml")
        .bounded_output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(!stderr.contains("subcommand"), "{stderr}");
}

#[test]
fn completions_for_each_shell() {
    for (shell, marker) in [
        ("bash", "complete -F _orchestrator"),
        ("zsh", "#compdef orchestrator"),
        ("fish", "complete -c orchestrator"),
    ] {
        let out = succeed(orchestrator().args(["completions", shell]));
        let text = String::from_utf8_lossy(&out.stdout);
        assert!(text.contains(marker), "{shell}:\n{text}");
        assert!(text.contains("check-component"), "{shell}");
        assert!(!text.contains("bench-worker"), "{shell}: a hidden command");
    }
    let out = orchestrator()
        .args(["completions", "tcsh"])
        .bounded_output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
}

/// An I/O error names the path it was about. Here the run folder's path is so long that
/// `summary.json` and `log.csv` fit under PATH_MAX but a component's record does not.
#[test]
fn a_results_error_names_its_path() {
    let mut out = scratch("long_path");
    let record = "/components/plant.inputs.toml".len();
    let target = 4096 - record + 2; // over PATH_MAX (4096 with its NUL) by a few bytes
    while out.as_os_str().len() + 201 < target {
        out = out.join("d".repeat(200));
    }
    let last = target - out.as_os_str().len() - 1;
    out = out.join("e".repeat(last));
    assert!(out.as_os_str().len() + "/summary.json".len() < 4096);
    let output = orchestrator()
        .arg(config("hw1_step_50kph"))
        .args(["--in-process", "--set", "run.stop_time=0.01", "--out"])
        .arg(&out)
        .bounded_output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(3), "{stderr}");
    assert!(
        stderr.contains("before the start: ") && stderr.contains("components/plant.inputs.toml: "),
        "{stderr}"
    );
}

/// `script` runs a command on a pseudo-terminal (util-linux, in every Debian).
fn on_a_terminal(args: &[&str], ci: bool) -> String {
    let exe = env!("CARGO_BIN_EXE_orchestrator");
    let command = std::iter::once(exe)
        .chain(args.iter().copied())
        .map(|a| format!("'{a}'"))
        .collect::<Vec<_>>()
        .join(" ");
    let mut script = std::process::Command::new("script");
    script
        .args(["-qec", &command, "/dev/null"])
        .current_dir(repo());
    if ci {
        script.env("CI", "true");
    } else {
        script.env_remove("CI");
    }
    let out = script.bounded_output().expect("script (util-linux) runs");
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// A single run shows a progress bar on a terminal, cleared before the summary; none
/// when piped or in CI; the log is the same either way.
#[test]
fn a_run_shows_progress_on_a_terminal_only() {
    let dir = scratch("progress");
    let (shown, piped) = (dir.join("shown"), dir.join("piped"));
    let text = on_a_terminal(
        &["configs/hw4_s1.toml", "--out", shown.to_str().unwrap()],
        false,
    );
    assert!(text.contains("/10000 steps"), "{text}");
    assert!(text.contains("scenario   hw4_s1"), "{text}");
    let ci = on_a_terminal(
        &[
            "configs/hw4_s1.toml",
            "--force",
            "--out",
            shown.to_str().unwrap(),
        ],
        true,
    );
    assert!(!ci.contains("/10000 steps"), "{ci}");
    assert!(ci.contains("scenario   hw4_s1"), "{ci}");
    let out = orchestrator()
        .args(["configs/hw4_s1.toml", "--out"])
        .arg(&piped)
        .bounded_output()
        .unwrap();
    assert!(!String::from_utf8_lossy(&out.stderr).contains("/10000 steps"));
    assert_eq!(
        std::fs::read(shown.join("log.csv")).unwrap(),
        std::fs::read(piped.join("log.csv")).unwrap()
    );
}

/// `clean` removes the bench's results folders beyond the newest N of each scenario, and
/// nothing else: not a folder without a summary, not what a symbolic link points to.
#[test]
fn clean_removes_old_run_folders_only() {
    let dir = scratch("clean");
    let runs = dir.join("runs");
    let make = |path: &Path, age_s: u64| {
        std::fs::create_dir_all(path.join("components")).unwrap();
        std::fs::write(path.join("log.csv"), vec![b'1'; 1000]).unwrap();
        let summary = path.join("summary.json");
        std::fs::write(&summary, "{\"status\": \"completed\"}").unwrap();
        let time = std::time::SystemTime::now() - std::time::Duration::from_secs(age_s);
        std::fs::File::options()
            .write(true)
            .open(&summary)
            .unwrap()
            .set_modified(time)
            .unwrap();
    };
    let a = runs.join("hw4_s1");
    make(&a.join("20261201-000000-1"), 300);
    make(&a.join("20261202-000000-2"), 200);
    make(&a.join("20261203-000000-3"), 100);
    make(&runs.join("hw1_step_50kph/20261201-000000-4"), 50);
    // A folder the bench did not make, and a link to a run outside runs/.
    std::fs::create_dir_all(runs.join("mine")).unwrap();
    std::fs::write(runs.join("mine/notes.txt"), "keep me").unwrap();
    let outside = dir.join("outside/20261201-000000-5");
    make(&outside, 400);
    std::os::unix::fs::symlink(dir.join("outside"), runs.join("linked")).unwrap();
    std::os::unix::fs::symlink(&outside, a.join("20261130-000000-6")).unwrap();

    let dry = succeed(
        orchestrator()
            .arg("clean")
            .arg(&runs)
            .args(["--keep", "1", "--dry-run"]),
    );
    let text = String::from_utf8_lossy(&dry.stdout);
    assert!(text.contains("would remove 2 results folders"), "{text}");
    assert!(a.join("20261201-000000-1").exists());

    let done = succeed(orchestrator().arg("clean").arg(&runs).args(["--keep", "1"]));
    let text = String::from_utf8_lossy(&done.stdout);
    assert!(
        text.contains("20261201-000000-1 (") && text.contains("20261202-000000-2 ("),
        "{text}"
    );
    assert!(
        text.contains("removed 2 results folders, freed 2.0 kB"),
        "{text}"
    );
    assert!(!a.join("20261201-000000-1").exists());
    assert!(!a.join("20261202-000000-2").exists());
    assert!(a.join("20261203-000000-3/summary.json").exists());
    assert!(runs.join("hw1_step_50kph/20261201-000000-4").exists());
    assert!(runs.join("mine/notes.txt").exists());
    assert!(outside.join("summary.json").exists());
    assert!(std::fs::symlink_metadata(a.join("20261130-000000-6")).is_ok());

    // Without --keep: every results folder; the emptied scenario folders go too (not
    // hw4_s1's, which holds the link).
    succeed(orchestrator().arg("clean").arg(&runs));
    let left: Vec<_> = std::fs::read_dir(&a)
        .unwrap()
        .flatten()
        .map(|e| e.file_name())
        .collect();
    assert_eq!(left, ["20261130-000000-6"]);
    assert!(!runs.join("hw1_step_50kph").exists() && runs.join("mine").exists());
    assert!(outside.join("summary.json").exists());
}

/// `describe --units` lists the closed list of units, as text and JSON.
#[test]
fn describe_lists_the_units() {
    let out = succeed(orchestrator().args(["describe", "--units"]));
    let text = String::from_utf8_lossy(&out.stdout);
    let row = |unit: &str| {
        text.lines()
            .find(|l| l.split_whitespace().next() == Some(unit))
            .unwrap_or_else(|| panic!("no row {unit}:\n{text}"))
            .split_whitespace()
            .collect::<Vec<_>>()
    };
    assert_eq!(row("deg/g")[1], "rad/(m/s^2)");
    assert_eq!(row("deg/g")[3], "_deg_per_g");
    assert_eq!(row("km/h"), ["km/h", "m/s", "0.2777777777777778", "_kph"]);
    assert_eq!(row("N")[3], "-");
    let out = succeed(orchestrator().args(["describe", "--units", "--json"]));
    let list: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let kph = list
        .as_array()
        .unwrap()
        .iter()
        .find(|u| u["unit"] == "km/h")
        .unwrap();
    assert_eq!(kph["factor"].as_f64(), Some(1.0 / 3.6));
    assert_eq!(kph["key_suffixes"][0], "_kph");
    let out = orchestrator()
        .args(["describe", "--units", "plant"])
        .bounded_output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
}

/// The SI value of `v_x` a run was given, from its parameter record.
fn v_x_given(dir: &Path) -> f64 {
    let text = std::fs::read_to_string(dir.join("components/plant.params.toml")).unwrap();
    let table: toml::Table = toml::from_str(&text).unwrap();
    table["v_x"].as_float().unwrap()
}

/// A later file's value of a parameter replaces its base's in any spelling; in one file,
/// two spellings stay an error.
#[test]
fn a_later_file_replaces_a_bases_parameter_in_any_spelling() {
    let dir = scratch("spelling");
    // hw1_step_50kph sets v_x_kph = 50.
    let over = variant(
        &dir,
        "hw1_step_50kph",
        "[components.plant]\nv_x = { value = 100, unit = \"km/h\" }\n[run]\nstop_time = 0.01\n",
    );
    let r = run(&over, &["--in-process"]);
    assert_eq!(r.code(), Some(0), "{}", r.stderr());
    assert!((v_x_given(&r.dir) - 100.0 / 3.6).abs() < 1e-12);
    // --set comes after every file, in any spelling too.
    let r = run(
        &over,
        &["--in-process", "--set", "components.plant.v_x_kph=30"],
    );
    assert_eq!(r.code(), Some(0), "{}", r.stderr());
    assert!((v_x_given(&r.dir) - 30.0 / 3.6).abs() < 1e-12);
    // A base's spelling does not win over the file that extends it, whatever the order
    // of the merged keys: the top file sets v_x_kph again over a middle file's v_x.
    let top = write(
        &dir,
        "top.toml",
        &format!(
            "extends = {:?}\n[components.plant]\nv_x_kph = 40\n",
            over.display().to_string()
        ),
    );
    let r = run(&top, &["--in-process"]);
    assert_eq!(r.code(), Some(0), "{}", r.stderr());
    assert!((v_x_given(&r.dir) - 40.0 / 3.6).abs() < 1e-12);
    // One file, two spellings: an error with file:line:col.
    let twice = variant(
        &dir,
        "hw1_step_50kph",
        "[components.plant]\nv_x = 10\nv_x_kph = 36\n",
    );
    let out = orchestrator()
        .arg("check")
        .arg(&twice)
        .bounded_output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("hw1_step_50kph_variant.toml:3:1: key 'components.plant.v_x': parameter 'v_x' is set twice"),
        "{stderr}"
    );
}

/// HW1's l_f design with a second car that takes the designed l_f from the plant's
/// calculated parameters, and `extra` under the twin.
fn twin(dir: &Path, extra: &str) -> std::path::PathBuf {
    variant(
        dir,
        "hw1_lf_us2",
        &format!(
            "connections = [\"driver.delta_f -> twin.delta_f\"]\n[run]\nstop_time = 0.1\n\
             [components.twin]\nkind = \"linear_bicycle\"\nparameters_from = \"plant\"\n\
             design = \"none\"\n{extra}\n"
        ),
    )
}

/// A parameter written `"<component>.<variable>"` takes another component's calculated
/// parameter (or parameter), after that component's set-up.
#[test]
fn a_parameter_takes_another_components_calculated_parameter() {
    let dir = scratch("calculated_from");
    let r = run(&twin(&dir, "l_f = \"plant.l_f_used\""), &["--in-process"]);
    assert_eq!(r.code(), Some(0), "{}{}", r.stdout(), r.stderr());
    let summary = r.summary();
    let calculated = |i: usize, name: &str| {
        summary["components"][i]["calculated_parameters"][name]
            .as_f64()
            .unwrap()
    };
    assert_eq!(summary["components"][2]["name"], "twin");
    // The twin was given the designed l_f, so its understeer gradient is the target.
    assert_eq!(calculated(2, "l_f_used"), calculated(0, "l_f_used"));
    assert!((calculated(2, "K_us") - calculated(0, "K_us")).abs() < 1e-18);
    let text = std::fs::read_to_string(r.dir.join("components/twin.params.toml")).unwrap();
    let table: toml::Table = toml::from_str(&text).unwrap();
    assert_eq!(table["l_f"].as_float(), Some(calculated(0, "l_f_used")));

    for (extra, expected) in [
        (
            "l_f = \"plant.K_us\"",
            "plant.K_us is in rad/(m/s^2), 'l_f' in m: a parameter takes one of the same unit",
        ),
        ("l_f = \"lead.l_f_used\"", "no component 'lead'"),
        (
            "l_f = \"plant.l_f_usd\"",
            "'plant' has no real parameter or calculated parameter 'l_f_usd' (it has: m, I_z",
        ),
        (
            "l_f = \"twin.l_f_used\"",
            "cannot take another parameter of its own component",
        ),
        (
            "l_f = \"l_f_used\"",
            "or another component's (calculated) parameter as",
        ),
        ("l_f_m = \"plant.l_f_used\"", "without a unit suffix"),
    ] {
        let config = twin(&dir, extra);
        let out = orchestrator()
            .arg("check")
            .arg(&config)
            .bounded_output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{extra}: {stderr}");
        assert!(
            stderr.contains("hw1_lf_us2_variant.toml:") && stderr.contains(expected),
            "{extra}: {stderr}"
        );
        assert!(!stderr.contains("panicked"), "{stderr}");
    }
    // Two components that take from each other.
    let config = twin(&dir, "l_f = \"plant.l_f_used\"\n[components.driver]\n");
    let cycle = write(
        &dir,
        "cycle.toml",
        &format!(
            "extends = {:?}\n[components.plant]\nC_r = \"twin.C_r_used\"\n",
            config.display().to_string()
        ),
    );
    let out = orchestrator()
        .arg("check")
        .arg(&cycle)
        .bounded_output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("(a cycle)"), "{stderr}");
}

/// The time of a run folder's last logged row.
fn last_time(dir: &Path) -> f64 {
    Log::read(&dir.join("log.csv")).last("time")
}

/// `--set` reaches every scenario `sweep`, `test`, `phase-plane` and `report` load: the
/// base config before a variant's own overrides (so the variant's value wins), each
/// config of a campaign, each section of a report.
#[test]
fn set_reaches_every_command_that_loads_a_scenario() {
    let dir = scratch("set-everywhere");
    // 0.1 s ends before the step the settling verdict judges: it is switched off.
    let stop = [
        "--set",
        "run.stop_time=0.1",
        "--set",
        "verdicts.yaw_rate_settles.enabled=false",
    ];
    // sweep: the variants' own speeds win over the command line's.
    let sweep = dir.join("sweep");
    succeed(
        orchestrator()
            .arg("sweep")
            .arg(config("hw1_step_sweep"))
            .args(["--in-process", "--set", "components.plant.v_x_kph=99"])
            .args(stop)
            .arg("--out")
            .arg(&sweep),
    );
    for kph in [30.0, 50.0, 70.0] {
        let variant = sweep.join(format!("v_x_kph={kph}"));
        assert!((last_time(&variant) - 0.1).abs() < 1e-9, "{kph}");
        assert!((v_x_given(&variant) - kph / 3.6).abs() < 1e-9, "{kph}");
    }
    // test: each config.
    let test = dir.join("test");
    succeed(
        orchestrator()
            .arg("test")
            .arg(config("hw1_step_30kph"))
            .arg(config("hw1_step_70kph"))
            .args(["--in-process", "--set", "components.plant.v_x_kph=40"])
            .args(stop)
            .arg("--out")
            .arg(&test),
    );
    let results: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(test.join("results.json")).unwrap()).unwrap();
    let cases = results["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 2, "{results}");
    for case in cases {
        let run = test.join(case["run_dir"].as_str().unwrap());
        assert!((last_time(&run) - 0.1).abs() < 1e-9, "{}", run.display());
        assert!(
            (v_x_given(&run) - 40.0 / 3.6).abs() < 1e-9,
            "{}",
            run.display()
        );
    }
    // phase-plane: a coarser grid and a shorter horizon.
    let plane = dir.join("plane");
    succeed(
        orchestrator()
            .arg("phase-plane")
            .arg(config("hw3_100kph_0deg"))
            .args(["--set", "phase_plane.beta_spacing=1.5"])
            .args(["--set", "phase_plane.gamma_spacing=1.5"])
            .args(["--set", "phase_plane.horizon=0.5", "--out"])
            .arg(&plane),
    );
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(plane.join("phase_plane.json")).unwrap())
            .unwrap();
    assert_eq!(report["total"], 9, "a 3 x 3 grid");
    assert_eq!(report["horizon_s"], 0.5);
    // report: the scenarios its sections run, and the page says so.
    let page = write(
        &dir,
        "report.toml",
        &format!(
            "[report]\ntitle = \"Short\"\nhomework = \"hw1\"\n\n[[report.sections]]\ntitle = \"Step\"\nconfig = \"{}\"\n",
            config("hw1_step_50kph").display()
        ),
    );
    let out = dir.join("report");
    succeed(
        orchestrator()
            .arg("report")
            .arg(&page)
            .args(stop)
            .arg("--out")
            .arg(&out),
    );
    assert!((last_time(&out.join("section-1")) - 0.1).abs() < 1e-9);
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(
        md.contains("--set run.stop_time=0.1 --set verdicts.yaw_rate_settles.enabled=false --out "),
        "{md}"
    );
}

/// A wrong `--set` is named as `--set #N` by every command that takes it, and nothing
/// runs.
#[test]
fn a_wrong_set_is_named_by_every_command() {
    let dir = scratch("set-wrong");
    let page = write(
        &dir,
        "report.toml",
        &format!(
            "[report]\ntitle = \"Short\"\nhomework = \"hw1\"\n\n[[report.sections]]\ntitle = \"Step\"\nconfig = \"{}\"\n",
            config("hw1_step_50kph").display()
        ),
    );
    let commands: [(&str, std::path::PathBuf); 6] = [
        ("sweep", config("hw1_step_sweep")),
        ("test", config("hw1_step_30kph")),
        ("phase-plane", config("hw3_100kph_0deg")),
        ("report", page),
        ("check", config("hw1_step_30kph")),
        ("analyze", config("hw1_step_30kph")),
    ];
    for (command, path) in commands {
        let mut line = orchestrator();
        line.arg(command).arg(&path).args([
            "--set",
            "run.stop_time=0.1",
            "--set",
            "run.stop_tme=1",
        ]);
        if !matches!(command, "check" | "analyze") {
            line.arg("--out").arg(dir.join(command));
        }
        let output = line.bounded_output().unwrap();
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert_eq!(output.status.code(), Some(2), "{command}: {stderr}");
        assert!(
            stderr.contains("--set #2:1:")
                && stderr.contains("key 'run.stop_tme': unknown key")
                && stderr.contains("did you mean 'stop_time'?"),
            "{command}: {stderr}"
        );
    }
}

/// `export-fmu --set` with a mistyped parameter gets the nearest one suggested.
#[test]
fn export_fmu_suggests_a_mistyped_setting() {
    let dir = scratch("export-typo");
    let output = orchestrator()
        .args(["export-fmu", "linear_bicycle", "--set", "vx=3", "--out"])
        .arg(dir.join("x.fmu"))
        .bounded_output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("--set vx=3: 'linear_bicycle' has no parameter 'vx'")
            && stderr.contains("did you mean 'v_x'?"),
        "{stderr}"
    );
    assert!(!dir.join("x.fmu").exists());
}

/// A mistyped kind, start variable or log column is answered with the nearest name:
/// `export-fmu` (kind, `--set start.NAME`), `describe` and `plot --signals`.
#[test]
fn mistyped_kinds_variables_and_signals_get_a_suggestion() {
    let dir = scratch("typo-names");
    let cases: [(&[&str], &str); 3] = [
        (
            &["export-fmu", "linear_bicyle", "--out", "x.fmu"],
            "unknown component kind 'linear_bicyle'",
        ),
        (
            &[
                "export-fmu",
                "linear_bicycle",
                "--set",
                "start.bta=0.1",
                "--out",
                "x.fmu",
            ],
            "--set start.bta=0.1: 'linear_bicycle' has no variable 'bta'",
        ),
        (
            &["describe", "linear_bicyle"],
            "unknown kind 'linear_bicyle'",
        ),
    ];
    for (args, message) in cases {
        let output = orchestrator()
            .args(args)
            .current_dir(&dir)
            .bounded_output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert_eq!(output.status.code(), Some(2), "{args:?}: {stderr}");
        let meant = if message.contains("bta") {
            "beta"
        } else {
            "linear_bicycle"
        };
        assert!(
            stderr.contains(message) && stderr.contains(&format!("did you mean '{meant}'?")),
            "{args:?}: {stderr}"
        );
    }
    assert!(!dir.join("x.fmu").exists());
    let run = run(&config("hw1_step_50kph"), &[]);
    let output = orchestrator()
        .arg("plot")
        .arg(&run.assert_ok().dir)
        .args(["--signals", "plant.gama", "--out"])
        .arg(dir.join("plots"))
        .bounded_output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("no column 'plant.gama'") && stderr.contains("did you mean 'plant.gamma'?"),
        "{stderr}"
    );
}

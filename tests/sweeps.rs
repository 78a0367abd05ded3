//! Sweeps: every variant runs as it would alone, and a wrong variant stops the sweep
//! before anything runs. Studies: a grid runs every combination with its overrides, a
//! sample is the same for a seed, results.csv holds what the logs give, shards split the
//! variants, and a wrong study is named before anything runs.

mod common;

use std::collections::BTreeSet;
use std::path::Path;

use common::*;

#[test]
fn a_sweeps_variant_logs_equal_each_variant_run_alone() {
    let dir = scratch("sweep");
    succeed(
        orchestrator()
            .arg("sweep")
            .arg(config("hw1_step_sweep"))
            .arg("--out")
            .arg(&dir),
    );
    for kph in [30, 50, 70] {
        let variant = std::fs::read(dir.join(format!("v_x_kph={kph}")).join("log.csv")).unwrap();
        let alone = run(&config(&format!("hw1_step_{kph}kph")), &[]);
        assert!(
            variant == alone.assert_ok().log_bytes(),
            "{kph} km/h differs"
        );
    }
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("sweep.json")).unwrap()).unwrap();
    assert_eq!(summary.as_array().unwrap().len(), 3);
    // The overlay figures of the homework, one series per variant.
    let figure: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.join("plots/hw1_step_beta_gamma.json")).unwrap_or_default(),
    )
    .unwrap_or_default();
    let text = figure.to_string();
    for kph in [30, 50, 70] {
        assert!(
            text.contains(&format!("v_x_kph={kph}")),
            "no series for {kph} km/h in {text}"
        );
    }
}

#[test]
fn named_variants_and_a_bad_variant() {
    let dir = scratch("sweep-bad");
    let path = write(
        &dir,
        "bad.toml",
        &format!(
            "extends = {:?}\n[[sweep.variants]]\nname = \"ok\"\nset = {{ \"components.plant.v_x_kph\" = 40 }}\n\
             [[sweep.variants]]\nname = \"bad\"\nset = {{ \"components.plant.v_x_kph\" = \"fast\" }}\n",
            config("hw1_step_50kph").display().to_string()
        ),
    );
    let output = orchestrator()
        .arg("sweep")
        .arg(&path)
        .arg("--out")
        .arg(dir.join("out"))
        .bounded_output()
        .unwrap();
    assert_eq!(output.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        stderr.contains("variant 'bad'") && stderr.contains("must be a number"),
        "{stderr}"
    );
    assert!(!dir.join("out").join("ok").exists(), "nothing ran");
}

#[test]
fn a_report_page_holds_figures_numbers_and_parameters() {
    let dir = scratch("report");
    succeed(
        orchestrator()
            .arg("report")
            .arg(repo().join("configs/reports/hw2.toml"))
            .arg("--out")
            .arg(&dir),
    );
    let md = std::fs::read_to_string(dir.join("report.md")).unwrap();
    let html = std::fs::read_to_string(dir.join("report.html")).unwrap();
    // Figures: Markdown links files that exist; the HTML carries them inline.
    let images: Vec<&str> = md.lines().filter_map(|l| l.strip_prefix("![")).collect();
    assert!(images.len() >= 4, "{md}");
    for line in md.lines().filter(|l| l.starts_with("![")) {
        let path = line.split("](").nth(1).unwrap().trim_end_matches(')');
        assert!(dir.join(path).is_file(), "{path}");
    }
    assert_eq!(html.matches("<img").count(), images.len());
    assert!(html.contains("data:image/png;base64,iVBOR"), "PNG inline");
    // Key numbers per variant, from the logs: y_r of L_p = 5 m overshoots to about −1.78 m.
    let row = md
        .lines()
        .find(|l| l.starts_with("| L_p=5 |"))
        .expect("a row per variant");
    assert!(row.contains("-1.78"), "{row}");
    for lp in [5, 10, 15, 30] {
        assert!(
            md.contains(&format!("| L_p={lp} |")),
            "no row for L_p = {lp}"
        );
    }
    // The figures' legends name each variant with its unit, not the sweep.
    let errors: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.join("section-1/plots/hw2_errors.json")).unwrap(),
    )
    .unwrap();
    let names: Vec<&str> = errors["panels"][0]["series"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|s| s["name"].as_str())
        .collect();
    assert_eq!(
        names,
        ["L_p = 5 m", "L_p = 10 m", "L_p = 15 m", "L_p = 30 m"]
    );
    // Numbers in the sheets' units, with the unit: angles in deg, speeds in km/h; a row
    // per run and signal, so the table keeps five columns however many signals.
    assert!(
        md.contains("| L_p=5 | controller.delta_f [deg] |")
            && md.contains("| L_p=30 | plant.gamma [deg/s] |"),
        "{md}"
    );
    assert!(md.contains("| run | signal | final | min | max |"), "{md}");
    // Every table fits a page: at most 7 columns.
    for line in md.lines().filter(|l| l.starts_with('|')) {
        assert!(line.matches(" | ").count() < 7, "too wide: {line}");
    }
    // The header: what made the page, to trace it back.
    assert!(md.contains("| bench | 0.1.0 (commit "), "{md}");
    let date = md
        .lines()
        .find_map(|l| l.strip_prefix("| date (UTC) | "))
        .expect("a date row");
    assert!(
        date.len() == "2026-01-01T00:00:00Z |".len() && date.contains('T') && date.contains("Z |"),
        "{date}"
    );
    let command = md
        .lines()
        .find_map(|l| l.strip_prefix("| command | `"))
        .expect("a command row");
    assert!(
        command.starts_with("orchestrator report configs/reports/hw2.toml --out "),
        "{command}"
    );
    // Each section's config with its hash, and each run with the hash its summary.json
    // has (a variant's overrides are part of it).
    assert!(
        md.contains("Config `configs/hw2_sweep.toml` (hw2_sweep), hash `"),
        "{md}"
    );
    for lp in [5, 10, 15, 30] {
        let summary: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(dir.join(format!("section-1/L_p={lp}/summary.json"))).unwrap(),
        )
        .unwrap();
        let hash = summary["config_hash"].as_str().unwrap();
        assert_eq!(hash.len(), 64);
        assert!(
            md.contains(&format!("| L_p={lp} | `section-1/L_p={lp}/` | `{hash}` |")),
            "{md}"
        );
    }
    // A verdict table per section: a row per run and verdict, worded as the terminal's
    // (expected failures with their reason).
    assert!(
        md.contains("| run | verdict | value | limit | outcome |"),
        "{md}"
    );
    assert!(
        md.contains("| L_p=10 | overshoot | 7.085 % | <= 10 % | pass |"),
        "{md}"
    );
    assert!(
        md.contains(
            "| L_p=30 | converges | 10.44 s | <= 10 s | fail (expected: a long preview creeps in"
        ),
        "{md}"
    );
    assert_eq!(
        md.lines()
            .filter(|l| l.starts_with("| L_p=") && l.contains("| fail (expected: "))
            .count(),
        2,
        "L_p = 5 m's overshoot and L_p = 30 m's converges: {md}"
    );
    // The parameters every variant shares, once, in the sheets' units, and what each
    // variant changes.
    assert!(
        md.contains("K_LK = 0.04 rad/m") && md.contains("v_x = 30 km/h"),
        "{md}"
    );
    let shared = md
        .lines()
        .find(|l| l.starts_with("| tracking (tracking_error) |"))
        .expect("a row for the tracking component");
    assert!(!shared.contains("L_p"), "L_p differs per variant: {shared}");
    assert!(
        // L_p = 30 m also says what it expects: its converges fails by design.
        md.contains(
            "| L_p=30 | tracking.L_p = 30 m | components.tracking.L_p=30, \
             verdicts.converges.expect=\"fail\", verdicts.converges.reason=\"a long preview"
        ),
        "{md}"
    );
    // Calculated parameters with their unit, K_us in deg/g, once as every variant has it.
    assert!(md.contains("| plant.K_us | -0.28278 deg/g |"), "{md}");
    assert!(md.contains("| plant.l_r_used | 1.46 m |"), "{md}");
    // No machine paths: the configs are named from the repository's root.
    let root = repo().canonicalize().unwrap().display().to_string();
    assert!(!md.contains(&root) && !html.contains(&root), "{md}");
    assert!(md.contains("Config `configs/hw2_sweep.toml`"), "{md}");
    assert!(!md.contains("../"), "{md}");
    // The HTML's title is the report's, and Markdown code spans are <code>.
    assert!(
        html.contains("<title>HW2 — lane keeping with preview</title>"),
        "title"
    );
    assert!(
        html.contains("<code>configs/hw2_sweep.toml</code>") && !html.contains('`'),
        "code spans"
    );
    // Size: the SVGs reference one copy of the font instead of each embedding it.
    assert!(dir.join("fonts/DejaVuSans.ttf").is_file());
    let svgs: Vec<_> = std::fs::read_dir(dir.join("section-1/plots"))
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "svg"))
        .collect();
    assert!(svgs.len() >= 4);
    for svg in svgs {
        let text = std::fs::read_to_string(&svg).unwrap();
        assert!(
            text.len() < 300_000,
            "{}: {} bytes",
            svg.display(),
            text.len()
        );
        assert!(
            text.contains("url(\"../../fonts/DejaVuSans.ttf\")"),
            "{}",
            svg.display()
        );
    }
}

#[test]
fn a_report_config_is_strict_about_its_keys() {
    let dir = scratch("report-keys");
    let config = write(
        &dir,
        "report.toml",
        &format!(
            "[report]\ntitle = \"x\"\nhomework = \"hw1\"\n\n[[report.sections]]\ntitel = \"typo\"\nconfig = \"{}\"\n",
            config("hw1_step_50kph").display()
        ),
    );
    let output = orchestrator()
        .arg("report")
        .arg(&config)
        .arg("--out")
        .arg(dir.join("out"))
        .bounded_output()
        .unwrap();
    assert_eq!(output.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        stderr.contains("report.toml:6:1: key 'report.sections[0].titel': unknown key"),
        "{stderr}"
    );
    assert!(stderr.contains("did you mean 'title'?"), "{stderr}");
    assert!(!dir.join("out").join("report.md").exists());
}

#[test]
fn a_report_with_a_failing_section_still_writes_its_page() {
    let dir = scratch("report-failing");
    let broken = write(
        &dir,
        "broken.toml",
        &format!(
            "extends = \"{}\"\n[components.plant]\nno_such_parameter = 1\n",
            config("hw1_step_50kph").display()
        ),
    );
    let report = write(
        &dir,
        "report.toml",
        &format!(
            "[report]\ntitle = \"Half a report\"\nhomework = \"hw1\"\n\n\
             [[report.sections]]\ntitle = \"Broken\"\nconfig = \"{}\"\nnotes = \"This one fails.\"\n\n\
             [[report.sections]]\ntitle = \"Fine\"\nconfig = \"{}\"\nnumbers = [\"plant.gamma\"]\n",
            broken.display(),
            config("hw1_step_50kph").display()
        ),
    );
    let out = dir.join("out");
    let output = orchestrator()
        .arg("report")
        .arg(&report)
        .arg("--out")
        .arg(&out)
        .bounded_output()
        .unwrap();
    assert_eq!(
        output.status.code(),
        Some(1),
        "a failed section is a failure"
    );
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        stderr.contains("section 'Broken'") && stderr.contains("no_such_parameter"),
        "{stderr}"
    );
    let md = std::fs::read_to_string(out.join("report.md")).expect("the page is written");
    assert!(md.contains("> **FAILED** — This section failed: "), "{md}");
    assert!(
        md.contains("no_such_parameter") && md.contains("`section-1/`"),
        "{md}"
    );
    assert!(md.contains("This one fails."), "the section's notes: {md}");
    // The other section is there in full.
    assert!(
        md.contains("## Fine") && md.contains("| hw1_step_50kph | plant.gamma [deg/s] |"),
        "{md}"
    );
    // Its verdict: the one run's.
    assert!(
        md.contains("| hw1_step_50kph | yaw_rate_settles | ") && md.contains(" | pass |"),
        "{md}"
    );
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(html.contains("class=\"failed\""));
}

/// A 2×2 grid of short HW1 step-steer runs, with a metric of each kind.
fn grid_config(dir: &Path) -> std::path::PathBuf {
    write(
        dir,
        "grid.toml",
        &format!(
            "extends = {:?}\n[run]\nstop_time = 2.0\n\
             [sweep.grid]\n\"components.plant.v_x_kph\" = [40, 60]\n\"components.driver.target_deg\" = [10.0, 20.0]\n\
             [sweep.metrics]\ngamma_max = \"max|plant.gamma|\"\nbeta_mean = \"mean plant.beta\"\n\
             gamma_final = \"final plant.gamma\"\nsettles = \"verdict.yaw_rate_settles\"\n",
            config("hw1_step_50kph").display().to_string()
        ),
    )
}

/// The rows of a CSV without quoted cells holding commas: the test's own reading.
fn csv_rows(text: &str) -> Vec<Vec<String>> {
    text.lines()
        .map(|line| {
            let mut cells = Vec::new();
            let mut cell = String::new();
            let mut quoted = false;
            for c in line.chars() {
                match c {
                    '"' => quoted = !quoted,
                    ',' if !quoted => cells.push(std::mem::take(&mut cell)),
                    _ => cell.push(c),
                }
            }
            cells.push(cell);
            cells
        })
        .collect()
}

#[test]
fn a_grid_runs_every_combination_and_its_table_holds_what_the_logs_give() {
    let dir = scratch("study-grid");
    let path = grid_config(&dir);
    let out = dir.join("out");
    succeed(
        orchestrator()
            .arg("sweep")
            .arg(&path)
            .arg("--out")
            .arg(&out),
    );
    let names = [
        "v_x_kph=40,target_deg=10.0",
        "v_x_kph=40,target_deg=20.0",
        "v_x_kph=60,target_deg=10.0",
        "v_x_kph=60,target_deg=20.0",
    ];
    // Each variant ran with its overrides: the components got the values in SI.
    for name in names {
        let params = |c: &str| {
            std::fs::read_to_string(out.join(name).join(format!("components/{c}.params.toml")))
                .unwrap_or_else(|e| panic!("{name}: {e}"))
        };
        let kph: f64 = name[8..10].parse().unwrap();
        let v_x = format!("v_x = {:?}", kph / 3.6);
        assert!(
            params("plant").contains(&v_x),
            "{name}: {}",
            params("plant")
        );
        let deg: f64 = name[22..].parse().unwrap();
        let target = format!("target = {:?}", deg.to_radians());
        assert!(
            params("driver").contains(&target),
            "{name}: {}",
            params("driver")
        );
    }
    let table = csv_rows(&std::fs::read_to_string(out.join("results.csv")).unwrap());
    assert_eq!(
        table[0],
        [
            "variant",
            "components.plant.v_x_kph",
            "components.driver.target_deg",
            "gamma_max",
            "beta_mean",
            "gamma_final",
            "settles",
            "outcome"
        ]
    );
    assert_eq!(table.len(), 5, "a row per variant");
    let sweep: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("sweep.json")).unwrap()).unwrap();
    for (row, name) in table[1..].iter().zip(names) {
        assert_eq!(row[0], name);
        let log = Log::read(&out.join(name).join("log.csv"));
        let gamma = log.column("plant.gamma");
        let beta = log.column("plant.beta");
        let expected = [
            gamma.iter().fold(0.0_f64, |m, x| m.max(x.abs())),
            beta.iter().sum::<f64>() / beta.len() as f64,
            *gamma.last().unwrap(),
        ];
        for (cell, want) in row[3..6].iter().zip(expected) {
            let got: f64 = cell.parse().unwrap();
            assert!(
                (got - want).abs() <= 1e-12 * want.abs().max(1e-12),
                "{name}: {got} vs {want}"
            );
        }
        let summary: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(out.join(name).join("summary.json")).unwrap(),
        )
        .unwrap();
        let verdict = summary["verdicts"]
            .as_array()
            .unwrap()
            .iter()
            .find(|v| v["name"] == "yaw_rate_settles")
            .unwrap();
        assert_eq!(row[6], verdict["value"].as_f64().unwrap().to_string());
        assert_eq!(row[7], "pass");
        let entry = sweep
            .as_array()
            .unwrap()
            .iter()
            .find(|v| v["variant"] == name)
            .unwrap();
        assert_eq!(entry["metrics"]["gamma_max"].as_f64(), Some(expected[0]));
        assert_eq!(
            entry["parameters"]["components.plant.v_x_kph"].as_f64(),
            Some(row[1].parse().unwrap())
        );
    }
    // A figure per metric, with a line per value of the other parameter.
    let figure: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(out.join("plots/study_gamma_max.json")).unwrap(),
    )
    .unwrap();
    assert!(out.join("plots/study_gamma_max.png").is_file());
    let text = figure.to_string();
    assert!(
        text.contains("target_deg=10.0") && text.contains("v_x_kph=60"),
        "{text}"
    );
}

#[test]
fn shards_split_a_sweeps_variants_disjointly() {
    let dir = scratch("study-shards");
    let path = grid_config(&dir);
    let mut seen = BTreeSet::new();
    let mut total = 0;
    for shard in ["1/3", "2/3", "3/3"] {
        let out = dir.join(shard.replace('/', "-of-"));
        succeed(
            orchestrator()
                .arg("sweep")
                .arg(&path)
                .args(["--shard", shard, "--out"])
                .arg(&out),
        );
        let sweep: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("sweep.json")).unwrap())
                .unwrap();
        for v in sweep.as_array().unwrap() {
            seen.insert(v["variant"].as_str().unwrap().to_string());
            total += 1;
        }
    }
    assert_eq!(total, 4, "each variant once");
    assert_eq!(seen.len(), 4);
    let bad = orchestrator()
        .arg("sweep")
        .arg(&path)
        .args(["--shard", "4/3"])
        .bounded_output()
        .unwrap();
    assert_eq!(bad.status.code(), Some(2));
}

/// The variants' names and overrides of a config, as `sweep` would run them: read
/// from a sweep of runs that stop at once.
fn sample_overrides(dir: &Path, seed: u64, tag: &str) -> Vec<String> {
    let path = write(
        dir,
        &format!("sample-{tag}.toml"),
        &format!(
            "extends = {:?}\n[run]\nstop_time = 0.01\n\
             [sweep.sample]\nmethod = \"latin_hypercube\"\ncount = 4\nseed = {seed}\n\
             [sweep.sample.keys]\n\"components.plant.v_x_kph\" = {{ uniform = [30.0, 70.0] }}\n\
             \"components.driver.target_deg\" = {{ normal = {{ mean = 15.0, sd = 2.0 }} }}\n",
            config("hw1_step_50kph").display().to_string()
        ),
    );
    let out = dir.join(format!("out-{tag}"));
    let _ = orchestrator()
        .arg("sweep")
        .arg(&path)
        .arg("--out")
        .arg(&out)
        .bounded_output()
        .unwrap();
    let sweep: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("sweep.json")).unwrap()).unwrap();
    sweep
        .as_array()
        .unwrap()
        .iter()
        .map(|v| format!("{} {}", v["variant"], v["overrides"]))
        .collect()
}

#[test]
fn a_sample_is_the_same_for_its_seed_and_stratified() {
    let dir = scratch("study-sample");
    let a = sample_overrides(&dir, 7, "a");
    let b = sample_overrides(&dir, 7, "b");
    let c = sample_overrides(&dir, 8, "c");
    assert_eq!(a, b);
    assert_ne!(a, c);
    assert!(a[0].starts_with("\"sample-001\""), "{a:?}");
    // One sample per stratum of v_x_kph over [30, 70].
    let mut strata: Vec<usize> = a
        .iter()
        .map(|line| {
            let v: f64 = line
                .split("components.plant.v_x_kph=")
                .nth(1)
                .unwrap()
                .split('"')
                .next()
                .unwrap()
                .parse()
                .unwrap();
            ((v - 30.0) / 10.0) as usize
        })
        .collect();
    strata.sort_unstable();
    assert_eq!(strata, [0, 1, 2, 3]);
}

#[test]
fn a_wrong_study_is_named_with_its_place() {
    let dir = scratch("study-errors");
    let base = format!(
        "extends = {:?}\n",
        config("hw1_step_50kph").display().to_string()
    );
    let cases = [
        (
            "[sweep]\nkey = \"components.plant.v_x_kph\"\nvalues = [1]\n[sweep.grid]\n\"components.plant.v_x_kph\" = [1]\n",
            "do not go together",
        ),
        ("[sweep.grid]\n", "is empty"),
        ("[sweep.grid]\n\"components.plant.v_x_kph\" = []\n", "has no values"),
        (
            "[sweep.sample]\nmethod = \"latin_hypercube\"\ncount = 0\nseed = 1\n[sweep.sample.keys]\n\"components.plant.v_x_kph\" = { uniform = [1.0, 2.0] }\n",
            "must be at least 1",
        ),
        (
            "[sweep.sample]\nmethod = \"latin_hypercub\"\ncount = 2\nseed = 1\n[sweep.sample.keys]\n\"components.plant.v_x_kph\" = { uniform = [1.0, 2.0] }\n",
            "did you mean 'latin_hypercube'",
        ),
        (
            "[sweep.sample]\nmethod = \"monte_carlo\"\ncount = 2\nseed = 1\n[sweep.sample.keys]\n\"components.plant.v_x_kph\" = { normal = { mean = 1.0, sd = -0.1 } }\n",
            "sd must be >= 0",
        ),
        (
            "[sweep.sample]\nmethod = \"monte_carlo\"\ncount = 2\nseed = 1\n[sweep.sample.keys]\n\"components.plant.v_x_kph\" = { uniformly = [1.0, 2.0] }\n",
            "did you mean 'uniform'",
        ),
        (
            "[sweep.grid]\n\"components.plant.v_x_kph\" = [40]\n[sweep.metrics]\nb = \"max|plant.betta|\"\n",
            "did you mean 'plant.beta'",
        ),
        (
            "[sweep.grid]\n\"components.plant.v_x_kph\" = [40]\n[sweep.metrics]\nb = \"verdict.yaw_rate_settle\"\n",
            "did you mean 'yaw_rate_settles'",
        ),
        (
            "[sweep.grid]\n\"components.plant.v_x_kph\" = [40]\n[sweep.metrics]\nb = \"maximum plant.beta\"\n",
            "unknown reduction 'maximum'",
        ),
        (
            "[sweep.grid]\n\"components.plant.v_x_kph\" = [40]\n[sweep.gird]\n",
            "did you mean 'grid'",
        ),
    ];
    for (i, (study, expected)) in cases.iter().enumerate() {
        let path = write(&dir, &format!("bad{i}.toml"), &format!("{base}{study}"));
        let output = orchestrator()
            .arg("check")
            .arg(&path)
            .bounded_output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert_eq!(output.status.code(), Some(2), "{study}: {stderr}");
        assert!(stderr.contains(expected), "{study}: {stderr}");
        assert!(
            stderr.contains(&format!("bad{i}.toml:")),
            "file:line: {stderr}"
        );
    }
}

/// `check` validates every variant as `sweep` does before it runs any, and names a
/// mistake all variants share once: a misspelt grid key is one error, not nine.
#[test]
fn check_names_a_mistake_of_every_variant_once() {
    let dir = scratch("study-check-variants");
    let study = format!(
        "extends = {:?}\n[sweep.grid]\n\"components.plant.v_x_kp\" = [30, 40, 50]\n\"components.plant.m\" = [1500, 1700, 1900]\n",
        config("hw1_step_50kph").display().to_string()
    );
    let path = write(&dir, "typo.toml", &study);
    let output = orchestrator()
        .arg("check")
        .arg(&path)
        .bounded_output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(2), "{stderr}");
    let errors: Vec<&str> = stderr.lines().filter(|l| l.starts_with("error:")).collect();
    assert_eq!(errors.len(), 1, "{stderr}");
    assert!(
        errors[0].contains("no parameter 'v_x_kp'")
            && errors[0].contains("did you mean 'v_x_kph'?")
            && errors[0].contains("(in sweep variants 'v_x_kp=30,m=1500', 'v_x_kp=30,m=1700', 'v_x_kp=30,m=1900' and 6 more)"),
        "{stderr}"
    );
}

/// A phase-plane section is tables in the sheets' units, as the analysis found it:
/// its equilibria in deg and deg/s with their type in words, not the terminal's text.
#[test]
fn a_report_shows_a_phase_plane_as_tables_in_degrees() {
    let dir = scratch("report-phase-plane");
    let report = write(
        &dir,
        "report.toml",
        &format!(
            "[report]\ntitle = \"Plane\"\nhomework = \"hw3\"\n\n\
             [[report.sections]]\ntitle = \"3 deg\"\nconfig = \"{}\"\n",
            config("hw3_100kph_3deg").display()
        ),
    );
    let out = dir.join("out");
    succeed(
        orchestrator()
            .arg("report")
            .arg(&report)
            .arg("--out")
            .arg(&out),
    );
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    let analysis: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(out.join("section-1/phase_plane.json")).unwrap(),
    )
    .unwrap();
    assert!(!md.contains("```"), "no pasted terminal text: {md}");
    assert!(!md.contains("StableFocus") && !md.contains(" rad"), "{md}");
    assert!(
        md.contains("| β [deg] | γ [deg/s] | type | eigenvalues [1/s] | residual |"),
        "{md}"
    );
    let equilibria = analysis["equilibria"].as_array().unwrap();
    assert!(!equilibria.is_empty());
    let rows: Vec<Vec<&str>> = md
        .lines()
        .skip_while(|l| !l.starts_with("| β [deg]"))
        .skip(2)
        .take_while(|l| l.starts_with('|'))
        .map(|l| l.trim_matches('|').split(" | ").map(str::trim).collect())
        .collect();
    assert_eq!(rows.len(), equilibria.len(), "{md}");
    let to_deg = 180.0 / std::f64::consts::PI;
    for (row, e) in rows.iter().zip(equilibria) {
        for (cell, k) in row.iter().zip([0, 1]) {
            let shown: f64 = cell.parse().unwrap();
            let want = e["state"][k].as_f64().unwrap() * to_deg;
            assert!(
                (shown - want).abs() <= 1e-4 * want.abs().max(1.0),
                "{cell} vs {want}"
            );
        }
        let kind = e["type"].as_str().unwrap().replace('_', " ");
        assert_eq!(row[2], kind);
    }
    let converged = analysis["converged"].as_u64().unwrap();
    let total = analysis["total"].as_u64().unwrap();
    assert!(
        md.contains(&format!(
            "{converged} of {total} starts converge within β ± "
        )) && md.contains(" deg, γ ± ")
            && md.contains(" deg/s of a stable equilibrium"),
        "{md}"
    );
}

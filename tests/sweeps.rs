//! Sweeps: every variant runs as it would alone, and a wrong variant stops the sweep
//! before anything runs.

mod common;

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
        .output()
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
    // The parameters used, and what each variant changed.
    assert!(
        md.contains("K_LK = 0.04") && md.contains("components.tracking.L_p=30"),
        "{md}"
    );
}

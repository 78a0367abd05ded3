//! Sweeps: every variant runs as it would alone, and a wrong variant stops the sweep
//! before anything runs.

mod common;

use common::*;

#[test]
fn a_sweeps_variant_logs_equal_each_variant_run_alone() {
    let dir = scratch("sweep");
    let output = orchestrator()
        .arg("sweep")
        .arg(config("hw1_step_sweep"))
        .arg("--out")
        .arg(&dir)
        .output()
        .unwrap();
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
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

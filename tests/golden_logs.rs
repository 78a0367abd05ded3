//! Logs are a contract: every shipped scenario's `log.csv` must stay byte-identical to the
//! golden hashes in `tests/golden/logs.sha256`, whichever way it is hosted, unless a change
//! is meant to alter results (then regenerate the file and say why in the commit).
//!
//! A run completes with exit 0, or with exit 4 when its verdicts fail by design: then the
//! verdicts that fail must be exactly those `common::FAILING_BY_DESIGN` lists for it.
//!
//! Regenerate: for each `configs/NAME.toml`, `orchestrator configs/NAME.toml --in-process
//! --out DIR` and `sha256sum DIR/log.csv`, written as `HASH  NAME` lines.

mod common;

use std::collections::BTreeMap;

use common::{config, failing_by_design, repo, run};
use sha2::{Digest, Sha256};

fn golden() -> BTreeMap<String, String> {
    let path = repo().join("tests/golden/logs.sha256");
    let text = std::fs::read_to_string(&path).expect("tests/golden/logs.sha256");
    text.lines()
        .filter(|l| !l.trim().is_empty())
        .map(|line| {
            let (hash, name) = line
                .split_once("  ")
                .unwrap_or_else(|| panic!("malformed golden line '{line}'"));
            (name.to_string(), hash.to_string())
        })
        .collect()
}

fn shipped_configs() -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(repo().join("configs"))
        .expect("configs/")
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .filter_map(|p| p.file_stem().map(|s| s.to_string_lossy().into_owned()))
        .collect();
    names.sort();
    names
}

fn log_hash(name: &str, extra: &[&str]) -> String {
    let r = run(&config(name), extra);
    let by_design = failing_by_design(name);
    // A shipped config expects its failures by design (`expect = "fail"`): every one
    // exits 0.
    assert_eq!(
        r.code(),
        Some(0),
        "{name} {extra:?}:\n{}\n{}",
        r.stdout(),
        r.stderr()
    );
    assert_eq!(
        r.failed_verdicts(),
        by_design,
        "{name} {extra:?}: the verdicts that fail are not those failing by design"
    );
    assert_eq!(
        r.expected_failures(),
        by_design,
        "{name} {extra:?}: the verdicts the config expects to fail are not those failing by design"
    );
    let digest = Sha256::digest(r.log_bytes());
    let _ = std::fs::remove_dir_all(&r.dir);
    digest.iter().map(|b| format!("{b:02x}")).collect()
}

fn check(names: &[String], extra: &[&str]) {
    let golden = golden();
    let mut differing = Vec::new();
    for name in names {
        let expected = golden
            .get(name)
            .unwrap_or_else(|| panic!("configs/{name}.toml has no golden hash"));
        let actual = log_hash(name, extra);
        if &actual != expected {
            differing.push(format!("{name}: {actual} (golden {expected})"));
        }
    }
    assert!(
        differing.is_empty(),
        "logs differ from the golden hashes ({extra:?}):\n{}",
        differing.join("\n")
    );
}

#[test]
fn every_shipped_config_has_a_golden_hash() {
    let golden = golden();
    let shipped = shipped_configs();
    let missing: Vec<&String> = shipped
        .iter()
        .filter(|n| !golden.contains_key(*n))
        .collect();
    let stale: Vec<&String> = golden.keys().filter(|n| !shipped.contains(n)).collect();
    assert!(
        missing.is_empty() && stale.is_empty(),
        "without a golden hash: {missing:?}; golden hashes of no config: {stale:?}"
    );
}

#[test]
fn the_verdicts_failing_by_design_are_of_shipped_configs() {
    let shipped = shipped_configs();
    for (name, verdicts) in common::FAILING_BY_DESIGN {
        assert!(shipped.iter().any(|s| s == name), "{name} is not shipped");
        assert!(!verdicts.is_empty(), "{name}: list its failing verdicts");
    }
}

#[test]
fn in_process_logs_equal_the_golden_ones() {
    check(&shipped_configs(), &["--in-process"]);
}

#[test]
fn process_logs_equal_the_golden_ones() {
    check(&shipped_configs(), &[]);
}

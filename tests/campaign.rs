//! `orchestrator test`: scenarios and sweep variants as test cases, the JUnit XML a CI
//! server reads (its shape and escaping checked with an XML parser), shards that cut the
//! campaign the same way on every machine, and `test merge` giving what one unsharded run
//! gives. Short in-process runs.

mod common;

use std::path::{Path, PathBuf};

use common::Bounded;
use common::{config, orchestrator, scratch, write, EXIT_VERDICT};
use serde_json::Value;

/// A campaign of five cases: one that passes, a sweep whose variants pass and fail, a run
/// that fails, and one whose verdicts cannot be evaluated (skipped).
fn campaign(dir: &Path) -> Vec<PathBuf> {
    let extend = |base: &str| format!("extends = {:?}\n", config(base).display().to_string());
    vec![
        write(
            dir,
            "passes.toml",
            &format!("{}[run]\nstop_time = 3.0\n", extend("hw1_step_50kph")),
        ),
        write(
            dir,
            "swept.toml",
            &format!(
                "{}[run]\nstop_time = 12.0\n\n[sweep]\nkey = \"components.tracking.L_p\"\nvalues = [5, 10]\n\n\
                 [verdicts.overshoot]\ndescription = \"crosses <the> path & \\\"more\\\" 'than' 10 %\"\n",
                extend("hw2_lp10")
            ),
        ),
        write(
            dir,
            "fails.toml",
            "[run]\nstop_time = 2.0\nstep_size = 0.01\n\n[components.driver]\nkind = \"steering_maneuver\"\n\
             i_s = 0.1\nform = \"table\"\ntable = [[0, 0], [1, 0], [1.01, 1.7e308]]\n",
        ),
        write(
            dir,
            "skipped.toml",
            &format!(
                "{}[run]\nstop_time = 1.0\n\n[verdicts.yaw_rate_settles]\nenabled = false\n\n\
                 [verdicts.later]\nsignal = \"plant.gamma\"\ncheck = \"at\"\nat = 100\nmax = 1\n",
                extend("hw1_step_50kph")
            ),
        ),
    ]
}

const CASES: [&str; 5] = ["fails", "passes", "skipped", "swept/L_p=10", "swept/L_p=5"];

fn test(configs: &[PathBuf], out: &Path, extra: &[&str]) -> (Option<i32>, String, String) {
    let output = orchestrator()
        .arg("test")
        .args(configs)
        .arg("--out")
        .arg(out)
        .arg("--in-process")
        .args(extra)
        .bounded_output()
        .expect("orchestrator runs");
    (
        output.status.code(),
        String::from_utf8_lossy(&output.stdout).into_owned(),
        String::from_utf8_lossy(&output.stderr).into_owned(),
    )
}

fn results(dir: &Path) -> Value {
    let text = std::fs::read_to_string(dir.join("results.json")).expect("results.json");
    serde_json::from_str(&text).expect("JSON")
}

/// The cases of a results file without what differs between runs (wall time, folder).
fn comparable(results: &Value) -> Vec<Value> {
    results["cases"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| {
            let mut c = c.clone();
            c["time_s"] = Value::Null;
            c["run_dir"] = Value::Null;
            c
        })
        .collect()
}

/// A JUnit document without wall times, and with each run folder relative to its
/// campaign's folder (`<base>/<campaign>/<case…>` as `<case…>`).
fn normalised(xml: &str, base: &Path) -> String {
    let doc = roxmltree::Document::parse(xml).expect("well-formed XML");
    let mut out = String::new();
    let base = format!("{}/", base.display());
    let last_parts = |path: &str| -> String {
        let inside = path.strip_prefix(&base).unwrap_or(path);
        inside
            .split_once('/')
            .map_or(inside, |(_, rest)| rest)
            .to_string()
    };
    fn walk(node: roxmltree::Node, out: &mut String, last_parts: &dyn Fn(&str) -> String) {
        if node.is_element() {
            out.push_str(&format!("<{}", node.tag_name().name()));
            for a in node.attributes() {
                let value = match (node.tag_name().name(), a.name(), node.attribute("name")) {
                    (_, "time", _) => "T".to_string(),
                    ("property", "value", Some("run_folder")) => last_parts(a.value()),
                    _ => a.value().replace('\n', "\\n"),
                };
                out.push_str(&format!(" {}={value:?}", a.name()));
            }
            out.push('>');
            for child in node.children() {
                walk(child, out, last_parts);
            }
            out.push_str(&format!("</{}>", node.tag_name().name()));
        } else if let Some(text) = node.text() {
            let kept: Vec<String> = text
                .lines()
                .map(|l| match l.strip_prefix("run folder: ") {
                    Some(p) => format!("run folder: {}", last_parts(p)),
                    None => l.to_string(),
                })
                .collect();
            out.push_str(kept.join("\n").trim());
        }
    }
    walk(doc.root_element(), &mut out, &last_parts);
    out
}

#[test]
fn a_campaign_is_judged_by_its_verdicts_and_written_as_junit() {
    let dir = scratch("campaign");
    let configs = campaign(&dir);
    let out = dir.join("all");
    let junit = dir.join("all.xml");
    let (code, stdout, stderr) = test(&configs, &out, &["--junit", junit.to_str().unwrap()]);
    assert_eq!(code, Some(1), "a run failed: exit 1\n{stdout}\n{stderr}");
    assert!(
        stdout.contains("5 cases: 2 passed, 1 failed, 1 errors, 1 skipped"),
        "{stdout}"
    );
    let r = results(&out);
    let names: Vec<&str> = r["cases"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["name"].as_str().unwrap())
        .collect();
    assert_eq!(names, CASES, "cases sorted by name");
    let status = |name: &str| {
        r["cases"]
            .as_array()
            .unwrap()
            .iter()
            .find(|c| c["name"] == name)
            .map(|c| c["status"].as_str().unwrap().to_string())
            .unwrap()
    };
    assert_eq!(status("passes"), "passed");
    assert_eq!(status("swept/L_p=10"), "passed");
    assert_eq!(status("swept/L_p=5"), "failed");
    assert_eq!(status("fails"), "error");
    assert_eq!(status("skipped"), "skipped");
    for c in r["cases"].as_array().unwrap() {
        let folder = out.join(c["run_dir"].as_str().unwrap());
        assert!(
            folder.join("summary.json").is_file(),
            "{}",
            folder.display()
        );
    }

    // The JUnit shape every CI server reads.
    let xml = std::fs::read_to_string(&junit).expect("the JUnit file");
    let doc = roxmltree::Document::parse(&xml).expect("well-formed XML");
    let root = doc.root_element();
    assert_eq!(root.tag_name().name(), "testsuites");
    for (attribute, value) in [
        ("tests", "5"),
        ("failures", "1"),
        ("errors", "1"),
        ("skipped", "1"),
    ] {
        assert_eq!(root.attribute(attribute), Some(value), "{attribute}");
    }
    let suites: Vec<_> = root.children().filter(|n| n.is_element()).collect();
    let suite_names: Vec<&str> = suites.iter().filter_map(|s| s.attribute("name")).collect();
    assert_eq!(suite_names, ["fails", "passes", "skipped", "swept"]);
    let mut cases = 0;
    for suite in &suites {
        assert_eq!(suite.tag_name().name(), "testsuite");
        let mut tests = 0;
        for case in suite.children().filter(|n| n.is_element()) {
            assert_eq!(case.tag_name().name(), "testcase");
            assert_eq!(case.attribute("classname"), suite.attribute("name"));
            assert!(case
                .attribute("time")
                .is_some_and(|t| t.parse::<f64>().is_ok()));
            let children: Vec<_> = case.children().filter(|n| n.is_element()).collect();
            assert_eq!(children[0].tag_name().name(), "properties");
            let properties: Vec<(&str, &str)> = children[0]
                .children()
                .filter(|n| n.is_element())
                .map(|p| {
                    assert_eq!(p.tag_name().name(), "property");
                    (p.attribute("name").unwrap(), p.attribute("value").unwrap())
                })
                .collect();
            assert!(properties.iter().any(|(n, _)| *n == "run_folder"));
            let outcome: Vec<&str> = children[1..].iter().map(|n| n.tag_name().name()).collect();
            match (suite.attribute("name"), case.attribute("name")) {
                (Some("swept"), Some("L_p=5")) => {
                    assert_eq!(outcome, ["failure"]);
                    let failure = children[1];
                    assert_eq!(failure.attribute("type"), Some("verdict"));
                    assert_eq!(
                        failure.attribute("message"),
                        Some("1 verdict failed: overshoot")
                    );
                    let text = failure.text().unwrap_or_default();
                    assert!(text.contains("above 10 %"), "{text}");
                    assert!(text.contains("run folder: "), "{text}");
                    // Escaped on the way in, the same text on the way out.
                    let verdict = properties
                        .iter()
                        .find(|(n, _)| *n == "verdict.overshoot")
                        .unwrap();
                    assert!(verdict.1.starts_with("fail: "), "{}", verdict.1);
                    assert!(properties.contains(&("set", "components.tracking.L_p=5")));
                }
                (Some("fails"), _) => {
                    assert_eq!(outcome, ["error"]);
                    assert!(children[1].attribute("message").unwrap().contains("is inf"));
                }
                (Some("skipped"), _) => assert_eq!(outcome, ["skipped"]),
                _ => assert!(outcome.is_empty(), "{outcome:?}"),
            }
            tests += 1;
        }
        assert_eq!(suite.attribute("tests"), Some(tests.to_string().as_str()));
        cases += tests;
    }
    assert_eq!(cases, 5);
    // The description with < & " ' made it through the summary into the results.
    let overshoot = r["cases"].as_array().unwrap()[4]["verdicts"]
        .as_array()
        .unwrap()
        .iter()
        .find(|v| v["name"] == "overshoot")
        .unwrap()
        .clone();
    assert_eq!(
        overshoot["description"],
        "crosses <the> path & \"more\" 'than' 10 %"
    );
}

#[test]
fn shards_merged_equal_the_unsharded_campaign() {
    let dir = scratch("campaign-shards");
    let configs = campaign(&dir);
    let whole = dir.join("whole");
    let whole_xml = dir.join("whole.xml");
    let (code, _, stderr) = test(&configs, &whole, &["--junit", whole_xml.to_str().unwrap()]);
    assert_eq!(code, Some(1), "{stderr}");
    let shards: Vec<PathBuf> = (1..=3).map(|i| dir.join(format!("shard{i}"))).collect();
    let mut taken: Vec<String> = Vec::new();
    // The shards run in another order than their numbers: the slice is by name, not time.
    for i in [3, 1, 2] {
        let (code, stdout, stderr) = test(
            &configs,
            &shards[i - 1],
            &["--shard", &format!("{i}/3"), "--jobs", "1"],
        );
        assert!(matches!(code, Some(0 | 1 | 4)), "{stdout}\n{stderr}");
        let r = results(&shards[i - 1]);
        let names: Vec<String> = r["cases"]
            .as_array()
            .unwrap()
            .iter()
            .map(|c| c["name"].as_str().unwrap().to_string())
            .collect();
        // Shard i takes the cases at i - 1, i - 1 + 3, … of the sorted names.
        let expected: Vec<String> = CASES
            .iter()
            .skip(i - 1)
            .step_by(3)
            .map(|s| s.to_string())
            .collect();
        assert_eq!(names, expected, "shard {i}/3");
        taken.extend(names);
    }
    taken.sort();
    assert_eq!(taken, CASES, "the shards cover every case once");

    let merged_xml = dir.join("merged.xml");
    let merged = dir.join("merged");
    let output = orchestrator()
        .args(["test", "merge"])
        .args(&shards)
        .args(["--junit", merged_xml.to_str().unwrap()])
        .arg("--out")
        .arg(&merged)
        .bounded_output()
        .expect("orchestrator runs");
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert_eq!(output.status.code(), Some(1), "{stdout}");
    assert!(
        stdout.contains("5 cases: 2 passed, 1 failed, 1 errors, 1 skipped"),
        "{stdout}"
    );
    assert_eq!(comparable(&results(&merged)), comparable(&results(&whole)));
    let a = normalised(&std::fs::read_to_string(&whole_xml).unwrap(), &dir);
    let b = normalised(&std::fs::read_to_string(&merged_xml).unwrap(), &dir);
    assert_eq!(a, b, "the merged JUnit is the unsharded one");
    // Each merged run folder is where its shard left it.
    for c in results(&merged)["cases"].as_array().unwrap() {
        let folder = Path::new(c["run_dir"].as_str().unwrap());
        assert!(
            folder.join("summary.json").is_file(),
            "{}",
            folder.display()
        );
    }

    // A shard missing, or given twice, is refused.
    for (dirs, message) in [
        (vec![&shards[0], &shards[1]], "shards missing: 3/3"),
        (vec![&shards[0], &shards[0], &shards[1]], "given twice"),
    ] {
        let output = orchestrator()
            .args(["test", "merge"])
            .args(dirs)
            .bounded_output()
            .expect("orchestrator runs");
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert_eq!(output.status.code(), Some(2), "{stderr}");
        assert!(stderr.contains(message), "{stderr}");
    }
}

#[test]
fn failed_verdicts_exit_4_and_a_wrong_config_runs_nothing() {
    let dir = scratch("campaign-codes");
    let configs = campaign(&dir);
    let (code, stdout, _) = test(&configs[..2], &dir.join("a"), &[]);
    assert_eq!(code, Some(EXIT_VERDICT), "{stdout}");
    let (code, stdout, _) = test(&configs[..1], &dir.join("b"), &[]);
    assert_eq!(code, Some(0), "{stdout}");
    let bad = write(
        &dir,
        "bad.toml",
        &format!(
            "extends = {:?}\n[verdicts.x]\nsignal = \"plant.nothing\"\ncheck = \"max\"\n",
            config("hw1_step_50kph").display().to_string()
        ),
    );
    let (code, _, stderr) = test(&[configs[0].clone(), bad], &dir.join("c"), &[]);
    assert_eq!(code, Some(2), "{stderr}");
    assert!(stderr.contains("bad.toml:3:"), "{stderr}");
    assert!(!dir.join("c").join("passes").exists(), "nothing ran");
    let (code, _, stderr) = test(&configs[..1], &dir.join("d"), &["--shard", "3/2"]);
    assert_eq!(code, Some(2), "{stderr}");
}

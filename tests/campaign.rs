//! `orchestrator test`: scenarios and sweep variants as test cases, the JUnit XML a CI
//! server reads (its shape and escaping checked with an XML parser), shards that cut the
//! campaign the same way on every machine, and `test merge` giving what one unsharded run
//! gives. Short in-process runs.

mod common;

use std::path::{Path, PathBuf};

use common::Bounded;
use common::{config, orchestrator, repo, scratch, write, EXIT_VERDICT};
use serde_json::Value;

/// A campaign of seven cases: one that passes, a sweep whose variants pass and fail, a run
/// that fails, one whose verdicts cannot be evaluated (skipped), one whose verdict fails
/// as expected (hw2_lp5's overshoot, by design) and one whose verdict passes where it is
/// expected to fail.
fn campaign(dir: &Path) -> Vec<PathBuf> {
    let extend = |base: &str| format!("extends = {:?}\n", config(base).display().to_string());
    vec![
        write(
            dir,
            "expected.toml",
            &format!("{}[run]\nstop_time = 12.0\n", extend("hw2_lp5")),
        ),
        write(
            dir,
            "unexpected.toml",
            &format!(
                "{}[run]\nstop_time = 12.0\n\n[verdicts.overshoot]\nexpect = \"fail\"\n\
                 reason = \"a wrong expectation\"\n",
                extend("hw2_lp10")
            ),
        ),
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

const CASES: [&str; 7] = [
    "expected",
    "fails",
    "passes",
    "skipped",
    "swept/L_p=10",
    "swept/L_p=5",
    "unexpected",
];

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
            c["timestamp"] = Value::Null;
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
                    (_, "time" | "timestamp", _) => "T".to_string(),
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

/// Validates JUnit files against tests/python/junit.xsd (the Ant/Jenkins layout, with
/// timestamp and hostname) with lxml, in the tests' Python environment (lxml is pinned
/// there for FMPy).
fn assert_valid_junit(files: &[&Path]) {
    let python = common::python::venv("python-venv", "requirements.txt", "lxml")
        .unwrap_or_else(|e| panic!("{e}"));
    let output = std::process::Command::new(python)
        .arg(repo().join("tests/python/validate_junit.py"))
        .args(files)
        .bounded_output()
        .expect("python runs");
    assert!(
        output.status.success(),
        "JUnit not valid against tests/python/junit.xsd:\n{}{}",
        String::from_utf8_lossy(&output.stdout),
        String::from_utf8_lossy(&output.stderr)
    );
}

/// The elements among a node's children.
fn elements<'a, 'i>(node: roxmltree::Node<'a, 'i>) -> Vec<roxmltree::Node<'a, 'i>> {
    node.children().filter(|n| n.is_element()).collect()
}

/// The `<properties>` of a suite or case, as (name, value).
fn properties<'a>(node: roxmltree::Node<'a, '_>) -> Vec<(&'a str, &'a str)> {
    elements(node)
        .into_iter()
        .filter(|n| n.tag_name().name() == "properties")
        .flat_map(elements)
        .map(|p| (p.attribute("name").unwrap(), p.attribute("value").unwrap()))
        .collect()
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
        stdout.contains(
            "7 cases: 3 passed (1 verdict failed as expected), 2 failed, 1 errors, 1 skipped"
        ),
        "{stdout}"
    );
    assert!(
        stdout.contains(
            "unexpected: overshoot: passed, but is expected to fail (a wrong expectation)"
        ),
        "{stdout}"
    );
    let r = results(&out);
    let cases = r["cases"].as_array().unwrap();
    let names: Vec<&str> = cases.iter().map(|c| c["name"].as_str().unwrap()).collect();
    assert_eq!(names, CASES, "cases sorted by name");
    let case = |name: &str| cases.iter().find(|c| c["name"] == name).unwrap();
    let status = |name: &str| case(name)["status"].as_str().unwrap().to_string();
    assert_eq!(status("passes"), "passed");
    assert_eq!(status("swept/L_p=10"), "passed");
    assert_eq!(status("swept/L_p=5"), "failed");
    assert_eq!(status("fails"), "error");
    assert_eq!(status("skipped"), "skipped");
    assert_eq!(status("expected"), "passed");
    assert_eq!(status("unexpected"), "failed");
    for c in cases {
        let folder = out.join(c["run_dir"].as_str().unwrap());
        assert!(
            folder.join("summary.json").is_file(),
            "{}",
            folder.display()
        );
        assert!(!c["hostname"].as_str().unwrap().is_empty());
    }

    // The JUnit shape every CI server reads: one suite per case, one test case per
    // verdict (or `run` for a run that did not complete).
    assert_valid_junit(&[&junit]);
    let xml = std::fs::read_to_string(&junit).expect("the JUnit file");
    let doc = roxmltree::Document::parse(&xml).expect("well-formed XML");
    let root = doc.root_element();
    assert_eq!(root.tag_name().name(), "testsuites");
    let suites = elements(root);
    let suite_names: Vec<&str> = suites.iter().filter_map(|s| s.attribute("name")).collect();
    assert_eq!(
        suite_names,
        [
            "expected",
            "fails",
            "passes",
            "skipped",
            "swept.L_p=10",
            "swept.L_p=5",
            "unexpected"
        ]
    );
    let (mut tests, mut failures, mut errors, mut skipped) = (0, 0, 0, 0);
    for (suite, c) in suites.iter().zip(cases) {
        let class = suite.attribute("name").unwrap();
        let suite_properties = properties(*suite);
        assert!(suite_properties.contains(&("config", c["config"].as_str().unwrap())));
        assert!(suite_properties
            .iter()
            .any(|(n, v)| *n == "run_folder" && v.ends_with(c["run_dir"].as_str().unwrap())));
        let stamp = suite.attribute("timestamp").unwrap();
        assert_eq!(stamp, c["timestamp"].as_str().unwrap());
        assert_eq!(suite.attribute("hostname"), c["hostname"].as_str());
        let testcases: Vec<_> = elements(*suite)
            .into_iter()
            .filter(|n| n.tag_name().name() == "testcase")
            .collect();
        let verdict_names: Vec<&str> = c["verdicts"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v["name"].as_str().unwrap())
            .collect();
        let case_names: Vec<&str> = testcases
            .iter()
            .filter_map(|t| t.attribute("name"))
            .collect();
        if c["status"] == "error" {
            assert_eq!(case_names, ["run"], "{class}");
        } else {
            assert_eq!(case_names, verdict_names, "{class}");
        }
        let mut suite_counts = (0, 0, 0, 0);
        for t in &testcases {
            assert_eq!(t.attribute("classname"), Some(class));
            let outcome: Vec<&str> = elements(*t)
                .iter()
                .map(|n| n.tag_name().name())
                .filter(|n| *n != "properties" && *n != "system-out")
                .collect();
            suite_counts.0 += 1;
            match outcome.as_slice() {
                ["failure"] => suite_counts.1 += 1,
                ["error"] => suite_counts.2 += 1,
                ["skipped"] => suite_counts.3 += 1,
                [] => {}
                other => panic!("{class}: {other:?}"),
            }
        }
        let count = |a: &str| suite.attribute(a).unwrap().parse::<usize>().unwrap();
        assert_eq!(
            (
                count("tests"),
                count("failures"),
                count("errors"),
                count("skipped")
            ),
            suite_counts,
            "{class}"
        );
        tests += suite_counts.0;
        failures += suite_counts.1;
        errors += suite_counts.2;
        skipped += suite_counts.3;
    }
    let count = |a: &str| root.attribute(a).unwrap().parse::<usize>().unwrap();
    assert_eq!(
        (
            count("tests"),
            count("failures"),
            count("errors"),
            count("skipped")
        ),
        (tests, failures, errors, skipped)
    );
    assert_eq!((failures, errors, skipped), (2, 1, 1));

    let testcase = |class: &str, name: &str| {
        let suite = suites
            .iter()
            .find(|s| s.attribute("name") == Some(class))
            .unwrap();
        elements(*suite)
            .into_iter()
            .find(|t| t.tag_name().name() == "testcase" && t.attribute("name") == Some(name))
            .unwrap_or_else(|| panic!("no test case {class} {name}"))
    };
    // A child's type, message and text.
    let child = |t: roxmltree::Node<'_, '_>, tag: &str| {
        let own = |x: Option<&str>| x.map(str::to_string);
        elements(t)
            .into_iter()
            .find(|n| n.tag_name().name() == tag)
            .map(|n| {
                (
                    own(n.attribute("type")),
                    own(n.attribute("message")),
                    own(n.text()),
                )
            })
    };
    // A verdict failed: its value vs its limit, and its message.
    let (kind, message, text) = child(testcase("swept.L_p=5", "overshoot"), "failure").unwrap();
    assert_eq!(kind.as_deref(), Some("verdict"));
    let message = message.unwrap();
    assert!(
        message.starts_with("35.63 % vs <= 10 %: ") && message.contains("above 10 %"),
        "{message}"
    );
    let text = text.unwrap_or_default();
    // Escaped on the way in, the same text on the way out.
    assert!(
        text.contains("crosses <the> path & \"more\" 'than' 10 %") && text.contains("run folder: "),
        "{text}"
    );
    assert!(properties(suites[5]).contains(&("set", "components.tracking.L_p=5")));
    // The same verdict expected to fail: a passing case that says so.
    let expected = testcase("expected", "overshoot");
    assert_eq!(child(expected, "failure"), None);
    let reason = case("expected")["verdicts"]
        .as_array()
        .unwrap()
        .iter()
        .find(|v| v["name"] == "overshoot")
        .unwrap()["reason"]
        .as_str()
        .unwrap()
        .to_string();
    assert!(reason.contains("short preview"), "{reason}");
    assert_eq!(
        properties(expected),
        [("expected", format!("fail: {reason}").as_str())]
    );
    let (_, _, out_text) = child(expected, "system-out").unwrap();
    assert!(
        out_text
            .as_deref()
            .unwrap()
            .starts_with(&format!("failed as expected ({reason}): ")),
        "{out_text:?}"
    );
    // Passing where it is expected to fail: a failure of its own type.
    let (kind, message, _) = child(testcase("unexpected", "overshoot"), "failure").unwrap();
    assert_eq!(kind.as_deref(), Some("unexpected-pass"));
    assert!(
        message
            .as_deref()
            .unwrap()
            .contains("passed, but is expected to fail (a wrong expectation)"),
        "{message:?}"
    );
    // Not evaluated: skipped, saying why.
    let (_, message, _) = child(testcase("skipped", "later"), "skipped").unwrap();
    assert!(
        message.as_deref().unwrap().starts_with("not evaluated: "),
        "{message:?}"
    );
    // A run that did not complete: one case `run` with the error.
    let (kind, message, _) = child(testcase("fails", "run"), "error").unwrap();
    assert_eq!(kind.as_deref(), Some("run"));
    assert!(
        message.as_deref().unwrap().contains("is inf"),
        "{message:?}"
    );
}

/// `orchestrator test configs/*.toml` is green exactly when the bench behaves as
/// documented: every failure by design is expected (tests/common FAILING_BY_DESIGN, as
/// docs/SCENARIOS.md lists them), the rest pass, and a config without verdicts is one
/// passing test case `completed`.
#[test]
fn every_shipped_config_passes_with_its_failures_by_design_expected() {
    let dir = scratch("campaign-shipped");
    let mut configs: Vec<PathBuf> = std::fs::read_dir(repo().join("configs"))
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    configs.sort();
    let junit = dir.join("shipped.xml");
    let (code, stdout, stderr) = test(
        &configs,
        &dir.join("out"),
        &["--junit", junit.to_str().unwrap()],
    );
    assert_eq!(code, Some(0), "{stdout}\n{stderr}");
    assert!(
        stdout.contains(" 0 failed, 0 errors, 0 skipped"),
        "{stdout}"
    );
    assert_valid_junit(&[&junit]);
    let r = results(&dir.join("out"));
    for c in r["cases"].as_array().unwrap() {
        let suite = c["suite"].as_str().unwrap();
        let failed: Vec<&str> = c["verdicts"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|v| v["status"] == "fail")
            .map(|v| {
                assert_eq!(v["expect"], "fail", "{}: {}", c["name"], v["name"]);
                v["name"].as_str().unwrap()
            })
            .collect();
        // Every failure is one the docs list for the config (a sweep's variant fails a
        // subset of what the docs list for its family).
        let documented: Vec<&str> = common::FAILING_BY_DESIGN
            .iter()
            .filter(|(n, _)| suite.starts_with(n.split('_').next().unwrap()))
            .flat_map(|(_, v)| v.iter().copied())
            .collect();
        for f in &failed {
            assert!(documented.contains(f), "{}: {f} fails", c["name"]);
        }
    }
    let xml = std::fs::read_to_string(&junit).unwrap();
    let doc = roxmltree::Document::parse(&xml).unwrap();
    let suite = |name: &str| {
        elements(doc.root_element())
            .into_iter()
            .find(|s| s.attribute("name") == Some(name))
            .unwrap_or_else(|| panic!("no suite {name}"))
    };
    let names = |s: roxmltree::Node<'_, '_>| -> Vec<String> {
        elements(s)
            .into_iter()
            .filter(|t| t.tag_name().name() == "testcase")
            .map(|t| t.attribute("name").unwrap().to_string())
            .collect()
    };
    assert_eq!(names(suite("hw3_70kph_0deg")), ["completed"]);
    let beta = elements(suite("hw4_s1"))
        .into_iter()
        .find(|t| t.attribute("name") == Some("beta_small"))
        .unwrap();
    assert!(properties(beta)
        .iter()
        .any(|(n, v)| *n == "expected" && v.starts_with("fail: s1 holds gamma")));
    assert!(names(suite("hw2_sweep.L_p=5")).contains(&"overshoot".to_string()));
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
        stdout.contains(
            "7 cases: 3 passed (1 verdict failed as expected), 2 failed, 1 errors, 1 skipped"
        ),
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

/// `--shard auto` takes the slice a scheduler gives in its environment: a Slurm job
/// array's task, a Kubernetes Indexed Job's completion index (with the count given), a
/// GitLab CI `parallel` node; each is the `--shard I/N` slice it names, told on stderr.
#[test]
fn a_scheduler_environment_gives_the_shard_the_flag_would() {
    let dir = scratch("campaign-shard-auto");
    let configs = campaign(&dir);
    let names = |out: &Path| -> Vec<String> {
        results(out)["cases"]
            .as_array()
            .unwrap()
            .iter()
            .map(|c| c["name"].as_str().unwrap().to_string())
            .collect()
    };
    let slurm = [
        ("SLURM_ARRAY_TASK_ID", "5"),
        ("SLURM_ARRAY_TASK_MIN", "4"),
        ("SLURM_ARRAY_TASK_MAX", "6"),
        ("SLURM_ARRAY_TASK_COUNT", "3"),
    ];
    let kubernetes = [("JOB_COMPLETION_INDEX", "2")];
    let gitlab = [("CI_NODE_INDEX", "1"), ("CI_NODE_TOTAL", "3")];
    for (name, vars, shard, index, told) in [
        ("slurm", &slurm[..], "auto", 2, "Slurm array task 5 of 4-6"),
        (
            "k8s",
            &kubernetes[..],
            "auto/3",
            3,
            "Kubernetes completion index 2 of 3",
        ),
        ("gitlab", &gitlab[..], "auto", 1, "GitLab CI node 1 of 3"),
    ] {
        let out = dir.join(name);
        let mut command = orchestrator();
        command
            .arg("test")
            .args(&configs)
            .arg("--out")
            .arg(&out)
            .args(["--in-process", "--jobs", "1", "--shard", shard]);
        for var in [
            "SLURM_ARRAY_TASK_ID",
            "JOB_COMPLETION_INDEX",
            "CI_NODE_INDEX",
        ] {
            command.env_remove(var);
        }
        command.envs(vars.iter().copied());
        let output = command.bounded_output().expect("orchestrator runs");
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert!(
            matches!(output.status.code(), Some(0 | 1 | 4)),
            "{name}: {stderr}"
        );
        assert!(
            stderr.contains(&format!("shard {index}/3 ({told})")),
            "{name}: {stderr}"
        );
        let expected: Vec<String> = CASES
            .iter()
            .skip(index - 1)
            .step_by(3)
            .map(|s| s.to_string())
            .collect();
        assert_eq!(names(&out), expected, "{name}");
        assert_eq!(results(&out)["shard"]["index"], index, "{name}");
    }
    // No scheduler in the environment: refused before anything runs.
    let mut command = orchestrator();
    command
        .arg("test")
        .args(&configs)
        .arg("--out")
        .arg(dir.join("none"))
        .args(["--in-process", "--shard", "auto"]);
    for var in [
        "SLURM_ARRAY_TASK_ID",
        "JOB_COMPLETION_INDEX",
        "CI_NODE_INDEX",
    ] {
        command.env_remove(var);
    }
    let output = command.bounded_output().expect("orchestrator runs");
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("no scheduler's slice"), "{stderr}");
}

#[test]
fn failed_verdicts_exit_4_expected_ones_0_and_a_wrong_config_runs_nothing() {
    let dir = scratch("campaign-codes");
    let configs = campaign(&dir);
    // An unexpected pass fails the campaign; a failure by design alone does not.
    let (code, stdout, _) = test(&configs[..2], &dir.join("a"), &[]);
    assert_eq!(code, Some(EXIT_VERDICT), "{stdout}");
    let (code, stdout, _) = test(&configs[..1], &dir.join("b"), &[]);
    assert_eq!(code, Some(0), "{stdout}");
    assert!(
        stdout.contains("1 cases: 1 passed (1 verdict failed as expected), 0 failed"),
        "{stdout}"
    );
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
    assert!(!dir.join("c").join("expected").exists(), "nothing ran");
    let (code, _, stderr) = test(&configs[..1], &dir.join("d"), &["--shard", "3/2"]);
    assert_eq!(code, Some(2), "{stderr}");
}

//! A test campaign's results as JUnit XML, the format CI servers render: one
//! `<testsuite>` per config (or sweep variant), one `<testcase>` per verdict.
//!
//! - `classname` is `<config>` or `<config>.<variant>`, `name` the verdict's name;
//! - a verdict that failed: `<failure type="verdict">`, its message
//!   `<value> vs <limit>: <message>`;
//! - a verdict that failed as the scenario expects (`expect = "fail"`): a passing case
//!   with the property `expected` = `fail: <reason>` and a `<system-out>` saying so;
//! - a verdict that passed where it was expected to fail: `<failure type="unexpected-pass">`;
//! - a verdict not evaluated: `<skipped>`;
//! - a run that did not complete: one case `run` with an `<error>`;
//! - a scenario without verdicts: one case `completed`, which passes when the run completed.
//!
//! Each suite has `timestamp` (when its run started, ISO 8601 in UTC, without a zone as
//! JUnit's schema has it) and `hostname`, and the properties `config`, `run_folder` and one
//! `set` per override. Verdicts are judged as the run goes, so the run's wall time is
//! shared evenly among its cases (the suite's time is the run's).
//!
//! ```xml
//! <testsuites name="simbench" tests="3" failures="0" errors="0" skipped="0" time="0.612">
//!   <testsuite name="hw4_sweep.s1" tests="3" failures="0" errors="0" skipped="0"
//!              time="0.612" timestamp="2026-12-24T03:59:14" hostname="bench">
//!     <properties>
//!       <property name="config" value="configs/hw4_sweep.toml"/>
//!       <property name="run_folder" value="runs/test/…/hw4_sweep/s1"/>
//!     </properties>
//!     <testcase classname="hw4_sweep.s1" name="beta_small" time="0.204">
//!       <properties>
//!         <property name="expected" value="fail: s1 lets beta drift"/>
//!       </properties>
//!       <system-out>failed as expected (s1 lets beta drift): …</system-out>
//!     </testcase>
//!     …
//!   </testsuite>
//! </testsuites>
//! ```

use std::fmt::Write as _;

use observers::verdicts::{Outcome, Status};
use studies::campaign::{CampaignResults, CaseResult, CaseStatus};

/// Text safe inside an XML element or attribute (XML 1.0): the five special characters
/// escaped, characters XML cannot hold replaced by U+FFFD, and (in attributes) line
/// breaks and tabs as character references so that parsers keep them.
pub fn escape(text: &str, attribute: bool) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' if attribute => out.push_str("&quot;"),
            '\'' if attribute => out.push_str("&apos;"),
            '\n' if attribute => out.push_str("&#10;"),
            '\r' => out.push_str("&#13;"),
            '\t' if attribute => out.push_str("&#9;"),
            '\n' | '\t' => out.push(c),
            c if (c as u32) < 0x20 || c == '\u{FFFE}' || c == '\u{FFFF}' => out.push('\u{FFFD}'),
            c => out.push(c),
        }
    }
    out
}

fn attribute(name: &str, value: &str) -> String {
    format!(" {name}=\"{}\"", escape(value, true))
}

fn seconds(t: f64) -> String {
    format!("{t:.3}")
}

/// How one JUnit test case ended.
enum End<'a> {
    Passed,
    /// Failed as the scenario expects, for this reason.
    ExpectedFailure(&'a str),
    /// `type`, message, body.
    Failure(&'static str, String, String),
    Skipped(String),
    /// The run did not complete: message, body.
    Error(String, String),
}

/// One `<testcase>`.
struct TestCase<'a> {
    name: &'a str,
    end: End<'a>,
}

/// The test cases of one campaign case (a config or a variant).
fn test_cases(case: &CaseResult) -> Vec<TestCase<'_>> {
    let folder = format!("run folder: {}", case.run_dir.display());
    if case.status == CaseStatus::Error {
        let error = case.error.as_deref().unwrap_or("the run did not complete");
        let first = error.lines().next().unwrap_or(error).to_string();
        return vec![TestCase {
            name: "run",
            end: End::Error(first, format!("{error}\n{folder}")),
        }];
    }
    if case.verdicts.is_empty() {
        // A failed case whose summary gave no verdicts must not turn green here.
        let end = match case.status {
            CaseStatus::Failed => End::Failure(
                "verdict",
                format!(
                    "the run ended with exit code {:?} but its summary holds no verdicts",
                    case.exit_code
                ),
                folder,
            ),
            _ => End::Passed,
        };
        return vec![TestCase {
            name: "completed",
            end,
        }];
    }
    case.verdicts
        .iter()
        .map(|v| TestCase {
            name: &v.name,
            end: verdict_end(v, &folder),
        })
        .collect()
}

fn verdict_end<'a>(v: &'a Outcome, folder: &str) -> End<'a> {
    let value = if v.shown.is_empty() { "-" } else { &v.shown };
    let limit = if v.limit.is_empty() { "-" } else { &v.limit };
    let body = |what: &str| {
        let mut text = format!("{what}\n");
        if let Some(d) = &v.description {
            let _ = writeln!(text, "{}: {d}", v.name);
        }
        text + folder
    };
    if v.expected_failure() {
        End::ExpectedFailure(v.reason.as_deref().unwrap_or(""))
    } else if v.unexpected_pass() {
        let reason = v.reason.as_deref().unwrap_or("");
        End::Failure(
            "unexpected-pass",
            format!(
                "{value} vs {limit}: passed, but is expected to fail ({reason}): {}",
                v.message
            ),
            body(&v.message),
        )
    } else if v.failed() {
        End::Failure(
            "verdict",
            format!("{value} vs {limit}: {}", v.message),
            body(&v.message),
        )
    } else if v.status == Status::NotEvaluated {
        End::Skipped(format!("not evaluated: {}", v.message))
    } else {
        End::Passed
    }
}

/// The tallies of a group of test cases.
#[derive(Default)]
struct Counts {
    tests: usize,
    failures: usize,
    errors: usize,
    skipped: usize,
    time: f64,
}

impl Counts {
    fn of(cases: &[TestCase], time: f64) -> Counts {
        let mut counts = Counts {
            time,
            ..Counts::default()
        };
        for c in cases {
            counts.tests += 1;
            match c.end {
                End::Failure(..) => counts.failures += 1,
                End::Error(..) => counts.errors += 1,
                End::Skipped(_) => counts.skipped += 1,
                End::Passed | End::ExpectedFailure(_) => {}
            }
        }
        counts
    }

    fn add(&mut self, other: &Counts) {
        self.tests += other.tests;
        self.failures += other.failures;
        self.errors += other.errors;
        self.skipped += other.skipped;
        self.time += other.time;
    }

    fn attributes(&self) -> String {
        [
            attribute("tests", &self.tests.to_string()),
            attribute("failures", &self.failures.to_string()),
            attribute("errors", &self.errors.to_string()),
            attribute("skipped", &self.skipped.to_string()),
            attribute("time", &seconds(self.time)),
        ]
        .concat()
    }
}

/// `hw4_sweep.s1` for a variant, `hw4_s1` for a config without a sweep.
fn class_name(case: &CaseResult) -> String {
    match case.name.strip_prefix(&format!("{}/", case.suite)) {
        Some(variant) => format!("{}.{variant}", case.suite),
        None => case.name.clone(),
    }
}

/// The campaign's results as a JUnit XML document.
pub fn write(results: &CampaignResults) -> String {
    let mut total = Counts::default();
    let mut suites = String::new();
    for case in &results.cases {
        let tests = test_cases(case);
        let counts = Counts::of(&tests, case.time_s);
        total.add(&counts);
        write_suite(&mut suites, case, &tests, &counts);
    }
    let mut xml = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let _ = writeln!(
        xml,
        "<testsuites{}{}>",
        attribute("name", "simbench"),
        total.attributes()
    );
    xml.push_str(&suites);
    xml.push_str("</testsuites>\n");
    xml
}

fn write_suite(xml: &mut String, case: &CaseResult, tests: &[TestCase], counts: &Counts) {
    let class = class_name(case);
    let hostname = if case.hostname.is_empty() {
        "localhost"
    } else {
        &case.hostname
    };
    let mut suite = format!(
        "  <testsuite{}{}",
        attribute("name", &class),
        counts.attributes()
    );
    // Results written before timestamps were kept have none to give.
    if !case.timestamp.is_empty() {
        suite.push_str(&attribute("timestamp", &case.timestamp));
    }
    suite.push_str(&attribute("hostname", hostname));
    let _ = writeln!(xml, "{suite}>");
    xml.push_str("    <properties>\n");
    let mut property = |name: &str, value: &str| {
        let _ = writeln!(
            xml,
            "      <property{}{}/>",
            attribute("name", name),
            attribute("value", value)
        );
    };
    property("config", &case.config.display().to_string());
    property("run_folder", &case.run_dir.display().to_string());
    for o in &case.overrides {
        property("set", o);
    }
    xml.push_str("    </properties>\n");
    let time = seconds(case.time_s / tests.len().max(1) as f64);
    for t in tests {
        let _ = write!(
            xml,
            "    <testcase{}{}{}",
            attribute("classname", &class),
            attribute("name", t.name),
            attribute("time", &time)
        );
        match &t.end {
            End::Passed => xml.push_str("/>\n"),
            End::ExpectedFailure(reason) => {
                xml.push_str(">\n      <properties>\n");
                let _ = writeln!(
                    xml,
                    "        <property{}{}/>",
                    attribute("name", "expected"),
                    attribute("value", &format!("fail: {reason}"))
                );
                xml.push_str("      </properties>\n");
                let message = case
                    .verdicts
                    .iter()
                    .find(|v| v.name == t.name)
                    .map_or("", |v| v.message.as_str());
                let _ = writeln!(
                    xml,
                    "      <system-out>{}</system-out>",
                    escape(&format!("failed as expected ({reason}): {message}"), false)
                );
                xml.push_str("    </testcase>\n");
            }
            End::Failure(kind, message, body) => {
                let _ = writeln!(
                    xml,
                    ">\n      <failure{}{}>{}</failure>\n    </testcase>",
                    attribute("message", message),
                    attribute("type", kind),
                    escape(body, false)
                );
            }
            End::Skipped(message) => {
                let _ = writeln!(
                    xml,
                    ">\n      <skipped{}/>\n    </testcase>",
                    attribute("message", message)
                );
            }
            End::Error(message, body) => {
                let _ = writeln!(
                    xml,
                    ">\n      <error{}{}>{}</error>\n    </testcase>",
                    attribute("message", message),
                    attribute("type", "run"),
                    escape(body, false)
                );
            }
        }
    }
    xml.push_str("  </testsuite>\n");
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::PathBuf;

    fn outcome(name: &str, status: Status, expect_failure: Option<&str>) -> Outcome {
        Outcome {
            name: name.into(),
            description: None,
            check: "max".into(),
            signal: "plant.beta".into(),
            status,
            value: Some(0.28),
            unit: "rad".into(),
            shown: "16.26 deg".into(),
            time: Some(10.0),
            min: None,
            max: Some(0.17),
            limit: "<= 10 deg".into(),
            message: "largest plant.beta = 16.26 deg".into(),
            expect: Default::default(),
            reason: None,
            as_expected: true,
        }
        .expecting(expect_failure)
    }

    fn case(name: &str, status: CaseStatus, verdicts: Vec<Outcome>) -> CaseResult {
        CaseResult {
            name: name.into(),
            suite: name.split('/').next().unwrap().into(),
            config: PathBuf::from("configs/x.toml"),
            overrides: Vec::new(),
            status,
            exit_code: Some(if status == CaseStatus::Failed { 4 } else { 0 }),
            run_dir: PathBuf::from("runs/test/x"),
            time_s: 1.0,
            error: None,
            verdicts,
            timestamp: "2026-12-24T03:59:14".into(),
            hostname: "bench".into(),
        }
    }

    #[test]
    fn one_test_case_per_verdict_with_expectations() {
        let results = CampaignResults {
            shard: None,
            campaign_cases: Vec::new(),
            cases: vec![
                case(
                    "sweep/s1",
                    CaseStatus::Passed,
                    vec![
                        outcome("beta_small", Status::Fail, Some("s1 drifts")),
                        outcome("holds", Status::Pass, None),
                    ],
                ),
                case(
                    "wrong",
                    CaseStatus::Failed,
                    vec![outcome("beta_small", Status::Pass, Some("s1 drifts"))],
                ),
                case("lost", CaseStatus::Failed, Vec::new()),
                case("plane", CaseStatus::Passed, Vec::new()),
            ],
        };
        let xml = write(&results);
        assert!(xml.contains(
            "<testsuites name=\"simbench\" tests=\"5\" failures=\"2\" errors=\"0\" skipped=\"0\" time=\"4.000\">"
        ), "{xml}");
        assert!(xml.contains(
            "<testsuite name=\"sweep.s1\" tests=\"2\" failures=\"0\" errors=\"0\" skipped=\"0\" time=\"1.000\" timestamp=\"2026-12-24T03:59:14\" hostname=\"bench\">"
        ), "{xml}");
        assert!(xml.contains(
            "<testcase classname=\"sweep.s1\" name=\"beta_small\" time=\"0.500\">\n      <properties>\n        <property name=\"expected\" value=\"fail: s1 drifts\"/>"
        ), "{xml}");
        assert!(xml.contains(
            "<system-out>failed as expected (s1 drifts): largest plant.beta = 16.26 deg</system-out>"
        ), "{xml}");
        assert!(xml.contains(
            "<failure message=\"16.26 deg vs &lt;= 10 deg: passed, but is expected to fail (s1 drifts): largest plant.beta = 16.26 deg\" type=\"unexpected-pass\">"
        ), "{xml}");
        // A failed case without verdicts stays a failure; a passed one is `completed`.
        assert!(
            xml.contains(
                "<testcase classname=\"lost\" name=\"completed\" time=\"1.000\">\n      <failure"
            ),
            "{xml}"
        );
        assert!(
            xml.contains("<testcase classname=\"plane\" name=\"completed\" time=\"1.000\"/>"),
            "{xml}"
        );
    }

    #[test]
    fn special_characters_are_escaped() {
        assert_eq!(
            escape("a<b>&\"c\"'d'", true),
            "a&lt;b&gt;&amp;&quot;c&quot;&apos;d&apos;"
        );
        assert_eq!(escape("x\ny\tz", true), "x&#10;y&#9;z");
        assert_eq!(escape("x\ny", false), "x\ny");
        assert_eq!(escape("bell\u{7}", false), "bell\u{FFFD}");
        assert_eq!(escape("β ≤ 10°", true), "β ≤ 10°");
    }
}

//! A test campaign's results as JUnit XML, the format CI servers render: one
//! `<testsuite>` per config, one `<testcase>` per config or sweep variant, each verdict a
//! `<property>` of its case, a failed verdict a `<failure>`, a run that did not complete
//! an `<error>`, a case none of whose verdicts could be evaluated `<skipped>`.
//!
//! ```xml
//! <testsuites name="simbench" tests="2" failures="1" errors="0" skipped="0" time="0.612">
//!   <testsuite name="hw4_sweep" tests="2" failures="1" errors="0" skipped="0" time="0.612">
//!     <testcase name="s1" classname="hw4_sweep" time="0.305">
//!       <properties>
//!         <property name="config" value="configs/hw4_sweep.toml"/>
//!         <property name="run_folder" value="runs/test/…/hw4_sweep/s1"/>
//!         <property name="verdict.beta_small" value="fail: largest |plant.beta| … above 10 deg"/>
//!       </properties>
//!       <failure type="verdict" message="1 verdict failed: beta_small">…</failure>
//!     </testcase>
//!   </testsuite>
//! </testsuites>
//! ```

use std::collections::BTreeMap;
use std::fmt::Write as _;

use observers::verdicts::Status;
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

/// The tallies of a group of cases.
#[derive(Default)]
struct Counts {
    tests: usize,
    failures: usize,
    errors: usize,
    skipped: usize,
    time: f64,
}

impl Counts {
    fn add(&mut self, case: &CaseResult) {
        self.tests += 1;
        self.time += case.time_s;
        match case.status {
            CaseStatus::Failed => self.failures += 1,
            CaseStatus::Error => self.errors += 1,
            CaseStatus::Skipped => self.skipped += 1,
            CaseStatus::Passed => {}
        }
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

/// The campaign's results as a JUnit XML document.
pub fn write(results: &CampaignResults) -> String {
    let mut suites: BTreeMap<&str, Vec<&CaseResult>> = BTreeMap::new();
    let mut total = Counts::default();
    for case in &results.cases {
        suites.entry(case.suite.as_str()).or_default().push(case);
        total.add(case);
    }
    let mut xml = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let _ = writeln!(
        xml,
        "<testsuites{}{}>",
        attribute("name", "simbench"),
        total.attributes()
    );
    for (suite, cases) in suites {
        let mut counts = Counts::default();
        cases.iter().for_each(|c| counts.add(c));
        let _ = writeln!(
            xml,
            "  <testsuite{}{}>",
            attribute("name", suite),
            counts.attributes()
        );
        for case in cases {
            write_case(&mut xml, case);
        }
        xml.push_str("  </testsuite>\n");
    }
    xml.push_str("</testsuites>\n");
    xml
}

fn write_case(xml: &mut String, case: &CaseResult) {
    let short = case
        .name
        .strip_prefix(&format!("{}/", case.suite))
        .unwrap_or(&case.name);
    let _ = writeln!(
        xml,
        "    <testcase{}{}{}>",
        attribute("name", short),
        attribute("classname", &case.suite),
        attribute("time", &seconds(case.time_s))
    );
    xml.push_str("      <properties>\n");
    let mut property = |name: &str, value: &str| {
        let _ = writeln!(
            xml,
            "        <property{}{}/>",
            attribute("name", name),
            attribute("value", value)
        );
    };
    property("config", &case.config.display().to_string());
    property("run_folder", &case.run_dir.display().to_string());
    for o in &case.overrides {
        property("set", o);
    }
    for v in &case.verdicts {
        let status = match v.status {
            Status::Pass => "pass",
            Status::Fail => "fail",
            Status::NotEvaluated => "not evaluated",
            Status::Measured => "measured",
        };
        property(
            &format!("verdict.{}", v.name),
            &format!("{status}: {}", v.message),
        );
    }
    xml.push_str("      </properties>\n");
    let folder = format!("run folder: {}", case.run_dir.display());
    match case.status {
        CaseStatus::Failed => {
            let failed: Vec<&str> = case
                .verdicts
                .iter()
                .filter(|v| v.failed())
                .map(|v| v.name.as_str())
                .collect();
            let message = format!(
                "{} verdict{} failed: {}",
                failed.len(),
                if failed.len() == 1 { "" } else { "s" },
                failed.join(", ")
            );
            let mut body = String::new();
            for v in case.verdicts.iter().filter(|v| v.failed()) {
                let _ = writeln!(body, "{}: {}", v.name, v.message);
            }
            body.push_str(&folder);
            let _ = writeln!(
                xml,
                "      <failure{}{}>{}</failure>",
                attribute("type", "verdict"),
                attribute("message", &message),
                escape(&body, false)
            );
        }
        CaseStatus::Error => {
            let error = case.error.as_deref().unwrap_or("the run did not complete");
            let first = error.lines().next().unwrap_or(error);
            let _ = writeln!(
                xml,
                "      <error{}{}>{}</error>",
                attribute("type", "run"),
                attribute("message", first),
                escape(&format!("{error}\n{folder}"), false)
            );
        }
        CaseStatus::Skipped => {
            let _ = writeln!(
                xml,
                "      <skipped{}/>",
                attribute("message", "no verdict could be evaluated")
            );
        }
        CaseStatus::Passed => {}
    }
    xml.push_str("    </testcase>\n");
}

#[cfg(test)]
mod tests {
    use super::escape;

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

//! JUnit XML of a run: one `testsuite` per scenario × pipeline, one `testcase` per trial;
//! a failed trial's `failure` carries its reason and seed, so CI systems list it.

use doorsim_runner::{Outcome, TrialResult};
use doorsim_stack::Pipeline;
use std::fmt::Write as _;

/// Escapes text for an XML attribute or element.
fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            c => out.push(c),
        }
    }
    out
}

/// The JUnit XML document for `results`, suites in `order`. Times are simulated seconds.
pub fn junit_xml(order: &[(String, Pipeline)], results: &[TrialResult]) -> String {
    let mut out = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let failures_total = results
        .iter()
        .filter(|r| r.outcome == Outcome::Failure)
        .count();
    let _ = writeln!(
        out,
        "<testsuites name=\"doorsim\" tests=\"{}\" failures=\"{failures_total}\">",
        results.len()
    );
    for (name, pipeline) in order {
        let rows: Vec<&TrialResult> = results
            .iter()
            .filter(|r| &r.scenario == name && r.pipeline == *pipeline)
            .collect();
        let failures = rows
            .iter()
            .filter(|r| r.outcome == Outcome::Failure)
            .count();
        let time: f64 = rows.iter().map(|r| r.time_s).sum();
        let suite = escape(&format!("{name} [{}]", pipeline.name()));
        let _ = writeln!(
            out,
            "  <testsuite name=\"{suite}\" tests=\"{}\" failures=\"{failures}\" time=\"{time:.3}\">",
            rows.len()
        );
        for r in rows {
            let _ = write!(
                out,
                "    <testcase classname=\"{suite}\" name=\"trial {}\" time=\"{:.3}\"",
                r.trial, r.time_s
            );
            match r.outcome {
                Outcome::Success => out.push_str("/>\n"),
                Outcome::Failure => {
                    let reason = escape(
                        &r.reason
                            .map_or_else(|| "failure".to_string(), |r| r.to_string()),
                    );
                    let _ = writeln!(
                        out,
                        ">\n      <failure message=\"{reason}\" type=\"{reason}\">{reason}: scenario {}, pipeline {}, trial {}, seed {} (0x{:016x}), at t = {:.2} s, stage {}</failure>\n    </testcase>",
                        escape(&r.scenario),
                        r.pipeline.name(),
                        r.trial,
                        r.seed,
                        r.seed,
                        r.time_s,
                        r.stage
                    );
                }
            }
        }
        out.push_str("  </testsuite>\n");
    }
    out.push_str("</testsuites>\n");
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escaping_covers_the_five_xml_characters() {
        assert_eq!(escape("a<b>&\"'"), "a&lt;b&gt;&amp;&quot;&apos;");
    }
}

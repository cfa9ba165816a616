//! JUnit XML of a run for CI: one `testcase` per scenario × pipeline row, which fails when
//! the row is significantly worse than the baseline (`compare`) or below the scenario's
//! `min_success_rate` — a stack that fails some trials is not a broken build, a stack
//! that got worse is. Each trial is a property of its row (failed ones with reason, seed
//! and stage), and `time` is the row's wall-clock seconds.

use crate::compare::{Comparison, Verdict};
use crate::report::{RunSummary, RunTiming, ScenarioSummary};
use doorsim_runner::{Outcome, TrialResult};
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

/// What the JUnit rows are checked against.
#[derive(Debug, Clone, Default)]
pub struct RowChecks<'a> {
    /// `compare`'s rows against a baseline, when one was given.
    pub comparison: Option<&'a [Comparison]>,
    /// The significance level of the comparison.
    pub alpha: f64,
    /// Each row's minimum success rate, by (scenario, pipeline name), where set.
    pub min_success_rate: Vec<((String, String), f64)>,
}

/// Why a row fails, if it does.
fn row_failure(row: &ScenarioSummary, checks: &RowChecks<'_>) -> Option<String> {
    let pipeline = row.pipeline.name();
    let key = (row.name.clone(), pipeline.to_string());
    let mut why = Vec::new();
    if let Some(&(_, min)) = checks.min_success_rate.iter().find(|(k, _)| *k == key)
        && row.success_rate < min
    {
        why.push(format!(
            "success rate {:.1} % ({}/{}) is below the minimum {:.1} %",
            100.0 * row.success_rate,
            row.successes,
            row.trials,
            100.0 * min
        ));
    }
    let compared = checks
        .comparison
        .into_iter()
        .flatten()
        .find(|c| c.name == row.name && c.pipeline == pipeline);
    if let Some(c) = compared
        && c.verdict == Verdict::Worse
    {
        let mut text = format!(
            "significantly worse than the baseline at α = {} (p = {:.4})",
            checks.alpha,
            c.p_worse.unwrap_or(1.0)
        );
        for m in &c.metric_regressions {
            text.push_str(&format!("; {m}"));
        }
        why.push(text);
    }
    (!why.is_empty()).then(|| why.join("; "))
}

/// A trial as a property value: its outcome, and for a failure the reason, seed, time and
/// stage.
fn trial_value(r: &TrialResult) -> String {
    match r.outcome {
        Outcome::Success => format!("success at t = {:.2} s", r.time_s),
        Outcome::Failure => format!(
            "{} at t = {:.2} s in stage {}, seed {} (0x{:016x})",
            r.reason
                .map_or_else(|| "failure".to_string(), |r| r.to_string()),
            r.time_s,
            r.stage,
            r.seed,
            r.seed
        ),
    }
}

/// The JUnit XML document of a run: its summary rows, each checked by `checks`, with the
/// trials of `results` as properties and the wall-clock seconds of `timing`. Baseline rows
/// missing from the run are failing test cases of their own.
pub fn junit_xml(
    summary: &RunSummary,
    timing: &RunTiming,
    results: &[TrialResult],
    checks: &RowChecks<'_>,
) -> String {
    let rows = &summary.scenarios;
    let missing: Vec<&Comparison> = checks
        .comparison
        .into_iter()
        .flatten()
        .filter(|c| c.verdict == Verdict::Missing)
        .collect();
    let failed: Vec<Option<String>> = rows.iter().map(|r| row_failure(r, checks)).collect();
    let failures = failed.iter().flatten().count() + missing.len();
    let tests = rows.len() + missing.len();
    let mut out = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let _ = writeln!(
        out,
        "<testsuites name=\"doorsim\" tests=\"{tests}\" failures=\"{failures}\">"
    );
    let _ = writeln!(
        out,
        "  <testsuite name=\"doorsim\" tests=\"{tests}\" failures=\"{failures}\">"
    );
    for (row, failure) in rows.iter().zip(&failed) {
        let wall = timing
            .rows
            .iter()
            .find(|t| t.name == row.name && t.pipeline == row.pipeline)
            .map_or(0.0, |t| t.wall_time_s);
        let _ = writeln!(
            out,
            "    <testcase classname=\"{}\" name=\"{}\" time=\"{wall:.3}\">",
            escape(&row.name),
            row.pipeline.name()
        );
        write_properties(&mut out, row, results);
        if let Some(why) = failure {
            let why = escape(why);
            let _ = writeln!(
                out,
                "      <failure message=\"{why}\" type=\"regression\">{why}</failure>"
            );
        }
        out.push_str("    </testcase>\n");
    }
    for c in missing {
        let _ = writeln!(
            out,
            "    <testcase classname=\"{}\" name=\"{}\" time=\"0\">\n      <failure message=\"missing from the current run\" type=\"missing\">in the baseline but missing from the current run</failure>\n    </testcase>",
            escape(&c.name),
            escape(&c.pipeline)
        );
    }
    out.push_str("  </testsuite>\n</testsuites>\n");
    out
}

fn write_properties(out: &mut String, row: &ScenarioSummary, results: &[TrialResult]) {
    out.push_str("      <properties>\n");
    let mut property = |name: &str, value: &str| {
        let _ = writeln!(
            out,
            "        <property name=\"{}\" value=\"{}\"/>",
            escape(name),
            escape(value)
        );
    };
    property("trials", &row.trials.to_string());
    property("successes", &row.successes.to_string());
    property(
        "success_rate",
        &format!(
            "{:.4} (Wilson 95 %: {:.4}–{:.4})",
            row.success_rate, row.ci95[0], row.ci95[1]
        ),
    );
    for (reason, n) in &row.failures {
        property(&format!("failures {reason}"), &n.to_string());
    }
    for r in results
        .iter()
        .filter(|r| r.scenario == row.name && r.pipeline == row.pipeline)
    {
        property(&format!("trial {}", r.trial), &trial_value(r));
    }
    out.push_str("      </properties>\n");
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escaping_covers_the_five_xml_characters() {
        assert_eq!(escape("a<b>&\"'"), "a&lt;b&gt;&amp;&quot;&apos;");
    }
}

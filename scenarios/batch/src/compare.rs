//! `doorsim compare`: success-rate regression of a run against a baseline summary, by
//! one-sided Fisher exact tests per scenario × pipeline, and metric means against the
//! tolerances the baseline names.

use crate::report::{RunSummary, ScenarioSummary};
use serde::Serialize;
use statrs::distribution::{DiscreteCDF, Hypergeometric};

/// What a row's comparison found.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    /// No significant change, metrics within tolerance.
    Same,
    /// Significantly lower success rate, or a metric beyond its tolerance.
    Worse,
    /// Significantly higher success rate: raise the baseline.
    Better,
    /// In the baseline, not in the current run.
    Missing,
    /// In the current run only.
    New,
}

/// One row of the comparison.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Comparison {
    /// Scenario name.
    pub name: String,
    /// Pipeline name.
    pub pipeline: String,
    /// Baseline successes / trials.
    pub baseline: Option<(u64, u64)>,
    /// Current successes / trials.
    pub current: Option<(u64, u64)>,
    /// Current minus baseline rate.
    pub difference: Option<f64>,
    /// One-sided p-value that the current rate is lower (Fisher exact).
    pub p_worse: Option<f64>,
    /// One-sided p-value that the current rate is higher.
    pub p_better: Option<f64>,
    /// Metrics beyond their tolerance, described.
    pub metric_regressions: Vec<String>,
    /// The verdict.
    pub verdict: Verdict,
}

/// One-sided Fisher exact p-values (worse, better) for `current` successes out of `n_c`
/// against `baseline` successes out of `n_b`: under equal rates, the current successes are
/// hypergeometric given the total.
pub fn fisher_one_sided(baseline: (u64, u64), current: (u64, u64)) -> (f64, f64) {
    let ((s_b, n_b), (s_c, n_c)) = (baseline, current);
    let Ok(h) = Hypergeometric::new(n_b + n_c, s_b + s_c, n_c) else {
        return (1.0, 1.0);
    };
    let worse = h.cdf(s_c);
    let better = if s_c == 0 { 1.0 } else { 1.0 - h.cdf(s_c - 1) };
    (worse.clamp(0.0, 1.0), better.clamp(0.0, 1.0))
}

fn metric_regressions(
    base: &ScenarioSummary,
    cur: &ScenarioSummary,
    b: &RunSummary,
) -> Vec<String> {
    let mut out = Vec::new();
    let t = b.tolerances;
    if let (Some(bm), Some(cm)) = (base.lateral_deviation_m.mean, cur.lateral_deviation_m.mean)
        && cm > bm + t.lateral_deviation_mean_m
    {
        out.push(format!(
            "lateral deviation mean {:.1} cm (n = {}) > baseline {:.1} cm (n = {}) + {:.1} cm",
            cm * 100.0,
            cur.lateral_deviation_m.count,
            bm * 100.0,
            base.lateral_deviation_m.count,
            t.lateral_deviation_mean_m * 100.0
        ));
    }
    if let (Some(bm), Some(cm)) = (base.min_clearance_m.mean, cur.min_clearance_m.mean)
        && cm < bm - t.min_clearance_mean_m
    {
        out.push(format!(
            "min clearance mean {:.1} cm (n = {}) < baseline {:.1} cm (n = {}) − {:.1} cm",
            cm * 100.0,
            cur.min_clearance_m.count,
            bm * 100.0,
            base.min_clearance_m.count,
            t.min_clearance_mean_m * 100.0
        ));
    }
    out
}

/// Compares every baseline row with the current run's row of the same scenario and
/// pipeline at significance `alpha`.
pub fn compare(baseline: &RunSummary, current: &RunSummary, alpha: f64) -> Vec<Comparison> {
    let mut rows: Vec<Comparison> = baseline
        .scenarios
        .iter()
        .map(|b| {
            let found = current
                .scenarios
                .iter()
                .find(|c| c.name == b.name && c.pipeline == b.pipeline);
            let Some(c) = found else {
                return Comparison {
                    name: b.name.clone(),
                    pipeline: b.pipeline.name().to_string(),
                    baseline: Some((b.successes, b.trials)),
                    current: None,
                    difference: None,
                    p_worse: None,
                    p_better: None,
                    metric_regressions: Vec::new(),
                    verdict: Verdict::Missing,
                };
            };
            let (p_worse, p_better) =
                fisher_one_sided((b.successes, b.trials), (c.successes, c.trials));
            let metric_regressions = metric_regressions(b, c, baseline);
            let verdict = if c.trials == 0 {
                Verdict::Missing
            } else if p_worse < alpha || !metric_regressions.is_empty() {
                Verdict::Worse
            } else if p_better < alpha {
                Verdict::Better
            } else {
                Verdict::Same
            };
            Comparison {
                name: b.name.clone(),
                pipeline: b.pipeline.name().to_string(),
                baseline: Some((b.successes, b.trials)),
                current: Some((c.successes, c.trials)),
                difference: Some(c.success_rate - b.success_rate),
                p_worse: Some(p_worse),
                p_better: Some(p_better),
                metric_regressions,
                verdict,
            }
        })
        .collect();
    for c in &current.scenarios {
        if !baseline
            .scenarios
            .iter()
            .any(|b| b.name == c.name && b.pipeline == c.pipeline)
        {
            rows.push(Comparison {
                name: c.name.clone(),
                pipeline: c.pipeline.name().to_string(),
                baseline: None,
                current: Some((c.successes, c.trials)),
                difference: None,
                p_worse: None,
                p_better: None,
                metric_regressions: Vec::new(),
                verdict: Verdict::New,
            });
        }
    }
    rows
}

/// Whether the comparison should fail CI: a row worse or missing.
pub fn is_regression(rows: &[Comparison]) -> bool {
    rows.iter()
        .any(|r| matches!(r.verdict, Verdict::Worse | Verdict::Missing))
}

/// The comparison as a table.
pub fn table(rows: &[Comparison], alpha: f64) -> String {
    let rate = |v: Option<(u64, u64)>| {
        v.map_or("-".to_string(), |(s, n)| {
            format!("{:.1}% ({s}/{n})", 100.0 * s as f64 / n.max(1) as f64)
        })
    };
    let p = |v: Option<f64>| v.map_or("-".to_string(), |p| format!("{p:.4}"));
    let mut out = format!(
        "{:<28} {:<15} {:>18} {:>18} {:>8} {:>9} {:>9}  verdict (α = {alpha})\n",
        "scenario", "pipeline", "baseline", "current", "diff", "p worse", "p better"
    );
    for r in rows {
        let verdict = match r.verdict {
            Verdict::Same => "same".to_string(),
            Verdict::Worse if r.metric_regressions.is_empty() => "WORSE".to_string(),
            Verdict::Worse => format!("WORSE: {}", r.metric_regressions.join("; ")),
            Verdict::Better => "better: raise the baseline".to_string(),
            Verdict::Missing => "MISSING from the current run".to_string(),
            Verdict::New => "new (not in baseline)".to_string(),
        };
        out.push_str(&format!(
            "{:<28} {:<15} {:>18} {:>18} {:>8} {:>9} {:>9}  {verdict}\n",
            r.name,
            r.pipeline,
            rate(r.baseline),
            rate(r.current),
            r.difference
                .map_or("-".to_string(), |d| format!("{:+.1}%", 100.0 * d)),
            p(r.p_worse),
            p(r.p_better),
        ));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fisher_matches_a_hand_computed_table() {
        // Baseline 9/10, current 3/10: P(X ≤ 3) with N = 20, K = 12, n = 10.
        // = Σ_{k=2..3} C(12,k) C(8,10−k) / C(20,10) = (66·1 + 220·8) / 184756 = 0.009883…
        let (worse, better) = fisher_one_sided((9, 10), (3, 10));
        assert!((worse - 1826.0 / 184_756.0).abs() < 1e-9, "{worse}");
        assert!(better > 0.99);
        let (worse, better) = fisher_one_sided((5, 10), (5, 10));
        assert!(worse > 0.5 && better > 0.5);
    }
}

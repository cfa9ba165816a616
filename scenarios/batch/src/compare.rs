//! `doorsim compare`: success-rate regression of a run against a baseline summary, by
//! one-sided Fisher exact tests per scenario × pipeline, and metric means against the
//! tolerances the baseline names.

use crate::report::{RunSummary, ScenarioSummary, Stats};
use serde::Serialize;
use statrs::distribution::{ContinuousCDF, DiscreteCDF, Hypergeometric, StudentsT};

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

/// The smallest drop from the baseline rate that `n_c` current trials can show as
/// significantly worse at `alpha` (the baseline rate minus the highest current rate the
/// Fisher test flags), or `None` when no current count would be flagged.
pub fn smallest_detectable_drop(baseline: (u64, u64), n_c: u64, alpha: f64) -> Option<f64> {
    let (s_b, n_b) = baseline;
    let flagged = (0..=n_c)
        .rev()
        .find(|&s_c| fisher_one_sided(baseline, (s_c, n_c)).0 < alpha)?;
    Some(s_b as f64 / n_b.max(1) as f64 - flagged as f64 / n_c.max(1) as f64)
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

/// One-sided Welch test that the current mean exceeds the baseline's by more than
/// `margin` (H0: μ_cur − μ_base ≤ margin): the p value, or `None` when either side has
/// fewer than two values (no spread to test with).
fn welch_p_exceeds(base: &Stats, cur: &Stats, margin: f64) -> Option<f64> {
    let (Some(mb), Some(sb), Some(mc), Some(sc)) = (base.mean, base.std, cur.mean, cur.std) else {
        return None;
    };
    let (nb, nc) = (base.count as f64, cur.count as f64);
    let (vb, vc) = (sb * sb / nb, sc * sc / nc);
    let se = (vb + vc).sqrt();
    let excess = mc - mb - margin;
    if se <= 0.0 {
        return Some(if excess > 0.0 { 0.0 } else { 1.0 });
    }
    // Welch–Satterthwaite degrees of freedom.
    let df = (vb + vc).powi(2) / (vb * vb / (nb - 1.0) + vc * vc / (nc - 1.0));
    let t = StudentsT::new(0.0, 1.0, df).ok()?;
    Some(1.0 - t.cdf(excess / se))
}

/// Whether `cur`'s mean exceeds `base`'s by more than `margin`: significantly at `alpha`
/// when both have a spread, else plainly (a single value on either side).
fn exceeds(base: &Stats, cur: &Stats, margin: f64, alpha: f64) -> bool {
    match (base.mean, cur.mean) {
        (Some(bm), Some(cm)) => match welch_p_exceeds(base, cur, margin) {
            Some(p) => p < alpha,
            None => cm > bm + margin,
        },
        _ => false,
    }
}

/// The metric means that moved past the baseline's tolerance, significantly at `alpha`
/// (one-sided Welch tests), so a reseed of the same stack is not a regression.
fn metric_regressions(
    base: &ScenarioSummary,
    cur: &ScenarioSummary,
    b: &RunSummary,
    alpha: f64,
) -> Vec<String> {
    let mut out = Vec::new();
    let t = b.tolerances;
    let (bd, cd) = (&base.lateral_deviation_m, &cur.lateral_deviation_m);
    if exceeds(bd, cd, t.lateral_deviation_mean_m, alpha) {
        out.push(format!(
            "lateral deviation mean {:.1} cm (n = {}) > baseline {:.1} cm (n = {}) + {:.1} cm",
            cd.mean.unwrap_or(0.0) * 100.0,
            cd.count,
            bd.mean.unwrap_or(0.0) * 100.0,
            bd.count,
            t.lateral_deviation_mean_m * 100.0
        ));
    }
    // Clearance falling is the negated clearance rising.
    let negated = |s: &Stats| Stats {
        mean: s.mean.map(|m| -m),
        ..*s
    };
    let (bc, cc) = (&base.min_clearance_m, &cur.min_clearance_m);
    if exceeds(&negated(bc), &negated(cc), t.min_clearance_mean_m, alpha) {
        out.push(format!(
            "min clearance mean {:.1} cm (n = {}) < baseline {:.1} cm (n = {}) − {:.1} cm",
            cc.mean.unwrap_or(0.0) * 100.0,
            cc.count,
            bc.mean.unwrap_or(0.0) * 100.0,
            bc.count,
            t.min_clearance_mean_m * 100.0
        ));
    }
    out
}

/// What the comparison can fail on beyond the success rates: the baseline's metric
/// tolerances, one line.
pub fn tolerance_line(baseline: &RunSummary, alpha: f64) -> String {
    let t = baseline.tolerances;
    format!(
        "metrics checked per row (means over trials that passed the door; one-sided Welch tests at α = {alpha}): lateral deviation up by more than {:.1} cm, minimum clearance down by more than {:.1} cm (the baseline's `tolerances`)\n",
        100.0 * t.lateral_deviation_mean_m,
        100.0 * t.min_clearance_mean_m
    )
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
            let metric_regressions = metric_regressions(b, c, baseline, alpha);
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
    let detectable = |r: &Comparison| match (r.baseline, r.current) {
        (Some(b), Some((_, n_c))) => smallest_detectable_drop(b, n_c, alpha)
            .map_or("none".to_string(), |d| format!("{:.1}%", 100.0 * d)),
        _ => "-".to_string(),
    };
    let mut out = format!(
        "{:<28} {:<15} {:>18} {:>18} {:>8} {:>9} {:>9} {:>10}  verdict (α = {alpha})\n",
        "scenario", "pipeline", "baseline", "current", "diff", "p worse", "p better", "min drop"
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
            "{:<28} {:<15} {:>18} {:>18} {:>8} {:>9} {:>9} {:>10}  {verdict}\n",
            r.name,
            r.pipeline,
            rate(r.baseline),
            rate(r.current),
            r.difference
                .map_or("-".to_string(), |d| format!("{:+.1}%", 100.0 * d)),
            p(r.p_worse),
            p(r.p_better),
            detectable(r),
        ));
    }
    out.push_str(
        "min drop: the smallest fall from the baseline rate that this many current trials can show at α (fewer trials see only larger drops)\n",
    );
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn stats(mean: f64, std: f64, count: u64) -> Stats {
        Stats {
            count,
            mean: Some(mean),
            min: None,
            max: None,
            std: Some(std),
        }
    }

    #[test]
    fn sixty_trials_see_a_drop_from_100_to_90_percent_but_not_to_95() {
        let d = smallest_detectable_drop((60, 60), 60, 0.05).unwrap_or(0.0);
        // The highest flagged current count is the largest s with p_worse < 0.05.
        let s = (60.0 * (1.0 - d)).round() as u64;
        assert!(fisher_one_sided((60, 60), (s, 60)).0 < 0.05);
        assert!(fisher_one_sided((60, 60), (s + 1, 60)).0 >= 0.05);
        assert!(d > 0.05 && d <= 0.1, "{d}");
    }

    #[test]
    fn welch_test_matches_scipy() {
        // scipy.stats.t.sf(0.5 / sqrt(2 / 30), 58) = 0.028842382130237713
        let p = welch_p_exceeds(&stats(0.0, 1.0, 30), &stats(0.5, 1.0, 30), 0.0);
        assert!(
            (p.unwrap_or(1.0) - 0.028_842_382_130_237_713).abs() < 1e-9,
            "{p:?}"
        );
        // Unequal spreads and sizes, a 2 cm margin (df 45.65): 0.38032679048785817
        let p = welch_p_exceeds(&stats(0.25, 0.2, 12), &stats(0.30, 0.5, 40), 0.02);
        assert!(
            (p.unwrap_or(1.0) - 0.380_326_790_487_858_17).abs() < 1e-9,
            "{p:?}"
        );
    }

    #[test]
    fn regression_a_noisy_metric_moving_past_its_tolerance_by_chance_is_not_a_regression() {
        // 4 cm up on a metric spread over ±18 cm with 50 trials: not significant.
        assert!(!exceeds(
            &stats(0.265, 0.18, 53),
            &stats(0.306, 0.18, 50),
            0.02,
            0.05
        ));
        // 10 cm up on a tight metric is.
        assert!(exceeds(
            &stats(0.01, 0.01, 60),
            &stats(0.11, 0.01, 60),
            0.02,
            0.05
        ));
    }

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

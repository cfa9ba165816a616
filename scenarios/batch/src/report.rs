//! Aggregation of trial results into per-scenario summaries, and the stdout table.

use doorsim_runner::{CENTERING_TOLERANCE_M, Outcome, SAFETY_DISTANCE_M, TrialResult};
use doorsim_stack::Pipeline;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Two-sided 95 % normal quantile.
const Z95: f64 = 1.959_963_984_540_054;

/// Wilson score interval for `successes` out of `trials` at 95 %, `[lo, hi]`.
pub fn wilson_ci95(successes: u64, trials: u64) -> [f64; 2] {
    if trials == 0 {
        return [0.0, 1.0];
    }
    let n = trials as f64;
    let p = successes as f64 / n;
    let z2 = Z95 * Z95;
    let denominator = 1.0 + z2 / n;
    let center = (p + z2 / (2.0 * n)) / denominator;
    let half = Z95 * (p * (1.0 - p) / n + z2 / (4.0 * n * n)).sqrt() / denominator;
    [(center - half).max(0.0), (center + half).min(1.0)]
}

/// Mean, minimum and maximum of a metric over the trials that have it.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Stats {
    /// Number of trials with a value.
    pub count: u64,
    /// Mean.
    pub mean: Option<f64>,
    /// Minimum.
    pub min: Option<f64>,
    /// Maximum.
    pub max: Option<f64>,
    /// Sample standard deviation (n − 1), with two values or more.
    #[serde(default)]
    pub std: Option<f64>,
}

impl Stats {
    fn of(values: impl Iterator<Item = f64>) -> Self {
        let values: Vec<f64> = values.filter(|v| v.is_finite()).collect();
        if values.is_empty() {
            return Self::default();
        }
        let n = values.len() as f64;
        let mean = values.iter().sum::<f64>() / n;
        let squares: f64 = values.iter().map(|v| (v - mean).powi(2)).sum();
        Self {
            count: values.len() as u64,
            mean: Some(mean),
            min: values.iter().copied().reduce(f64::min),
            max: values.iter().copied().reduce(f64::max),
            std: (values.len() > 1).then(|| (squares / (n - 1.0)).sqrt()),
        }
    }
}

/// Summary of one scenario under one pipeline.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ScenarioSummary {
    /// Scenario name.
    pub name: String,
    /// Pipeline.
    pub pipeline: Pipeline,
    /// Trials run.
    pub trials: u64,
    /// Successful trials.
    pub successes: u64,
    /// successes / trials.
    pub success_rate: f64,
    /// Wilson 95 % interval of the success rate, `[lo, hi]`.
    pub ci95: [f64; 2],
    /// Failure reason → count.
    pub failures: BTreeMap<String, u64>,
    /// Stage the failed trials ended in → count.
    #[serde(default)]
    pub failures_by_stage: BTreeMap<String, u64>,
    /// Total simulated time, seconds.
    pub sim_time_s: f64,
    /// Time to success, seconds (successful trials).
    pub time_to_goal_s: Stats,
    /// Path length, metres (successful trials).
    pub path_length_m: Stats,
    /// Trials whose robot passed through the door (its centre crossed the door plane inside
    /// the opening): the ones the clearance and deviation figures are over.
    #[serde(default)]
    pub passed_door: u64,
    /// Minimum clearance to the frame while passing, metres (trials that passed the door).
    pub min_clearance_m: Stats,
    /// Fraction of those trials that came closer than seed 001's 6 cm.
    pub below_safety_distance_fraction: Option<f64>,
    /// Lateral deviation from the door centre at the door plane, metres (trials that
    /// passed the door).
    pub lateral_deviation_m: Stats,
    /// Fraction of crossings within seed 001's 5 cm of the centre (the paper: 85 %).
    pub centred_within_5cm_fraction: Option<f64>,
    /// Contacts per trial.
    pub contacts: Stats,
}

/// How far a metric mean may move the wrong way before `doorsim compare` calls it a
/// regression; written into every summary so a committed baseline names its own.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Tolerances {
    /// Largest allowed increase of the mean lateral deviation at the door plane, metres.
    pub lateral_deviation_mean_m: f64,
    /// Largest allowed decrease of the mean minimum clearance to the frame, metres.
    pub min_clearance_mean_m: f64,
}

impl Default for Tolerances {
    fn default() -> Self {
        Self {
            lateral_deviation_mean_m: 0.02,
            min_clearance_mean_m: 0.02,
        }
    }
}

/// Summary of a whole run: a pure function of the scenarios, seeds and trial lists (no
/// wall-clock field), so equal runs give byte-equal files.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunSummary {
    /// doorsim version that produced it.
    pub doorsim_version: String,
    /// Trials summarised.
    pub total_trials: u64,
    /// Trials planned (fewer were run when the run was interrupted).
    #[serde(default)]
    pub planned_trials: u64,
    /// Whether every planned trial ran.
    #[serde(default = "yes")]
    pub complete: bool,
    /// Per scenario × pipeline, in run order.
    pub scenarios: Vec<ScenarioSummary>,
    /// Regression tolerances for `doorsim compare` when this summary is the baseline.
    #[serde(default)]
    pub tolerances: Tolerances,
}

fn yes() -> bool {
    true
}

/// Wall-clock figures of a run (`timing.json`), kept apart from the deterministic summary.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunTiming {
    /// Worker threads.
    pub jobs: usize,
    /// Per scenario × pipeline, in run order.
    pub rows: Vec<RowTiming>,
}

/// Wall-clock figures of one scenario × pipeline.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RowTiming {
    /// Scenario name.
    pub name: String,
    /// Pipeline.
    pub pipeline: Pipeline,
    /// Wall-clock time of the trials, summed over workers, seconds.
    pub wall_time_s: f64,
    /// Simulated over wall-clock time per core.
    pub realtime_factor: f64,
}

/// Wall-clock figures of `results`, one row per (scenario, pipeline) in `order`.
pub fn timing(order: &[(String, Pipeline)], results: &[TrialResult], jobs: usize) -> RunTiming {
    RunTiming {
        jobs,
        rows: order
            .iter()
            .map(|(name, pipeline)| {
                let rows = results
                    .iter()
                    .filter(|r| &r.scenario == name && r.pipeline == *pipeline);
                let (sim, wall) =
                    rows.fold((0.0, 0.0), |(s, w), r| (s + r.time_s, w + r.wall_time_s));
                RowTiming {
                    name: name.clone(),
                    pipeline: *pipeline,
                    wall_time_s: wall,
                    realtime_factor: if wall > 0.0 { sim / wall } else { 0.0 },
                }
            })
            .collect(),
    }
}

/// Summarises results (any order) into one row per (scenario, pipeline), in `order`.
pub fn summarize(order: &[(String, Pipeline)], results: &[TrialResult]) -> Vec<ScenarioSummary> {
    order
        .iter()
        .map(|(name, pipeline)| {
            let rows: Vec<&TrialResult> = results
                .iter()
                .filter(|r| &r.scenario == name && r.pipeline == *pipeline)
                .collect();
            let trials = rows.len() as u64;
            let successes = rows
                .iter()
                .filter(|r| r.outcome == Outcome::Success)
                .count() as u64;
            let mut failures = BTreeMap::new();
            let mut failures_by_stage = BTreeMap::new();
            for r in &rows {
                if let Some(reason) = &r.reason {
                    *failures.entry(reason.to_string()).or_insert(0) += 1;
                    *failures_by_stage.entry(r.stage.clone()).or_insert(0) += 1;
                }
            }
            let sim_time_s: f64 = rows.iter().map(|r| r.time_s).sum();
            let ok = || rows.iter().filter(|r| r.outcome == Outcome::Success);
            // A trial that never reached the door has no passing clearance or deviation: its
            // figures are wherever it stopped, and would flatter a stack that fails early.
            let passed = || rows.iter().filter(|r| r.passed_door);
            let clearances: Vec<f64> = passed().filter_map(|r| r.min_clearance_m).collect();
            let deviations: Vec<f64> = passed().filter_map(|r| r.lateral_deviation_m).collect();
            let fraction = |values: &[f64], pass: &dyn Fn(f64) -> bool| {
                (!values.is_empty()).then(|| {
                    values.iter().filter(|v| pass(**v)).count() as f64 / values.len() as f64
                })
            };
            ScenarioSummary {
                name: name.clone(),
                pipeline: *pipeline,
                trials,
                successes,
                success_rate: if trials == 0 {
                    0.0
                } else {
                    successes as f64 / trials as f64
                },
                ci95: wilson_ci95(successes, trials),
                failures,
                failures_by_stage,
                sim_time_s,
                time_to_goal_s: Stats::of(ok().map(|r| r.time_s)),
                path_length_m: Stats::of(ok().map(|r| r.path_length_m)),
                passed_door: passed().count() as u64,
                below_safety_distance_fraction: fraction(&clearances, &|c| c < SAFETY_DISTANCE_M),
                min_clearance_m: Stats::of(clearances.into_iter()),
                centred_within_5cm_fraction: fraction(&deviations, &|d| d <= CENTERING_TOLERANCE_M),
                lateral_deviation_m: Stats::of(deviations.into_iter()),
                contacts: Stats::of(rows.iter().map(|r| f64::from(r.contacts))),
            }
        })
        .collect()
}

fn cm(v: Option<f64>) -> String {
    v.map_or_else(|| "-".into(), |v| format!("{:.1}", 100.0 * v))
}

/// A readable table of the summaries, with real-time factors from `timing` when given. The
/// scenario column is as wide as the longest name; `passed` counts the trials that passed
/// the door, which the deviation and clearance columns are over.
pub fn table(rows: &[ScenarioSummary], timing: Option<&RunTiming>) -> String {
    let width = rows
        .iter()
        .map(|r| r.name.chars().count())
        .chain([28])
        .max()
        .unwrap_or(28);
    let mut out = format!(
        "{:<width$} {:<15} {:>7} {:>7} {:>19} {:>7} {:>8} {:>9} {:>8}  {}\n",
        "scenario",
        "pipeline",
        "trials",
        "rate",
        "ci95",
        "passed",
        "dev cm",
        "clear cm",
        "rt×",
        "failures [in stage]"
    );
    for r in rows {
        let realtime = timing
            .and_then(|t| {
                t.rows
                    .iter()
                    .find(|t| t.name == r.name && t.pipeline == r.pipeline)
            })
            .map_or(f64::NAN, |t| t.realtime_factor);
        out.push_str(&format!(
            "{:<width$} {:<15} {:>7} {:>6.1}% {:>8.1}%–{:>6.1}%  {:>7} {:>8} {:>9} {:>8.0}  {}\n",
            r.name,
            r.pipeline.name(),
            r.trials,
            100.0 * r.success_rate,
            100.0 * r.ci95[0],
            100.0 * r.ci95[1],
            r.passed_door,
            cm(r.lateral_deviation_m.mean),
            cm(r.min_clearance_m.min),
            realtime,
            failure_cell(r),
        ));
    }
    out
}

fn failure_cell(r: &ScenarioSummary) -> String {
    let counts = |m: &BTreeMap<String, u64>| -> Vec<String> {
        m.iter().map(|(k, v)| format!("{k}×{v}")).collect()
    };
    let failures = counts(&r.failures);
    if failures.is_empty() {
        return "-".to_string();
    }
    format!(
        "{} [{}]",
        failures.join(" "),
        counts(&r.failures_by_stage).join(" ")
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wilson_interval_matches_a_textbook_value() {
        // 8 of 10: Wilson 95 % ≈ [0.490, 0.943].
        let [lo, hi] = wilson_ci95(8, 10);
        assert!(
            (lo - 0.4902).abs() < 1e-3 && (hi - 0.9433).abs() < 1e-3,
            "{lo} {hi}"
        );
        let [lo, hi] = wilson_ci95(0, 20);
        assert!(lo == 0.0 && hi > 0.1 && hi < 0.2);
    }

    fn trial(stage: &str, reason: Option<doorsim_runner::FailureReason>) -> TrialResult {
        TrialResult {
            scenario: "s".into(),
            pipeline: Pipeline::Oracle,
            trial: 0,
            seed: 0,
            outcome: if reason.is_some() {
                Outcome::Failure
            } else {
                Outcome::Success
            },
            reason,
            time_s: 1.0,
            path_length_m: 1.0,
            passed_door: false,
            min_clearance_m: None,
            lateral_deviation_m: None,
            contacts: 0,
            collision: None,
            start: Default::default(),
            believed_start: Default::default(),
            door_angle_deg: 90.0,
            stage: stage.into(),
            stage_times: Vec::new(),
            faults: Vec::new(),
            wall_time_s: 0.0,
        }
    }

    #[test]
    fn failures_are_counted_by_the_stage_they_ended_in_and_shown_in_the_table() {
        use doorsim_runner::FailureReason::{Stuck, Timeout};
        let results = [
            trial("done", None),
            trial("pass", Some(Stuck)),
            trial("pass", Some(Timeout)),
            trial("align", Some(Timeout)),
        ];
        let rows = summarize(&[("s".into(), Pipeline::Oracle)], &results);
        let by_stage: Vec<_> = rows[0].failures_by_stage.iter().collect();
        assert_eq!(
            by_stage,
            [(&"align".to_string(), &1), (&"pass".to_string(), &2)]
        );
        assert!(table(&rows, None).contains("stuck×1 timeout×2 [align×1 pass×2]"));
    }

    #[test]
    fn regression_clearance_and_deviation_count_only_trials_that_passed_the_door() {
        use doorsim_runner::FailureReason::Stuck;
        let mut through = trial("done", None);
        (through.passed_door, through.min_clearance_m) = (true, Some(0.10));
        through.lateral_deviation_m = Some(0.02);
        // Stopped far from the frame before the door: 1 m of "clearance", no crossing.
        let mut early = trial("align", Some(Stuck));
        early.min_clearance_m = Some(1.0);
        let rows = summarize(&[("s".into(), Pipeline::Oracle)], &[through, early]);
        let r = &rows[0];
        assert_eq!(r.passed_door, 1);
        assert_eq!(r.min_clearance_m.count, 1);
        assert_eq!(r.min_clearance_m.mean, Some(0.10));
        assert_eq!(r.lateral_deviation_m.mean, Some(0.02));
    }

    #[test]
    fn regression_table_keeps_its_columns_for_long_scenario_names() {
        let mut a = trial("done", None);
        a.scenario = "a_scenario_name_much_longer_than_the_default_column".into();
        let mut b = trial("done", None);
        b.scenario = "short".into();
        let order = [
            (a.scenario.clone(), Pipeline::Oracle),
            (b.scenario.clone(), Pipeline::Oracle),
        ];
        let text = table(&summarize(&order, &[a, b]), None);
        let column = |line: &str| line.find("oracle");
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(column(lines[1]), column(lines[2]), "{text}");
        assert_eq!(lines[0].find("pipeline"), column(lines[1]), "{text}");
    }
}

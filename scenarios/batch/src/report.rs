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

/// Count, mean, sample variance (Welford's update), min and max of the finite values
/// added, in O(1) memory: a run's summary never holds its trials.
#[derive(Debug, Clone, Copy, Default)]
struct StatsAcc {
    count: u64,
    mean: f64,
    m2: f64,
    min: f64,
    max: f64,
}

impl StatsAcc {
    fn add(&mut self, v: f64) {
        if !v.is_finite() {
            return;
        }
        self.count += 1;
        if self.count == 1 {
            (self.min, self.max) = (v, v);
        } else {
            (self.min, self.max) = (self.min.min(v), self.max.max(v));
        }
        let delta = v - self.mean;
        self.mean += delta / self.count as f64;
        self.m2 += delta * (v - self.mean);
    }

    fn stats(&self) -> Stats {
        if self.count == 0 {
            return Stats::default();
        }
        Stats {
            count: self.count,
            mean: Some(self.mean),
            min: Some(self.min),
            max: Some(self.max),
            std: (self.count > 1).then(|| (self.m2 / (self.count - 1) as f64).sqrt()),
        }
    }
}

/// The fraction of values that pass a test, counted as they come.
#[derive(Debug, Clone, Copy, Default)]
struct FractionAcc {
    values: u64,
    passing: u64,
}

impl FractionAcc {
    fn add(&mut self, passes: bool) {
        self.values += 1;
        self.passing += u64::from(passes);
    }

    fn fraction(&self) -> Option<f64> {
        (self.values > 0).then(|| self.passing as f64 / self.values as f64)
    }
}

/// One (scenario, pipeline) row's aggregates, updated trial by trial.
#[derive(Debug, Clone)]
struct RowAcc {
    name: String,
    pipeline: Pipeline,
    trials: u64,
    successes: u64,
    failures: BTreeMap<String, u64>,
    failures_by_stage: BTreeMap<String, u64>,
    sim_time_s: f64,
    wall_time_s: f64,
    time_to_goal_s: StatsAcc,
    path_length_m: StatsAcc,
    passed_door: u64,
    min_clearance_m: StatsAcc,
    below_safety: FractionAcc,
    lateral_deviation_m: StatsAcc,
    centred: FractionAcc,
    contacts: StatsAcc,
}

impl RowAcc {
    fn new(name: &str, pipeline: Pipeline) -> Self {
        Self {
            name: name.to_string(),
            pipeline,
            trials: 0,
            successes: 0,
            failures: BTreeMap::new(),
            failures_by_stage: BTreeMap::new(),
            sim_time_s: 0.0,
            wall_time_s: 0.0,
            time_to_goal_s: StatsAcc::default(),
            path_length_m: StatsAcc::default(),
            passed_door: 0,
            min_clearance_m: StatsAcc::default(),
            below_safety: FractionAcc::default(),
            lateral_deviation_m: StatsAcc::default(),
            centred: FractionAcc::default(),
            contacts: StatsAcc::default(),
        }
    }

    fn add(&mut self, r: &TrialResult) {
        self.trials += 1;
        self.sim_time_s += r.time_s;
        self.wall_time_s += r.wall_time_s;
        self.contacts.add(f64::from(r.contacts));
        if r.outcome == Outcome::Success {
            self.successes += 1;
            self.time_to_goal_s.add(r.time_s);
            self.path_length_m.add(r.path_length_m);
        }
        if let Some(reason) = &r.reason {
            *self.failures.entry(reason.to_string()).or_insert(0) += 1;
            *self.failures_by_stage.entry(r.stage.clone()).or_insert(0) += 1;
        }
        // A trial that never reached the door has no passing clearance or deviation: its
        // figures are wherever it stopped, and would flatter a stack that fails early.
        if r.passed_door {
            self.passed_door += 1;
            if let Some(c) = r.min_clearance_m {
                self.min_clearance_m.add(c);
                self.below_safety.add(c < SAFETY_DISTANCE_M);
            }
            if let Some(d) = r.lateral_deviation_m {
                self.lateral_deviation_m.add(d);
                self.centred.add(d <= CENTERING_TOLERANCE_M);
            }
        }
    }

    fn summary(&self) -> ScenarioSummary {
        let trials = self.trials;
        ScenarioSummary {
            name: self.name.clone(),
            pipeline: self.pipeline,
            trials,
            successes: self.successes,
            success_rate: if trials == 0 {
                0.0
            } else {
                self.successes as f64 / trials as f64
            },
            ci95: wilson_ci95(self.successes, trials),
            failures: self.failures.clone(),
            failures_by_stage: self.failures_by_stage.clone(),
            sim_time_s: self.sim_time_s,
            time_to_goal_s: self.time_to_goal_s.stats(),
            path_length_m: self.path_length_m.stats(),
            passed_door: self.passed_door,
            min_clearance_m: self.min_clearance_m.stats(),
            below_safety_distance_fraction: self.below_safety.fraction(),
            lateral_deviation_m: self.lateral_deviation_m.stats(),
            centred_within_5cm_fraction: self.centred.fraction(),
            contacts: self.contacts.stats(),
        }
    }

    fn timing(&self) -> RowTiming {
        let wall = self.wall_time_s;
        RowTiming {
            name: self.name.clone(),
            pipeline: self.pipeline,
            wall_time_s: wall,
            realtime_factor: if wall > 0.0 {
                self.sim_time_s / wall
            } else {
                0.0
            },
        }
    }
}

/// Aggregates trial results, one at a time, into the summary rows of a run's order.
/// Memory does not grow with the trials; results must come in plan order for the sums to
/// come out bit for bit as in any other run of the same plan (merged, resumed).
#[derive(Debug, Clone)]
pub struct Summarizer {
    rows: Vec<RowAcc>,
    total: u64,
}

impl Summarizer {
    /// Empty rows for each (scenario, pipeline) of `order`.
    pub fn new(order: &[(String, Pipeline)]) -> Self {
        Self {
            rows: order.iter().map(|(n, p)| RowAcc::new(n, *p)).collect(),
            total: 0,
        }
    }

    /// Adds one trial's result (ignored when its row is not in the order).
    pub fn add(&mut self, r: &TrialResult) {
        if let Some(row) = self
            .rows
            .iter_mut()
            .find(|row| row.pipeline == r.pipeline && row.name == r.scenario)
        {
            row.add(r);
            self.total += 1;
        }
    }

    /// Trials added.
    pub fn total(&self) -> u64 {
        self.total
    }

    /// The summary rows, in order.
    pub fn summaries(&self) -> Vec<ScenarioSummary> {
        self.rows.iter().map(RowAcc::summary).collect()
    }

    /// Wall-clock time and real-time factor per row, for `jobs` workers.
    pub fn timing(&self, jobs: usize) -> RunTiming {
        RunTiming {
            jobs,
            rows: self.rows.iter().map(RowAcc::timing).collect(),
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

/// Summarises `results` (plan order) into one row per (scenario, pipeline), in `order`.
pub fn summarize(order: &[(String, Pipeline)], results: &[TrialResult]) -> Vec<ScenarioSummary> {
    let mut summarizer = Summarizer::new(order);
    results.iter().for_each(|r| summarizer.add(r));
    summarizer.summaries()
}

fn cm(v: Option<f64>) -> String {
    v.map_or_else(|| "-".into(), |v| format!("{:.1}", 100.0 * v))
}

/// A readable table of the summaries, with real-time factors from `timing` when given. The
/// scenario and pipeline columns are as wide as their longest names; `passed` counts the trials that passed
/// the door, which the deviation (mean) and clearance (minimum) columns are over; a row
/// with no trials (an interrupted run) says so.
pub fn table(rows: &[ScenarioSummary], timing: Option<&RunTiming>) -> String {
    let width = rows
        .iter()
        .map(|r| r.name.chars().count())
        .chain([28])
        .max()
        .unwrap_or(28);
    let pipeline_width = rows
        .iter()
        .map(|r| r.pipeline.name().chars().count())
        .chain([15])
        .max()
        .unwrap_or(15);
    let mut out = format!(
        "{:<width$} {:<pipeline_width$} {:>7} {:>7} {:>19} {:>7} {:>12} {:>13} {:>8}  {}\n",
        "scenario",
        "pipeline",
        "trials",
        "success",
        "Wilson 95 %",
        "passed",
        "mean dev cm",
        "min clear cm",
        "sim/wall",
        "failures [in stage]"
    );
    for r in rows {
        if r.trials == 0 {
            out.push_str(&format!(
                "{:<width$} {:<pipeline_width$} {:>7}  not run (the run was interrupted first)\n",
                r.name,
                r.pipeline.name(),
                0
            ));
            continue;
        }
        let realtime = timing
            .and_then(|t| {
                t.rows
                    .iter()
                    .find(|t| t.name == r.name && t.pipeline == r.pipeline)
            })
            .map_or_else(|| "-".to_string(), |t| format!("{:.0}×", t.realtime_factor));
        out.push_str(&format!(
            "{:<width$} {:<pipeline_width$} {:>7} {:>6.1}% {:>8.1}%–{:>6.1}%  {:>7} {:>12} {:>13} {:>8}  {}\n",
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
    out.push_str(
        "passed: trials through the door, over which dev (from the clear passage's middle) and clear (to the frame) are taken; sim/wall: simulated over wall-clock time per worker\n",
    );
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
pub(crate) mod tests {
    use super::*;

    #[test]
    fn streaming_stats_match_the_two_pass_formulas() {
        let values = [0.31, 0.12, 0.5, 0.07, 0.29, 0.33, f64::NAN, 0.18];
        let mut acc = StatsAcc::default();
        values.iter().for_each(|v| acc.add(*v));
        let finite: Vec<f64> = values.into_iter().filter(|v| v.is_finite()).collect();
        let n = finite.len() as f64;
        let mean = finite.iter().sum::<f64>() / n;
        let var = finite.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0);
        let s = acc.stats();
        assert_eq!(s.count, 7);
        assert!((s.mean.unwrap_or(0.0) - mean).abs() < 1e-15);
        assert!((s.std.unwrap_or(0.0) - var.sqrt()).abs() < 1e-15);
        assert_eq!((s.min, s.max), (Some(0.07), Some(0.5)));
        assert_eq!(StatsAcc::default().stats(), Stats::default());
    }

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

    /// A trial result for tests: scenario `s`, oracle, ending in `stage`.
    pub(crate) fn trial(stage: &str, reason: Option<doorsim_runner::FailureReason>) -> TrialResult {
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
            door_width_m: None,
            start_distance_m: None,
            retries: 0,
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

    #[test]
    fn regression_table_keeps_its_columns_for_long_python_pipeline_names() {
        let python = Pipeline::parse("python:a_long_module.name:AControllerClass").unwrap();
        let mut a = trial("done", None);
        a.pipeline = python;
        let b = trial("done", None);
        let order = [
            (a.scenario.clone(), python),
            (b.scenario.clone(), Pipeline::Oracle),
        ];
        let text = table(&summarize(&order, &[a, b]), None);
        let lines: Vec<&str> = text.lines().collect();
        let success = |line: &str| line.find('%');
        assert_eq!(success(lines[1]), success(lines[2]), "{text}");
        assert!(
            lines[1].contains("python:a_long_module.name:AControllerClass "),
            "{text}"
        );
    }
}

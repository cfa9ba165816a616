//! Seed 001 §4's traversal experiment in the simulator: the `seed001` suite's trial results
//! tallied as the paper reports them, per pipeline, per scenario and in total, each figure
//! beside the paper's (150 traversals, 149 safe passages and one 5 mm bumper contact, 5
//! closer than the 6 cm safety distance with the worst at 3 cm, 85 % within 5 cm of the
//! passage centre).
//!
//! [`evaluate`] is pure (trial results in, [`Seed001Report`] out); [`markdown`] and
//! [`table`] format it; [`read_run`] and [`write_report`] are the file ends.

use doorsim_batch::batch::BatchError;
use doorsim_batch::report::wilson_ci95;
use doorsim_runner::{
    CENTERING_TOLERANCE_M, FailureReason, Outcome, SAFETY_DISTANCE_M, TrialResult,
};
use serde::Serialize;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The built-in suite this evaluation runs.
pub const SUITE: &str = "seed001";
/// The Markdown report's file name in the output folder.
pub const REPORT_MD: &str = "seed001_report.md";
/// The JSON report's file name in the output folder.
pub const REPORT_JSON: &str = "seed001_report.json";
/// The label of the rows over every scenario.
pub const TOTAL: &str = "total";

/// Seed 001 §4's figures, for the paper column.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PaperFigures {
    /// Traversals run.
    pub trials: u64,
    /// Traversals through the door without touching anything.
    pub safe_passages: u64,
    /// Traversals closer to the frame than the 6 cm safety distance.
    pub closer_than_safety: u64,
    /// The smallest clearance of those, metres.
    pub worst_clearance_m: f64,
    /// Share of the passages within 5 cm of the passage centre.
    pub centred_fraction: f64,
    /// Depth of the one bumper contact, metres.
    pub bumper_contact_m: f64,
}

/// The paper's numbers: 150 experiments at 80–90 cm doors.
pub const PAPER: PaperFigures = PaperFigures {
    trials: 150,
    safe_passages: 149,
    closer_than_safety: 5,
    worst_clearance_m: 0.03,
    centred_fraction: 0.85,
    bumper_contact_m: 0.005,
};

/// The tallies of one pipeline over one scenario, or over all of them ([`TOTAL`]).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Seed001Row {
    /// Pipeline name.
    pub pipeline: String,
    /// Scenario name, or [`TOTAL`].
    pub scenario: String,
    /// Trials.
    pub trials: u64,
    /// Trials through the door (`passed_door`) without a collision.
    pub safe_passages: u64,
    /// Trials that passed the door (`passed_door`), collisions included.
    pub passed: u64,
    /// Passed trials whose smallest clearance to the frame is under the 6 cm safety
    /// distance.
    pub closer_than_safety: u64,
    /// The smallest clearance of a passed trial, metres (`None`: no passed trial has one).
    pub worst_clearance_m: Option<f64>,
    /// Passed trials that crossed the door plane within 5 cm of the passage centre.
    pub centred: u64,
    /// `centred` over the passed trials with a deviation (`None`: none).
    pub centred_fraction: Option<f64>,
    /// Trials ending in success (through the door, in the goal region, no collision).
    pub successes: u64,
    /// `successes / trials` (0 without trials).
    pub success_rate: f64,
    /// Wilson 95 % interval of the success rate, `[lo, hi]`.
    pub success_ci95: [f64; 2],
    /// Failed trials by the traversal stage they ended in, stage names ascending.
    pub failures_by_stage: BTreeMap<String, u64>,
    /// Median over the failed trials of how far along the door plane the estimated
    /// opening centre was off as the stage they failed in began, metres (`None`: no
    /// failed trial has one). Seen against the clear passage's few centimetres a side,
    /// it tells a perception failure from a control one.
    pub failed_centre_lateral_m: Option<f64>,
    /// Mean wall-clock time per trial, seconds.
    pub mean_wall_time_s: f64,
}

/// The whole evaluation: rows per pipeline (in the order the results first name them),
/// each pipeline's scenarios in first-seen order followed by its total.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Seed001Report {
    /// The safety distance the clearance counts use, metres.
    pub safety_distance_m: f64,
    /// The centring tolerance at the door plane, metres.
    pub centering_tolerance_m: f64,
    /// Pipelines, in first-seen order.
    pub pipelines: Vec<String>,
    /// Scenarios, in first-seen order.
    pub scenarios: Vec<String>,
    /// The rows: per pipeline, its scenarios then its total.
    pub rows: Vec<Seed001Row>,
    /// The paper's figures.
    pub paper: PaperFigures,
    /// The paper's success rate (safe passages of trials) with its Wilson 95 % interval.
    pub paper_success_ci95: [f64; 2],
}

impl Seed001Report {
    /// The row of `pipeline` over `scenario` ([`TOTAL`] for all).
    pub fn row(&self, pipeline: &str, scenario: &str) -> Option<&Seed001Row> {
        self.rows
            .iter()
            .find(|r| r.pipeline == pipeline && r.scenario == scenario)
    }
}

/// Whether a trial passed the door without touching anything.
fn is_safe_passage(r: &TrialResult) -> bool {
    r.passed_door && r.collision.is_none() && !matches!(r.reason, Some(FailureReason::Collision(_)))
}

fn tally(pipeline: &str, scenario: &str, trials: &[&TrialResult]) -> Seed001Row {
    let passed: Vec<&&TrialResult> = trials.iter().filter(|r| r.passed_door).collect();
    let clearances: Vec<f64> = passed
        .iter()
        .filter_map(|r| r.min_clearance_m)
        .filter(|c| c.is_finite())
        .collect();
    let deviations: Vec<f64> = passed
        .iter()
        .filter_map(|r| r.lateral_deviation_m)
        .filter(|d| d.is_finite())
        .collect();
    let centred = deviations
        .iter()
        .filter(|d| d.abs() < CENTERING_TOLERANCE_M)
        .count() as u64;
    let successes = trials
        .iter()
        .filter(|r| r.outcome == Outcome::Success)
        .count() as u64;
    let mut failures_by_stage = BTreeMap::new();
    for r in trials.iter().filter(|r| r.outcome == Outcome::Failure) {
        *failures_by_stage.entry(r.stage.clone()).or_insert(0) += 1;
    }
    let mut failed_lateral: Vec<f64> = trials
        .iter()
        .filter(|r| r.outcome == Outcome::Failure)
        .filter_map(|r| failed_stage_lateral_m(r))
        .collect();
    failed_lateral.sort_by(f64::total_cmp);
    let n = trials.len() as u64;
    Seed001Row {
        pipeline: pipeline.to_string(),
        scenario: scenario.to_string(),
        trials: n,
        safe_passages: trials.iter().filter(|r| is_safe_passage(r)).count() as u64,
        passed: passed.len() as u64,
        closer_than_safety: clearances
            .iter()
            .filter(|c| **c < SAFETY_DISTANCE_M)
            .count() as u64,
        worst_clearance_m: clearances.iter().copied().reduce(f64::min),
        centred,
        centred_fraction: (!deviations.is_empty())
            .then(|| centred as f64 / deviations.len() as f64),
        successes,
        success_rate: if n == 0 {
            0.0
        } else {
            successes as f64 / n as f64
        },
        success_ci95: wilson_ci95(successes, n),
        failures_by_stage,
        failed_centre_lateral_m: crate::stats::median_of_sorted(&failed_lateral),
        mean_wall_time_s: if n == 0 {
            0.0
        } else {
            trials.iter().map(|r| r.wall_time_s).sum::<f64>() / n as f64
        },
    }
}

/// How far along the door plane the estimated centre was off as the trial's last stage
/// began (the stage it ended in), metres, absolute.
fn failed_stage_lateral_m(r: &TrialResult) -> Option<f64> {
    let last = r.stage_times.iter().rev().find(|s| s.stage == r.stage)?;
    let lateral = last.estimate_error?.door_centre_lateral_m?;
    lateral.is_finite().then_some(lateral.abs())
}

/// Names in the order `results` first mentions them.
fn first_seen<'a>(names: impl Iterator<Item = &'a str>) -> Vec<String> {
    let mut seen: Vec<String> = Vec::new();
    for name in names {
        if !seen.iter().any(|s| s == name) {
            seen.push(name.to_string());
        }
    }
    seen
}

/// The results grouped per pipeline, then per scenario with a [`TOTAL`] row last, each
/// group tallied by `tally(pipeline, scenario, trials)`; pipelines and scenarios in
/// first-seen order (any order of trials within a group).
pub(crate) fn grouped<R>(
    results: &[TrialResult],
    tally: impl Fn(&str, &str, &[&TrialResult]) -> R,
) -> (Vec<String>, Vec<String>, Vec<R>) {
    let pipelines = first_seen(results.iter().map(|r| r.pipeline.name()));
    let scenarios = first_seen(results.iter().map(|r| r.scenario.as_str()));
    let mut rows = Vec::new();
    for pipeline in &pipelines {
        let of_pipeline: Vec<&TrialResult> = results
            .iter()
            .filter(|r| r.pipeline.name() == pipeline)
            .collect();
        for scenario in &scenarios {
            let trials: Vec<&TrialResult> = of_pipeline
                .iter()
                .copied()
                .filter(|r| &r.scenario == scenario)
                .collect();
            if !trials.is_empty() {
                rows.push(tally(pipeline, scenario, &trials));
            }
        }
        rows.push(tally(pipeline, TOTAL, &of_pipeline));
    }
    (pipelines, scenarios, rows)
}

/// Tallies the trial results (any order of trials within a row; rows in first-seen order).
pub fn evaluate(results: &[TrialResult]) -> Seed001Report {
    let (pipelines, scenarios, rows) = grouped(results, tally);
    Seed001Report {
        safety_distance_m: SAFETY_DISTANCE_M,
        centering_tolerance_m: CENTERING_TOLERANCE_M,
        pipelines,
        scenarios,
        rows,
        paper: PAPER,
        paper_success_ci95: wilson_ci95(PAPER.safe_passages, PAPER.trials),
    }
}

/// A fraction as a percentage with one decimal.
pub(crate) fn percent(x: f64) -> String {
    format!("{:.1} %", 100.0 * x)
}

fn centimetres(m: f64) -> String {
    format!("{:.1} cm", 100.0 * m)
}

/// One line of a report table: the metric, our value per row, the paper's value.
struct MetricLine {
    name: &'static str,
    ours: Vec<String>,
    paper: String,
}

/// The figures of the report's tables, one line per metric.
fn metrics(rows: &[&Seed001Row], paper: &PaperFigures, paper_ci: [f64; 2]) -> Vec<MetricLine> {
    type Cell = fn(&Seed001Row) -> String;
    let lines: [(&str, Cell, String); 9] = [
        ("trials", |r| r.trials.to_string(), paper.trials.to_string()),
        (
            "safe passages (through, no collision)",
            |r| format!("{}/{}", r.safe_passages, r.trials),
            format!(
                "{}/{} (one {:.0} mm bumper contact)",
                paper.safe_passages,
                paper.trials,
                1000.0 * paper.bumper_contact_m
            ),
        ),
        (
            "closer than 6 cm (passed trials)",
            |r| format!("{}/{}", r.closer_than_safety, r.passed),
            paper.closer_than_safety.to_string(),
        ),
        (
            "worst clearance",
            |r| r.worst_clearance_m.map_or("—".into(), centimetres),
            centimetres(paper.worst_clearance_m),
        ),
        (
            "within 5 cm of the centre",
            |r| match r.centred_fraction {
                Some(f) => format!("{} ({}/{})", percent(f), r.centred, r.passed),
                None => "—".into(),
            },
            percent(paper.centred_fraction),
        ),
        (
            "success rate [Wilson 95 %]",
            |r| {
                format!(
                    "{} [{:.1}, {:.1}]",
                    percent(r.success_rate),
                    100.0 * r.success_ci95[0],
                    100.0 * r.success_ci95[1]
                )
            },
            format!(
                "{} [{:.1}, {:.1}]",
                percent(paper.safe_passages as f64 / paper.trials.max(1) as f64),
                100.0 * paper_ci[0],
                100.0 * paper_ci[1]
            ),
        ),
        (
            "failures by stage",
            |r| {
                if r.failures_by_stage.is_empty() {
                    "none".into()
                } else {
                    r.failures_by_stage
                        .iter()
                        .map(|(stage, n)| format!("{stage} {n}"))
                        .collect::<Vec<_>>()
                        .join(", ")
                }
            },
            format!("{} (the contact)", paper.trials - paper.safe_passages),
        ),
        (
            "failed trials: door centre off along the plane as their stage began (median)",
            |r| r.failed_centre_lateral_m.map_or("—".into(), centimetres),
            "—".into(),
        ),
        (
            "mean wall time per trial",
            |r| format!("{:.1} s", r.mean_wall_time_s),
            "—".into(),
        ),
    ];
    lines
        .into_iter()
        .map(|(name, cell, paper)| MetricLine {
            name,
            ours: rows.iter().map(|r| cell(r)).collect(),
            paper,
        })
        .collect()
}

/// A scenario's column header: its name without the suite's `seed001_` prefix.
fn short(scenario: &str) -> &str {
    scenario.strip_prefix("seed001_").unwrap_or(scenario)
}

/// The table of one pipeline as rows of cells: header first.
fn cells(report: &Seed001Report, pipeline: &str) -> Vec<Vec<String>> {
    let rows: Vec<&Seed001Row> = report
        .rows
        .iter()
        .filter(|r| r.pipeline == pipeline)
        .collect();
    let mut header = vec!["metric".to_string()];
    header.extend(rows.iter().map(|r| short(&r.scenario).to_string()));
    header.push("paper (150, total)".to_string());
    let mut out = vec![header];
    for m in metrics(&rows, &report.paper, report.paper_success_ci95) {
        let mut line = vec![m.name.to_string()];
        line.extend(m.ours);
        line.push(m.paper);
        out.push(line);
    }
    out
}

fn preamble(report: &Seed001Report) -> String {
    let trials: u64 = report
        .rows
        .iter()
        .filter(|r| r.scenario == TOTAL)
        .map(|r| r.trials)
        .max()
        .unwrap_or(0);
    format!(
        "Seed 001 §4 in the simulator: {trials} trials per pipeline over {} scenarios. A safe \
         passage crosses the door plane inside the opening without a collision; clearances \
         and centring are over the trials that crossed it (safety distance {:.0} cm, \
         centring tolerance {:.0} cm). The paper column is seed 001's total over its 150 \
         experiments.\n",
        report.scenarios.len(),
        100.0 * report.safety_distance_m,
        100.0 * report.centering_tolerance_m
    )
}

/// The report as Markdown: a table per pipeline, scenarios and total as columns, the
/// paper's figure in the last.
pub fn markdown(report: &Seed001Report) -> String {
    let mut out = String::from("# Seed 001 §4: vision-based door traversal\n\n");
    out.push_str(&preamble(report));
    for pipeline in &report.pipelines {
        let _ = write!(out, "\n## {pipeline}\n\n");
        for (i, line) in cells(report, pipeline).iter().enumerate() {
            let _ = writeln!(out, "| {} |", line.join(" | "));
            if i == 0 {
                let _ = writeln!(out, "|{}", "---|".repeat(line.len()));
            }
        }
    }
    out
}

/// The report as aligned plain-text tables for the terminal.
pub fn table(report: &Seed001Report) -> String {
    let mut out = preamble(report);
    for pipeline in &report.pipelines {
        let lines = cells(report, pipeline);
        let columns = lines.iter().map(Vec::len).max().unwrap_or(0);
        let widths: Vec<usize> = (0..columns)
            .map(|c| {
                lines
                    .iter()
                    .filter_map(|l| l.get(c))
                    .map(|s| s.chars().count())
                    .max()
                    .unwrap_or(0)
            })
            .collect();
        let _ = write!(out, "\n{pipeline}\n");
        for line in &lines {
            let padded: Vec<String> = line
                .iter()
                .zip(&widths)
                .map(|(cell, w)| format!("{cell}{}", " ".repeat(w - cell.chars().count())))
                .collect();
            let _ = writeln!(out, "  {}", padded.join("  ").trim_end());
        }
    }
    out
}

/// The trial results of a run folder (its `results.jsonl`); a missing folder or file, a
/// line that is not a trial result, or a file without any is bad input naming the place.
pub fn read_run(dir: &Path) -> Result<Vec<TrialResult>, BatchError> {
    let path = dir.join("results.jsonl");
    if !path.is_file() {
        return Err(BatchError::Input {
            place: dir.display().to_string(),
            message: "holds no doorsim run (no results.jsonl)".into(),
        });
    }
    let results = doorsim_batch::batch::read_results(&path)?;
    if results.is_empty() {
        return Err(BatchError::Input {
            place: path.display().to_string(),
            message: "holds no trial results".into(),
        });
    }
    Ok(results)
}

/// Writes [`REPORT_MD`] and [`REPORT_JSON`] into `dir` (created if missing); returns their
/// paths.
pub fn write_report(dir: &Path, report: &Seed001Report) -> Result<[PathBuf; 2], BatchError> {
    write_files(dir, [REPORT_MD, REPORT_JSON], &markdown(report), report)
}

/// Writes `markdown` and `value` as pretty JSON under `names` in `dir` (created if
/// missing); returns their paths.
pub(crate) fn write_files(
    dir: &Path,
    names: [&str; 2],
    markdown: &str,
    value: &impl Serialize,
) -> Result<[PathBuf; 2], BatchError> {
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |source| BatchError::Io { path, source }
    };
    std::fs::create_dir_all(dir).map_err(io(dir))?;
    let md = dir.join(names[0]);
    std::fs::write(&md, markdown).map_err(io(&md))?;
    let json = dir.join(names[1]);
    let text = serde_json::to_string_pretty(value).map_err(|e| BatchError::Io {
        path: json.clone(),
        source: std::io::Error::other(e),
    })?;
    std::fs::write(&json, text + "\n").map_err(io(&json))?;
    Ok([md, json])
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use doorsim_msgs::{Point2, Pose2};
    use doorsim_runner::CollisionReport;
    use doorsim_sim::SurfaceKind;
    use doorsim_stack::Pipeline;

    /// A successful vdt passage of `scenario` with this clearance and deviation.
    pub(crate) fn pass(scenario: &str, clearance: f64, deviation: f64) -> TrialResult {
        TrialResult {
            scenario: scenario.into(),
            pipeline: Pipeline::parse("vdt").unwrap(),
            trial: 0,
            seed: 0,
            outcome: Outcome::Success,
            reason: None,
            time_s: 20.0,
            path_length_m: 4.0,
            passed_door: true,
            min_clearance_m: Some(clearance),
            lateral_deviation_m: Some(deviation),
            contacts: 0,
            collision: None,
            start: Pose2::IDENTITY,
            believed_start: Pose2::IDENTITY,
            door_angle_deg: 90.0,
            stage: "blind_traversal".into(),
            stage_times: Vec::new(),
            door_width_m: Some(0.86),
            start_distance_m: Some(3.0),
            retries: 0,
            faults: Vec::new(),
            wall_time_s: 10.0,
        }
    }

    /// A failed trial ending in `stage` for `reason`.
    fn fail(scenario: &str, stage: &str, reason: FailureReason) -> TrialResult {
        TrialResult {
            outcome: Outcome::Failure,
            reason: Some(reason),
            passed_door: false,
            min_clearance_m: None,
            lateral_deviation_m: None,
            stage: stage.into(),
            wall_time_s: 20.0,
            ..pass(scenario, 0.1, 0.0)
        }
    }

    fn collision(surface: SurfaceKind) -> Option<CollisionReport> {
        Some(CollisionReport {
            time_s: 15.0,
            point_in_map: Point2::new(0.4, 0.0),
            surface,
            index: 0,
        })
    }

    #[test]
    fn counts_safe_passages_successes_and_failures_by_stage() {
        let mut bumped = fail(
            "a",
            "blind_traversal",
            FailureReason::Collision(SurfaceKind::Frame),
        );
        bumped.passed_door = true;
        bumped.min_clearance_m = Some(0.0);
        bumped.lateral_deviation_m = Some(0.01);
        bumped.collision = collision(SurfaceKind::Frame);
        // Through the door, then stuck before the goal: a safe passage, not a success.
        let mut stuck_after = fail("b", "done", FailureReason::Stuck);
        stuck_after.passed_door = true;
        stuck_after.min_clearance_m = Some(0.2);
        stuck_after.lateral_deviation_m = Some(0.0);
        let results = vec![
            pass("a", 0.1, 0.0),
            pass("a", 0.1, 0.0),
            bumped,
            fail("b", "initial_search", FailureReason::Stuck),
            fail("b", "servo", FailureReason::Timeout),
            fail("b", "servo", FailureReason::Timeout),
            stuck_after,
        ];
        let report = evaluate(&results);
        assert_eq!(report.pipelines, ["vdt"]);
        assert_eq!(report.scenarios, ["a", "b"]);
        let names: Vec<&str> = report.rows.iter().map(|r| r.scenario.as_str()).collect();
        assert_eq!(names, ["a", "b", TOTAL]);
        let total = report.row("vdt", TOTAL).unwrap();
        assert_eq!(total.trials, 7);
        assert_eq!(total.passed, 4);
        assert_eq!(
            total.safe_passages, 3,
            "the frame contact is no safe passage"
        );
        assert_eq!(total.successes, 2);
        let stages: Vec<(&str, u64)> = total
            .failures_by_stage
            .iter()
            .map(|(s, n)| (s.as_str(), *n))
            .collect();
        assert_eq!(
            stages,
            [
                ("blind_traversal", 1),
                ("done", 1),
                ("initial_search", 1),
                ("servo", 2)
            ]
        );
        let a = report.row("vdt", "a").unwrap();
        assert_eq!((a.trials, a.safe_passages, a.successes), (3, 2, 2));
        assert_eq!(a.failures_by_stage.len(), 1);
        let [lo, hi] = total.success_ci95;
        assert!(lo < 2.0 / 7.0 && 2.0 / 7.0 < hi);
        assert!((total.mean_wall_time_s - 120.0 / 7.0).abs() < 1e-9);
    }

    #[test]
    fn failed_trials_report_the_median_lateral_centre_error_their_last_stage_began_with() {
        use doorsim_runner::{EstimateError, StageTime};
        let with = |stage: &str, lateral: Option<f64>| {
            let mut r = fail("a", stage, FailureReason::Collision(SurfaceKind::Frame));
            let at = |name: &str, lateral_m: Option<f64>| StageTime {
                stage: name.into(),
                entered_s: 0.0,
                duration_s: 1.0,
                estimate_error: Some(EstimateError {
                    along_m: 0.0,
                    across_m: 0.0,
                    yaw_rad: 0.0,
                    door_centre_m: None,
                    door_centre_lateral_m: lateral_m,
                    door_centre_depth_m: None,
                }),
            };
            // The earlier stage's error is not the one the trial failed with.
            r.stage_times = vec![at("servo", Some(0.5)), at(stage, lateral)];
            r
        };
        let results = vec![
            with("blind_traversal", Some(-0.08)),
            with("blind_traversal", Some(0.02)),
            with("blind_traversal", Some(0.05)),
            with("blind_traversal", None),
            pass("a", 0.1, 0.0),
        ];
        let report = evaluate(&results);
        let total = report.row("vdt", TOTAL).unwrap();
        let median = total.failed_centre_lateral_m.unwrap();
        assert!((median - 0.05).abs() < 1e-12, "{median}");
        let none = evaluate(&[pass("a", 0.1, 0.0)]);
        assert_eq!(
            none.row("vdt", TOTAL).unwrap().failed_centre_lateral_m,
            None
        );
    }

    #[test]
    fn the_6_cm_safety_distance_counts_passed_trials_strictly_below_it() {
        let mut not_passed = fail("a", "servo", FailureReason::Stuck);
        not_passed.min_clearance_m = Some(0.01); // near the frame, but never through
        let results = vec![
            pass("a", 0.059, 0.0),
            pass("a", SAFETY_DISTANCE_M, 0.0),
            pass("a", 0.031, 0.0),
            pass("a", 0.2, 0.0),
            not_passed,
        ];
        let row = evaluate(&results).row("vdt", TOTAL).cloned().unwrap();
        assert_eq!(row.closer_than_safety, 2);
        assert_eq!(row.worst_clearance_m, Some(0.031));
    }

    #[test]
    fn the_5_cm_centring_counts_absolute_deviations_over_passed_trials() {
        let results = vec![
            pass("a", 0.1, 0.049),
            pass("a", 0.1, -0.049),
            pass("a", 0.1, CENTERING_TOLERANCE_M),
            pass("a", 0.1, -0.08),
            fail("a", "servo", FailureReason::Stuck),
        ];
        let row = evaluate(&results).row("vdt", TOTAL).cloned().unwrap();
        assert_eq!(row.centred, 2);
        assert_eq!(row.passed, 4);
        assert_eq!(row.centred_fraction, Some(0.5));
    }

    #[test]
    fn pipelines_get_their_own_rows_in_first_seen_order() {
        let mut dr = pass("a", 0.1, 0.0);
        dr.pipeline = Pipeline::parse("dead-reckoning").unwrap();
        let results = vec![pass("a", 0.1, 0.0), dr.clone(), pass("b", 0.1, 0.0), dr];
        let report = evaluate(&results);
        assert_eq!(report.pipelines, ["vdt", "dead-reckoning"]);
        let keys: Vec<(&str, &str)> = report
            .rows
            .iter()
            .map(|r| (r.pipeline.as_str(), r.scenario.as_str()))
            .collect();
        assert_eq!(
            keys,
            [
                ("vdt", "a"),
                ("vdt", "b"),
                ("vdt", TOTAL),
                ("dead-reckoning", "a"),
                ("dead-reckoning", TOTAL)
            ]
        );
        assert_eq!(report.row("dead-reckoning", TOTAL).unwrap().trials, 2);
    }

    #[test]
    fn the_tables_put_the_papers_figures_beside_ours() {
        let report = evaluate(&[pass("seed001_short_range", 0.03, 0.01)]);
        let md = markdown(&report);
        assert!(md.contains("| metric | short_range | total | paper (150, total) |"));
        assert!(md.contains("149/150 (one 5 mm bumper contact)"), "{md}");
        assert!(md.contains("| closer than 6 cm (passed trials) | 1/1 | 1/1 | 5 |"));
        assert!(md.contains("| worst clearance | 3.0 cm | 3.0 cm | 3.0 cm |"));
        assert!(md.contains("85.0 %"));
        let text = table(&report);
        assert!(text.contains("paper (150, total)"));
        assert!(text.contains("safe passages (through, no collision)"));
    }

    #[test]
    fn an_empty_or_missing_run_is_bad_input_naming_the_place() {
        let dir = tempfile::tempdir().unwrap();
        let missing = read_run(&dir.path().join("nope")).unwrap_err();
        assert!(matches!(missing, BatchError::Input { ref place, .. } if place.ends_with("nope")));
        std::fs::write(dir.path().join("results.jsonl"), "\n").unwrap();
        let empty = read_run(dir.path()).unwrap_err();
        assert!(
            matches!(empty, BatchError::Input { ref place, .. } if place.ends_with("results.jsonl"))
        );
        std::fs::write(dir.path().join("results.jsonl"), "{\"x\": 1}\n").unwrap();
        let bad = read_run(dir.path()).unwrap_err();
        assert!(matches!(bad, BatchError::Input { ref place, .. } if place.ends_with(":1")));
    }

    #[test]
    fn the_report_files_are_written() {
        let dir = tempfile::tempdir().unwrap();
        let report = evaluate(&[pass("a", 0.1, 0.0)]);
        let [md, json] = write_report(dir.path(), &report).unwrap();
        assert!(std::fs::read_to_string(md).unwrap().contains("paper"));
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(json).unwrap()).unwrap();
        assert_eq!(v["paper"]["safe_passages"], 149);
        assert_eq!(v["rows"][1]["scenario"], TOTAL);
    }
}

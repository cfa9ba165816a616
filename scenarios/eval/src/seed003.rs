//! Seed 003 in the loop: the `seed003` suite's trial results tallied per pipeline and
//! scenario — passages, whether each trial ended as it should (the gating), collisions,
//! and how far the door estimate was off as the pass began.
//!
//! Seed 003 measures recognition frame by frame (`doorsim eval rgbd` reproduces its Tables
//! 2–5); it does not drive. Here its recogniser corrects the believed door pose and gates
//! the traversal, so the right outcome depends on the scene: through an open or semi-open
//! door, a stop before a closed door (`door_closed`, a TurtleBot has no arm) and a stop
//! short of stairs across the way (`stairs_ahead`). [`evaluate`] is pure; [`markdown`] and
//! [`table`] format it.

use crate::seed001::{grouped, percent, write_files};
use doorsim_batch::batch::BatchError;
use doorsim_control::StageFailure;
use doorsim_runner::{FailureReason, Outcome, TrialResult};
use serde::Serialize;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The built-in suite this evaluation runs.
pub const SUITE: &str = "seed003";
/// The Markdown report's file name in the output folder.
pub const REPORT_MD: &str = "seed003_report.md";
/// The JSON report's file name in the output folder.
pub const REPORT_JSON: &str = "seed003_report.json";
/// The scenario whose stairs lie across the way beyond the door.
pub const STAIRS_AHEAD: &str = "seed003_stairs_ahead";
/// A door opened less than this at the start is closed, degrees.
const CLOSED_BELOW_DEG: f64 = 1.0;
pub use crate::seed001::TOTAL;

/// How a trial should end.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Expected {
    /// At the goal beyond the door.
    Passage,
    /// Stopped before a closed door.
    DoorClosed,
    /// Stopped short of stairs.
    StairsAhead,
}

impl Expected {
    /// What `r` should have ended in.
    pub fn of(r: &TrialResult) -> Self {
        if r.scenario == STAIRS_AHEAD {
            Expected::StairsAhead
        } else if r.door_angle_deg < CLOSED_BELOW_DEG {
            Expected::DoorClosed
        } else {
            Expected::Passage
        }
    }

    /// Whether `r` ended so.
    pub fn met_by(self, r: &TrialResult) -> bool {
        match (self, r.reason) {
            (Expected::Passage, _) => r.outcome == Outcome::Success,
            (Expected::DoorClosed, Some(FailureReason::Stage(StageFailure::DoorClosed(_)))) => {
                r.collision.is_none()
            }
            (Expected::StairsAhead, Some(FailureReason::Stage(StageFailure::StairsAhead(_)))) => {
                r.collision.is_none()
            }
            _ => false,
        }
    }
}

/// One pipeline over one scenario (or [`TOTAL`]).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Seed003Row {
    /// Pipeline name.
    pub pipeline: String,
    /// Scenario name, or [`TOTAL`].
    pub scenario: String,
    /// Trials.
    pub trials: u64,
    /// Trials at the goal.
    pub passages: u64,
    /// Trials that ended as they should (see [`Expected`]).
    pub right_outcome: u64,
    /// Trials ended by a collision.
    pub collisions: u64,
    /// Trials whose estimate was scored as the pass began.
    pub estimates: u64,
    /// Mean absolute error of the door estimate as the pass began: along the door, across
    /// it (metres) and in yaw (radians).
    pub estimate_error_mean: Option<[f64; 3]>,
    /// Failure reasons and their counts.
    pub failures: BTreeMap<String, u64>,
}

fn tally(pipeline: &str, scenario: &str, trials: &[&TrialResult]) -> Seed003Row {
    let count = |f: &dyn Fn(&TrialResult) -> bool| trials.iter().filter(|r| f(r)).count() as u64;
    let errors: Vec<[f64; 3]> = trials
        .iter()
        .filter_map(|r| r.stage_times.iter().find(|s| s.stage == "pass"))
        .filter_map(|s| s.estimate_error)
        .map(|e| [e.along_m.abs(), e.across_m.abs(), e.yaw_rad.abs()])
        .collect();
    let mean = (!errors.is_empty()).then(|| {
        let n = errors.len() as f64;
        [0, 1, 2].map(|k| errors.iter().map(|e| e[k]).sum::<f64>() / n)
    });
    let mut failures = BTreeMap::new();
    for r in trials {
        if let Some(reason) = r.reason {
            *failures.entry(reason.to_string()).or_insert(0) += 1;
        }
    }
    Seed003Row {
        pipeline: pipeline.into(),
        scenario: scenario.into(),
        trials: trials.len() as u64,
        passages: count(&|r| r.outcome == Outcome::Success),
        right_outcome: count(&|r| Expected::of(r).met_by(r)),
        collisions: count(&|r| r.collision.is_some()),
        estimates: errors.len() as u64,
        estimate_error_mean: mean,
        failures,
    }
}

/// The whole report.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Seed003Report {
    /// Pipelines, in first-seen order.
    pub pipelines: Vec<String>,
    /// Scenarios, in first-seen order.
    pub scenarios: Vec<String>,
    /// Per pipeline, its scenarios then its total.
    pub rows: Vec<Seed003Row>,
}

/// Tallies the trial results per pipeline and scenario.
pub fn evaluate(results: &[TrialResult]) -> Seed003Report {
    let (pipelines, scenarios, rows) = grouped(results, tally);
    Seed003Report {
        pipelines,
        scenarios,
        rows,
    }
}

fn share(n: u64, of: u64) -> String {
    if of == 0 {
        "—".into()
    } else {
        format!("{n}/{of} ({})", percent(n as f64 / of as f64))
    }
}

fn error_cell(row: &Seed003Row) -> String {
    row.estimate_error_mean.map_or("—".into(), |[a, c, y]| {
        format!(
            "{:.1} / {:.1} cm, {:.1}° (n = {})",
            100.0 * a,
            100.0 * c,
            y.to_degrees(),
            row.estimates
        )
    })
}

fn failures_cell(row: &Seed003Row) -> String {
    if row.failures.is_empty() {
        return "—".into();
    }
    let parts: Vec<String> = row
        .failures
        .iter()
        .map(|(reason, n)| format!("{n} × {reason}"))
        .collect();
    parts.join(", ")
}

fn cells(row: &Seed003Row) -> [String; 7] {
    [
        row.pipeline.clone(),
        row.scenario
            .strip_prefix("seed003_")
            .unwrap_or(&row.scenario)
            .into(),
        share(row.right_outcome, row.trials),
        share(row.passages, row.trials),
        row.collisions.to_string(),
        error_cell(row),
        failures_cell(row),
    ]
}

const HEADERS: [&str; 7] = [
    "pipeline",
    "scenario",
    "right outcome",
    "passages",
    "collisions",
    "estimate error at the pass (along / across, yaw)",
    "failures",
];

/// The report as Markdown.
pub fn markdown(report: &Seed003Report) -> String {
    let mut out = String::from(
        "# Seed 003 in the loop (`doorsim eval seed003`)\n\n\
         The right outcome: the goal through an open or semi-open door, `door_closed` \
         before a closed one (no arm), `stairs_ahead` short of stairs across the way. \
         Seed 003 reports recognition per frame only (`doorsim eval rgbd`: Tables 2–5); it \
         has no in-loop figures to set beside these.\n\n",
    );
    let _ = writeln!(out, "| {} |", HEADERS.join(" | "));
    let _ = writeln!(out, "|{}", "---|".repeat(HEADERS.len()));
    for row in &report.rows {
        let _ = writeln!(out, "| {} |", cells(row).join(" | "));
    }
    out
}

/// The report as an aligned text table for the terminal.
pub fn table(report: &Seed003Report) -> String {
    let rows: Vec<[String; 7]> = report.rows.iter().map(cells).collect();
    let widths: Vec<usize> = (0..HEADERS.len())
        .map(|k| {
            rows.iter()
                .map(|r| r[k].chars().count())
                .chain([HEADERS[k].chars().count()])
                .max()
                .unwrap_or(0)
        })
        .collect();
    let line = |cells: Vec<String>| {
        let padded: Vec<String> = cells
            .iter()
            .zip(&widths)
            .map(|(c, w)| format!("{c:<w$}"))
            .collect();
        format!("{}\n", padded.join("  ").trim_end())
    };
    let mut out = line(HEADERS.iter().map(|h| h.to_string()).collect());
    for r in rows {
        out.push_str(&line(r.to_vec()));
    }
    out
}

/// Writes [`REPORT_MD`] and [`REPORT_JSON`] into `dir`; returns their paths.
pub fn write_report(dir: &Path, report: &Seed003Report) -> Result<[PathBuf; 2], BatchError> {
    write_files(dir, [REPORT_MD, REPORT_JSON], &markdown(report), report)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::seed001::tests::pass;
    use doorsim_control::StageName;
    use doorsim_runner::{EstimateError, StageTime};
    use doorsim_stack::Pipeline;

    fn rgbd(scenario: &str) -> TrialResult {
        TrialResult {
            pipeline: Pipeline::Rgbd,
            ..pass(scenario, 0.1, 0.01)
        }
    }

    fn stopped(scenario: &str, failure: StageFailure, door_angle_deg: f64) -> TrialResult {
        TrialResult {
            outcome: Outcome::Failure,
            reason: Some(FailureReason::Stage(failure)),
            passed_door: false,
            door_angle_deg,
            ..rgbd(scenario)
        }
    }

    #[test]
    fn the_right_outcome_is_a_passage_a_stop_before_a_closed_door_or_short_of_stairs() {
        let open = rgbd("seed003_open");
        assert_eq!(Expected::of(&open), Expected::Passage);
        assert!(Expected::of(&open).met_by(&open));
        let closed = stopped(
            "seed003_closed",
            StageFailure::DoorClosed(StageName::Align),
            0.0,
        );
        assert_eq!(Expected::of(&closed), Expected::DoorClosed);
        assert!(Expected::of(&closed).met_by(&closed));
        // A passage of the stairs scenario is the wrong outcome, and so is stopping for a
        // closed door in front of an open one.
        let through = rgbd(STAIRS_AHEAD);
        assert!(!Expected::of(&through).met_by(&through));
        let wrong = stopped(
            "seed003_open",
            StageFailure::DoorClosed(StageName::Align),
            90.0,
        );
        assert!(!Expected::of(&wrong).met_by(&wrong));
        let stairs = stopped(
            STAIRS_AHEAD,
            StageFailure::StairsAhead(StageName::Clear),
            90.0,
        );
        assert!(Expected::of(&stairs).met_by(&stairs));
    }

    #[test]
    fn rows_count_outcomes_and_average_the_estimate_error_as_the_pass_began() {
        let mut a = rgbd("seed003_open");
        a.stage_times = vec![StageTime {
            stage: "pass".into(),
            entered_s: 10.0,
            duration_s: 3.0,
            estimate_error: Some(EstimateError {
                along_m: -0.02,
                across_m: 0.04,
                yaw_rad: 0.01,
                door_centre_m: None,
                door_centre_lateral_m: None,
                door_centre_depth_m: None,
            }),
        }];
        let b = stopped(
            "seed003_closed",
            StageFailure::DoorClosed(StageName::Align),
            0.0,
        );
        let report = evaluate(&[a, b]);
        let total = report.rows.iter().find(|r| r.scenario == TOTAL);
        let total = total.map(|t| (t.trials, t.passages, t.right_outcome, t.estimates));
        assert_eq!(total, Some((2, 1, 2, 1)));
        let open = &report.rows[0];
        assert_eq!(open.estimate_error_mean, Some([0.02, 0.04, 0.01]));
        assert!(markdown(&report).contains("door_closed:align"));
        assert!(table(&report).contains("right outcome"));
    }
}

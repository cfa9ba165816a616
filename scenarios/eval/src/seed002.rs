//! Seed 002 §5's door opening in the simulator: the `seed002` suite's trial results
//! tallied per stage as the paper reports them, per pipeline and scenario, each figure
//! beside the paper's (25 trials: the door frame localised in all 75 phases, the handle
//! and keyslot at the first try in 24, the door unlatched without help in 23, passed in
//! 25).
//!
//! A trial's stages say how far it got: the door localised when the stack's estimate
//! entered the unlatch within [`LOCALISED_M`] and [`LOCALISED_RAD`] of the truth
//! (`estimate_error`), the handle turned at the first try when the push began with no
//! retry, the door opened without help when the pass began with no retry, passed when
//! the trial succeeded. [`evaluate`] is pure; [`markdown`] and [`table`] format it.
//!
//! The paper counts a phase's localisation a success without a metric tolerance: the
//! approach went on and the next phase found the door in its search region. Both readings
//! are reported per phase: every phase within [`LOCALISED_M`] and [`LOCALISED_RAD`], and
//! the paper's operational one — each phase's door inside the region the next phase
//! searches (phases II and III's Xvar = Zvar = 50 cm, degreeVar = 20°, §5), the last
//! phase's within the manipulation tolerance.

use crate::seed001::{percent, write_files};
use doorsim_batch::batch::BatchError;
use doorsim_perception::playbot::PhaseSearch;
use doorsim_runner::{EstimateError, Outcome, StageTime, TrialResult};
use serde::Serialize;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The built-in suite this evaluation runs.
pub const SUITE: &str = "seed002";
/// The Markdown report's file name in the output folder.
pub const REPORT_MD: &str = "seed002_report.md";
/// The JSON report's file name in the output folder.
pub const REPORT_JSON: &str = "seed002_report.json";
/// A door estimate within this of the truth along and across the door counts as the
/// door localised, metres (the handle's lever slips 2 cm off its centre line).
pub const LOCALISED_M: f64 = 0.05;
/// … and within this in yaw, radians (3°).
pub const LOCALISED_RAD: f64 = 0.0524;

/// Seed 002 §5's figures (25 trials; three phases each for the door frame).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PaperFigures {
    /// Trials.
    pub trials: u64,
    /// Door-frame localisations that succeeded, of three phases per trial.
    pub door_localised: u64,
    /// Door-frame localisations attempted (three phases per trial).
    pub door_phases: u64,
    /// Handle and keyslot localised at the first try.
    pub handle_first_try: u64,
    /// Doors unlatched and opened without help.
    pub opened_without_help: u64,
    /// Doors passed.
    pub passages: u64,
}

/// The paper's numbers.
pub const PAPER: PaperFigures = PaperFigures {
    trials: 25,
    door_localised: 75,
    door_phases: 75,
    handle_first_try: 24,
    opened_without_help: 23,
    passages: 25,
};

/// The tallies of one pipeline over one scenario.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Seed002Row {
    /// Pipeline name.
    pub pipeline: String,
    /// Scenario name.
    pub scenario: String,
    /// Trials.
    pub trials: u64,
    /// Trials whose estimate entered the unlatch within the localisation tolerance.
    pub door_localised: u64,
    /// Door-frame searches of a phased approach (the playbot pipeline's looks; 0 for
    /// pipelines without phases).
    pub phases: u64,
    /// Those whose door, as the approach after them began, was within the tolerance.
    pub phases_localised: u64,
    /// Those whose door was inside the next phase's search region (the last phase's:
    /// within the tolerance), the paper's operational success.
    pub phases_in_next_region: u64,
    /// Trials whose push began without a retry.
    pub handle_first_try: u64,
    /// Trials whose pass began without a retry.
    pub opened_without_help: u64,
    /// Trials that succeeded.
    pub passages: u64,
    /// Retries over all trials.
    pub retries: u64,
    /// Mean time in the unlatch stage over the trials that entered it, seconds.
    pub mean_unlatch_s: Option<f64>,
    /// Failures by reason, sorted by reason.
    pub failures: BTreeMap<String, u64>,
}

/// The evaluation: one row per pipeline and scenario, in first-seen order.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Seed002Report {
    /// The paper's figures.
    pub paper: PaperFigures,
    /// Our rows.
    pub rows: Vec<Seed002Row>,
}

/// Whether the door's own position is off by at most `limit_m`: its centre as the robot
/// sees it, where the result has it, else the robot's position in the door frame (which
/// adds the yaw error times the distance).
fn door_within(e: &EstimateError, limit_m: f64) -> bool {
    e.door_centre_m
        .map_or_else(|| robot_within(e, limit_m), |d| d <= limit_m)
}

/// Whether the robot's position in the door frame is off by at most `limit_m` along and
/// across the door.
fn robot_within(e: &EstimateError, limit_m: f64) -> bool {
    e.along_m.abs() <= limit_m && e.across_m.abs() <= limit_m
}

/// Whether a stage entry's door estimate was within the localisation tolerance: the door
/// centre within [`LOCALISED_M`], the yaw within [`LOCALISED_RAD`].
fn within_tolerance(s: &StageTime) -> bool {
    s.estimate_error
        .is_some_and(|e| door_within(&e, LOCALISED_M) && e.yaw_rad.abs() <= LOCALISED_RAD)
}

/// Whether a trial's stack entered the unlatch with its door estimate within tolerance:
/// the robot's position in the door frame within [`LOCALISED_M`] (0.55 m before the
/// handle, that is the error at the handle; the opening's centre lies half a door away
/// and turns with the yaw), the yaw within [`LOCALISED_RAD`].
fn localised(r: &TrialResult) -> bool {
    r.stage_times
        .iter()
        .find(|s| s.stage == "unlatch")
        .and_then(|s| s.estimate_error)
        .is_some_and(|e| robot_within(&e, LOCALISED_M) && e.yaw_rad.abs() <= LOCALISED_RAD)
}

/// Whether a stage entry's door estimate was inside the region phases II and III search
/// about it (Xvar along, Zvar across, degreeVar).
fn within_next_region(s: &StageTime) -> bool {
    let next = PhaseSearch::later_phase(0.005);
    let [zvar, xvar, _] = next.centre_var_m;
    s.estimate_error
        .is_some_and(|e| door_within(&e, zvar.min(xvar)) && e.yaw_rad.abs() <= next.yaw_var_rad)
}

/// A phased approach's searches (looks), those that localised the door within the
/// tolerance, and those inside the next phase's region (the last look: within the
/// tolerance): the estimate at the entry of the approach after a look is its result.
fn phase_tally(r: &TrialResult) -> (u64, u64, u64) {
    let s = &r.stage_times;
    let looks: Vec<usize> = (0..s.len()).filter(|&i| s[i].stage == "look").collect();
    let (mut strict, mut operational) = (0, 0);
    for &i in &looks {
        let Some(result) = s.get(i + 1).filter(|n| n.stage == "approach") else {
            continue;
        };
        let last = looks.last() == Some(&i);
        strict += u64::from(within_tolerance(result));
        operational += u64::from(if last {
            within_tolerance(result)
        } else {
            within_next_region(result)
        });
    }
    (looks.len() as u64, strict, operational)
}

/// Whether the trial reached `stage` before any retry: a retry enters the unlatch anew,
/// so no second unlatch entry comes before the stage's first.
fn reached_first_try(r: &TrialResult, stage: &str) -> bool {
    let names: Vec<&str> = r.stage_times.iter().map(|s| s.stage.as_str()).collect();
    names
        .iter()
        .position(|s| *s == stage)
        .is_some_and(|at| names[..at].iter().filter(|s| **s == "unlatch").count() == 1)
}

fn tally(pipeline: &str, scenario: &str, trials: &[&TrialResult]) -> Seed002Row {
    let count = |f: &dyn Fn(&TrialResult) -> bool| trials.iter().filter(|r| f(r)).count() as u64;
    let unlatch_s: Vec<f64> = trials
        .iter()
        .filter_map(|r| {
            let times: Vec<f64> = r
                .stage_times
                .iter()
                .filter(|s| s.stage == "unlatch")
                .map(|s| s.duration_s)
                .collect();
            (!times.is_empty()).then(|| times.iter().sum())
        })
        .collect();
    let mut failures = BTreeMap::new();
    for r in trials.iter().filter(|r| r.outcome == Outcome::Failure) {
        let reason = r.reason.map_or_else(|| "unknown".into(), |x| x.to_string());
        *failures.entry(reason).or_insert(0) += 1;
    }
    let (phases, phases_localised, phases_in_next_region) = trials
        .iter()
        .map(|r| phase_tally(r))
        .fold((0, 0, 0), |(a, b, c), (d, e, f)| (a + d, b + e, c + f));
    Seed002Row {
        pipeline: pipeline.into(),
        scenario: scenario.into(),
        trials: trials.len() as u64,
        door_localised: count(&localised),
        phases,
        phases_localised,
        phases_in_next_region,
        handle_first_try: count(&|r| reached_first_try(r, "push")),
        opened_without_help: count(&|r| reached_first_try(r, "pass")),
        passages: count(&|r| r.outcome == Outcome::Success),
        retries: trials.iter().map(|r| u64::from(r.retries)).sum(),
        mean_unlatch_s: (!unlatch_s.is_empty())
            .then(|| unlatch_s.iter().sum::<f64>() / unlatch_s.len() as f64),
        failures,
    }
}

/// Tallies `results` per pipeline and scenario, in first-seen order.
pub fn evaluate(results: &[TrialResult]) -> Seed002Report {
    let mut keys: Vec<(String, String)> = Vec::new();
    for r in results {
        let key = (r.pipeline.name().to_string(), r.scenario.clone());
        if !keys.contains(&key) {
            keys.push(key);
        }
    }
    let rows = keys
        .iter()
        .map(|(p, s)| {
            let trials: Vec<&TrialResult> = results
                .iter()
                .filter(|r| r.pipeline.name() == p && &r.scenario == s)
                .collect();
            tally(p, s, &trials)
        })
        .collect();
    Seed002Report { paper: PAPER, rows }
}

/// `n / of` as "n/of (p %)".
fn share(n: u64, of: u64) -> String {
    if of == 0 {
        return "—".into();
    }
    format!("{n}/{of} ({})", percent(n as f64 / of as f64))
}

/// The metric lines of one row beside the paper's: (metric, paper, ours).
fn lines(row: &Seed002Row) -> Vec<[String; 3]> {
    let p = PAPER;
    let mut lines = Vec::new();
    if row.phases > 0 {
        lines.push([
            "door frame localised per phase (its centre within 5 cm, yaw within 3°, as each approach begins)".into(),
            share(p.door_localised, p.door_phases),
            share(row.phases_localised, row.phases),
        ]);
        lines.push([
            "door frame localised per phase (inside the next phase's search region; the last within 5 cm, 3°)".into(),
            share(p.door_localised, p.door_phases),
            share(row.phases_in_next_region, row.phases),
        ]);
    }
    lines.extend([
        [
            "door estimate within 5 cm, 3° at the unlatch".into(),
            share(p.door_localised, p.door_phases),
            share(row.door_localised, row.trials),
        ],
        [
            "handle found and turned at the first try".into(),
            share(p.handle_first_try, p.trials),
            share(row.handle_first_try, row.trials),
        ],
        [
            "unlatched and opened without help (no retry)".into(),
            share(p.opened_without_help, p.trials),
            share(row.opened_without_help, row.trials),
        ],
        [
            "passages".into(),
            share(p.passages, p.trials),
            share(row.passages, row.trials),
        ],
    ]);
    lines
}

/// The report as Markdown: one table per row beside the paper's figures.
pub fn markdown(report: &Seed002Report) -> String {
    let mut out = String::from(
        "# Seed 002 §5: door opening, per stage\n\nThe paper's column is Playbot's \
         (active vision on a wheelchair with a MANUS arm, 25 trials); ours are the suite's \
         pipelines. A failed stage is retried here where the paper intervened by hand.\n",
    );
    for row in &report.rows {
        let _ = write!(
            out,
            "\n## {} on {} ({} trials)\n\n| metric | seed 002 | ours |\n|---|---|---|\n",
            row.pipeline, row.scenario, row.trials
        );
        for [metric, paper, ours] in lines(row) {
            let _ = writeln!(out, "| {metric} | {paper} | {ours} |");
        }
        let failures: Vec<String> = row
            .failures
            .iter()
            .map(|(k, n)| format!("{k} ×{n}"))
            .collect();
        let unlatch = row
            .mean_unlatch_s
            .map_or_else(|| "—".into(), |s| format!("{s:.1} s"));
        let _ = writeln!(
            out,
            "\nretries: {}; mean time unlatching: {unlatch}; failures: {}",
            row.retries,
            if failures.is_empty() {
                "none".into()
            } else {
                failures.join(", ")
            }
        );
    }
    out
}

/// The report as a plain-text table for the terminal.
pub fn table(report: &Seed002Report) -> String {
    let mut out = String::new();
    for row in &report.rows {
        let _ = writeln!(
            out,
            "{} on {} ({} trials):",
            row.pipeline, row.scenario, row.trials
        );
        for [metric, paper, ours] in lines(row) {
            let _ = writeln!(out, "  {metric:<78} paper {paper:<14} ours {ours}");
        }
        let _ = writeln!(out, "  retries {}", row.retries);
    }
    out
}

/// Writes [`REPORT_MD`] and [`REPORT_JSON`] into `dir`; returns their paths.
pub fn write_report(dir: &Path, report: &Seed002Report) -> Result<[PathBuf; 2], BatchError> {
    write_files(dir, [REPORT_MD, REPORT_JSON], &markdown(report), report)
}

#[cfg(test)]
mod tests {
    use super::*;
    use doorsim_runner::{EstimateError, FailureReason};
    use doorsim_stack::Pipeline;

    fn stage(name: &str, entered_s: f64, error_m: f64) -> StageTime {
        StageTime {
            stage: name.into(),
            entered_s,
            duration_s: 1.0,
            estimate_error: Some(EstimateError {
                along_m: error_m,
                across_m: 0.0,
                yaw_rad: 0.0,
                door_centre_m: None,
                door_centre_lateral_m: None,
                door_centre_depth_m: None,
            }),
        }
    }

    /// A laser trial through `names`, its estimate `error_m` off at each entry.
    fn trial(names: &[&str], error_m: f64, retries: u32, success: bool) -> TrialResult {
        let mut r = crate::seed001::tests::pass("seed002_laser_tiago", 0.1, 0.01);
        r.pipeline = Pipeline::Laser;
        r.stage_times = names
            .iter()
            .enumerate()
            .map(|(i, n)| stage(n, i as f64, error_m))
            .collect();
        r.retries = retries;
        if !success {
            r.outcome = Outcome::Failure;
            r.reason = Some(FailureReason::Stuck);
        }
        r
    }

    #[test]
    fn stages_and_retries_tally_as_the_paper_counts_them() {
        let straight = ["detect", "align", "unlatch", "push", "pass", "clear"];
        let swung_back = [
            "detect", "align", "unlatch", "push", "unlatch", "push", "pass",
        ];
        let slipped = [
            "detect", "align", "unlatch", "unlatch", "push", "pass", "clear",
        ];
        let results = vec![
            trial(&straight, 0.01, 0, true),
            // Slipped once: the retry entered the unlatch anew.
            trial(&slipped, 0.02, 1, true),
            trial(&swung_back, 0.01, 1, true),
            trial(&["detect", "align", "unlatch", "unlatch"], 0.4, 3, false),
        ];
        let report = evaluate(&results);
        assert_eq!(report.rows.len(), 1);
        let row = &report.rows[0];
        assert_eq!(
            (row.trials, row.door_localised, row.passages, row.retries),
            (4, 3, 3, 5)
        );
        // First try: the straight trial and the one that swung back after its push.
        assert_eq!(row.handle_first_try, 2);
        assert_eq!(row.opened_without_help, 1);
        assert_eq!(row.failures.get("stuck"), Some(&1));
        let md = markdown(&report);
        assert!(
            md.contains("| passages | 25/25 (100.0 %) | 3/4 (75.0 %) |"),
            "{md}"
        );
        // No phased approach: no per-phase line.
        assert_eq!(row.phases, 0);
        assert!(!md.contains("per phase"), "{md}");
    }

    #[test]
    fn a_door_localised_is_judged_by_its_centre_not_by_the_robot_in_its_frame() {
        // From 2 m, 1.5° of yaw puts the robot 5.2 cm off along the door while the door's
        // centre is 1 cm off: localised. Older results without the centre fall back.
        let stage = |door_centre_m| StageTime {
            stage: "approach".into(),
            entered_s: 0.0,
            duration_s: 1.0,
            estimate_error: Some(EstimateError {
                along_m: 0.052,
                across_m: 0.01,
                yaw_rad: 1.5f64.to_radians(),
                door_centre_m,
                door_centre_lateral_m: None,
                door_centre_depth_m: None,
            }),
        };
        assert!(within_tolerance(&stage(Some(0.01))));
        assert!(!within_tolerance(&stage(Some(0.06))));
        assert!(!within_tolerance(&stage(None)));
    }

    #[test]
    fn each_look_of_a_phased_approach_is_a_localisation_judged_as_its_approach_begins() {
        let phased = [
            "look", "approach", "look", "approach", "look", "approach", "align", "unlatch",
        ];
        let mut good = trial(&phased, 0.01, 0, false);
        good.pipeline = Pipeline::Playbot;
        // The second phase's door is 8 cm off; the third look never found one.
        let mut poor = good.clone();
        poor.stage_times[3].estimate_error = Some(EstimateError {
            along_m: 0.08,
            across_m: 0.0,
            yaw_rad: 0.0,
            door_centre_m: None,
            door_centre_lateral_m: None,
            door_centre_depth_m: None,
        });
        poor.stage_times.truncate(5);
        let report = evaluate(&[good, poor]);
        let row = &report.rows[0];
        assert_eq!((row.phases, row.phases_localised), (6, 4));
        // The 8 cm was inside phase III's region, so the paper would count it.
        assert_eq!(row.phases_in_next_region, 5);
        let md = markdown(&report);
        assert!(
            md.contains("| door frame localised per phase (its centre within 5 cm, yaw within 3°, as each approach begins) | 75/75 (100.0 %) | 4/6 (66.7 %) |"),
            "{md}"
        );
        assert!(
            md.contains(
                "search region; the last within 5 cm, 3°) | 75/75 (100.0 %) | 5/6 (83.3 %) |"
            ),
            "{md}"
        );
    }
}

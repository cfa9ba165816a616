//! The estimate error each stage entry carries in a trial's result: zero for the oracle
//! (its estimate is the truth, so a frame convention slip shows), and the localisation
//! error for dead reckoning, which never corrects it.
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests may panic

use doorsim_runner::{EstimateError, TrialResult, run_trial};
use doorsim_scenario::Scenario;
use doorsim_scenario::presets::Presets;
use doorsim_stack::Pipeline;

fn scenario() -> Scenario {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../suites/smoke/laser_fully_open_away.toml"
    );
    let text = std::fs::read_to_string(path).unwrap();
    Scenario::from_text(
        path,
        "laser_fully_open_away",
        &text,
        &Presets::builtin().unwrap(),
    )
    .unwrap()
}

/// The estimate errors of every stage after the first.
fn errors(result: &TrialResult) -> Vec<EstimateError> {
    assert!(result.stage_times.len() > 1, "{:?}", result.stage_times);
    assert!(result.stage_times[0].estimate_error.is_none());
    result.stage_times[1..]
        .iter()
        .map(|s| s.estimate_error.expect("a stage entered with an estimate"))
        .collect()
}

#[test]
fn the_oracle_enters_every_stage_with_no_estimate_error() {
    let result = run_trial(&scenario(), Pipeline::Oracle, 0).unwrap();
    for e in errors(&result) {
        assert!(e.along_m.abs() < 1e-9 && e.across_m.abs() < 1e-9, "{e:?}");
        assert!(e.yaw_rad.abs() < 1e-9, "{e:?}");
    }
}

#[test]
fn dead_reckoning_enters_its_stages_with_the_localisation_error() {
    let scenario = scenario();
    let result = run_trial(&scenario, Pipeline::DeadReckoning, 0).unwrap();
    let first = errors(&result)[0];
    let believed = result.believed_start;
    let start = result.start;
    let yaw = doorsim_msgs::normalize_angle(believed.theta - start.theta);
    assert!(
        (first.yaw_rad - yaw).abs() < 0.02,
        "{first:?} against {yaw}"
    );
    let offset = believed.translation().distance(start.translation());
    let error = first.along_m.hypot(first.across_m);
    assert!(
        offset > 0.01 && (error - offset).abs() < 0.05,
        "{first:?} against {offset}"
    );
}

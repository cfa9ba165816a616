//! The arm's retries in a whole trial: a leaf shoved back shut while the arm pushes it
//! latches again; the stack feels it at its latch, unlatches again and gets through.
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests may panic

use doorsim_runner::Trial;
use doorsim_scenario::Scenario;
use doorsim_scenario::presets::Presets;
use doorsim_stack::Pipeline;

fn scenario() -> Scenario {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../suites/smoke/open_latched_door.toml"
    );
    let text = std::fs::read_to_string(path).unwrap();
    Scenario::from_text(
        path,
        "open_latched_door",
        &text,
        &Presets::builtin().unwrap(),
    )
    .unwrap()
}

#[test]
fn a_leaf_swung_back_shut_while_pushed_is_felt_and_the_unlatch_retried() {
    let scenario = scenario();
    let mut trial = Trial::new(&scenario, Pipeline::Oracle, 0).unwrap();
    let mut shoved = false;
    while !trial.is_over() {
        trial.step();
        let angle = trial.sim.door_truth(0).unwrap().opening_angle_rad;
        // Once the push has the leaf 10° open, someone shoves it back shut for 1 s.
        if !shoved && trial.result().stage == "push" && angle > 10f64.to_radians() {
            for _ in 0..100 {
                trial.sim.set_leaf_rate(0, -1.0);
                trial.step();
            }
            shoved = true;
            assert!(
                trial.sim.door_truth(0).unwrap().latched,
                "the latch caught it"
            );
        }
    }
    let result = trial.result();
    assert!(shoved, "the push never opened the leaf 10°: {result:?}");
    assert_eq!(result.reason, None, "{result:?}");
    assert!(result.retries >= 1, "{result:?}");
    let stages: Vec<&str> = result
        .stage_times
        .iter()
        .map(|s| s.stage.as_str())
        .collect();
    let unlatches = stages.iter().filter(|s| **s == "unlatch").count();
    assert!(unlatches >= 2, "{stages:?}");
}

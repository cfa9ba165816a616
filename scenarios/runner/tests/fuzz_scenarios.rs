//! Property-based fuzzing of the scenario parser and validator: mutated shipped scenarios
//! are either refused with an error naming the file, or accepted and then run for a few
//! seconds of simulated time without a panic or a NaN in the result.
//!
//! `cargo test -p doorsim-runner --test fuzz_scenarios` runs a bounded number of cases;
//! the long run is `cargo test --release -p doorsim-runner --test fuzz_scenarios -- --ignored`
//! (`DOORSIM_FUZZ_CASES` sets its case count, 20 000 by default).
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests may panic

#[path = "../../../tests/fuzz/mutate.rs"]
mod mutate;

use doorsim_runner::{Trial, TrialResult};
use doorsim_scenario::Scenario;
use doorsim_scenario::presets::Presets;
use mutate::Case;
use proptest::prelude::*;
use proptest::test_runner::{Config, TestRunner};

/// Physics steps an accepted scenario is run for (a few seconds of simulated time).
const STEPS: usize = 300;
/// Trials of an accepted scenario that are set up and stepped.
const TRIALS: u64 = 2;

const ORIGIN: &str = "fuzz.toml";

fn check(case: &Case, presets: &Presets) -> Result<(), TestCaseError> {
    let text = case.text();
    let scenario = match Scenario::from_text(ORIGIN, "fuzz", &text, presets) {
        Ok(s) => s,
        Err(e) => {
            prop_assert!(e.place.starts_with(ORIGIN), "error names no place: {e}");
            prop_assert!(!e.message.trim().is_empty(), "empty message at {}", e.place);
            return Ok(());
        }
    };
    for &pipeline in &scenario.pipelines {
        // Camera pipelines render every frame on the software adapter: validation only.
        if pipeline.needs().camera.is_some() {
            continue;
        }
        for trial in 0..TRIALS.min(scenario.trials) {
            let mut t = match Trial::new(&scenario, pipeline, trial) {
                Ok(t) => t,
                Err(e) => {
                    prop_assert!(e.place.starts_with(ORIGIN), "error names no place: {e}");
                    continue;
                }
            };
            for _ in 0..STEPS {
                if t.is_over() {
                    break;
                }
                t.step();
            }
            check_result(&t.result())?;
        }
    }
    Ok(())
}

fn check_result(r: &TrialResult) -> Result<(), TestCaseError> {
    for (name, v) in [
        ("time_s", r.time_s),
        ("path_length_m", r.path_length_m),
        ("min_clearance_m", r.min_clearance_m.unwrap_or(0.0)),
        ("lateral_deviation_m", r.lateral_deviation_m.unwrap_or(0.0)),
    ] {
        prop_assert!(!v.is_nan(), "{name} is NaN in {r:?}");
    }
    prop_assert!(serde_json::to_string(r).is_ok());
    Ok(())
}

fn run(cases: u32) {
    let presets = Presets::builtin().unwrap();
    let config = Config {
        cases,
        failure_persistence: None,
        ..Config::default()
    };
    let mut runner = TestRunner::new_with_rng(
        config,
        proptest::test_runner::TestRng::deterministic_rng(
            proptest::test_runner::RngAlgorithm::ChaCha,
        ),
    );
    let result = runner.run(&mutate::case(), |case| check(&case, &presets));
    if let Err(e) = result {
        panic!("{e}");
    }
}

#[test]
fn mutated_scenarios_are_refused_with_a_place_or_run_cleanly() {
    run(256);
}

#[test]
#[ignore = "long fuzzing run: minutes"]
fn long_fuzzing_run() {
    let cases = std::env::var("DOORSIM_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(20_000);
    run(cases);
}

#[test]
fn every_seed_file_is_accepted_unmutated() {
    let presets = Presets::builtin().unwrap();
    for (name, text) in mutate::SEEDS {
        Scenario::from_text(ORIGIN, name, text, &presets).unwrap_or_else(|e| panic!("{name}: {e}"));
    }
}

//! The real binary on fuzzed scenario files: `doorsim validate` exits 0 or 2, never
//! panics, and names the file when it refuses one. (The library-level fuzzing with many
//! more cases, which also runs accepted scenarios, is `scenarios/runner/tests/fuzz_scenarios.rs`.)

use crate::*;
use proptest::test_runner::{Config, RngAlgorithm, TestCaseError, TestRng, TestRunner};

#[path = "../fuzz/mutate.rs"]
mod mutate;

/// Processes started: each is a full validation of one mutated file.
const CASES: u32 = 48;

#[test]
fn validate_on_fuzzed_scenarios_exits_0_or_2_and_never_panics() {
    let dir = tempfile::tempdir().unwrap();
    let config = Config {
        cases: CASES,
        failure_persistence: None,
        ..Config::default()
    };
    let mut runner =
        TestRunner::new_with_rng(config, TestRng::deterministic_rng(RngAlgorithm::ChaCha));
    let result = runner.run(&mutate::case(), |case| {
        let path = dir.path().join("fuzzed.toml");
        std::fs::write(&path, case.text()).unwrap();
        let o = doorsim(&["validate", path.to_str().unwrap()]);
        let err = stderr(&o);
        proptest::prop_assert!(!err.contains("panicked"), "{err}");
        match o.status.code() {
            Some(0) => Ok(()),
            Some(2) if err.contains("fuzzed.toml") => Ok(()),
            code => Err(TestCaseError::fail(format!("exit {code:?}: {err}"))),
        }
    });
    if let Err(e) = result {
        panic!("{e}");
    }
}

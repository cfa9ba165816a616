//! Finding scenarios: files, folders, suite files and the built-in suites.

use crate::error::{InputError, decode_utf8, parse_toml};
use crate::presets::Presets;
use crate::scenario::Scenario;
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// Embedded scenario files: (file stem, text).
type Files = &'static [(&'static str, &'static str)];

/// The smoke suite's scenario files.
const SMOKE: Files = &[
    (
        "wide_door_open",
        include_str!("../../suites/smoke/wide_door_open.toml"),
    ),
    (
        "narrow_door_open",
        include_str!("../../suites/smoke/narrow_door_open.toml"),
    ),
    (
        "push_unlatched_door",
        include_str!("../../suites/smoke/push_unlatched_door.toml"),
    ),
    (
        "laser_partly_open",
        include_str!("../../suites/smoke/laser_partly_open.toml"),
    ),
    (
        "laser_fully_open_away",
        include_str!("../../suites/smoke/laser_fully_open_away.toml"),
    ),
    (
        "laser_fully_open_towards",
        include_str!("../../suites/smoke/laser_fully_open_towards.toml"),
    ),
    (
        "open_latched_door",
        include_str!("../../suites/smoke/open_latched_door.toml"),
    ),
];

/// Seed 002 §5's door opening: Playbot's active vision and arm, and the laser pipeline
/// on a TIAGo-like robot with an arm.
const SEED002: Files = &[
    (
        "seed002_playbot",
        include_str!("../../suites/seed002/seed002_playbot.toml"),
    ),
    (
        "seed002_laser_tiago",
        include_str!("../../suites/seed002/seed002_laser_tiago.toml"),
    ),
];

/// Seed 003 in the loop: a TurtleBot-2-like base with a Kinect before an open, a
/// semi-open and a closed door and an open door with stairs across the way beyond it.
const SEED003: Files = &[
    (
        "seed003_open",
        include_str!("../../suites/seed003/seed003_open.toml"),
    ),
    (
        "seed003_semi_open",
        include_str!("../../suites/seed003/seed003_semi_open.toml"),
    ),
    (
        "seed003_closed",
        include_str!("../../suites/seed003/seed003_closed.toml"),
    ),
    (
        "seed003_stairs_ahead",
        include_str!("../../suites/seed003/seed003_stairs_ahead.toml"),
    ),
];

/// The faults suite: seed 000's wide open door under each injected fault.
const FAULTS: Files = &[
    (
        "faults_lidar_dropout",
        include_str!("../../suites/faults/faults_lidar_dropout.toml"),
    ),
    (
        "faults_localisation_jump",
        include_str!("../../suites/faults/faults_localisation_jump.toml"),
    ),
    (
        "faults_wheel_slip",
        include_str!("../../suites/faults/faults_wheel_slip.toml"),
    ),
    (
        "faults_person_in_doorway",
        include_str!("../../suites/faults/faults_person_in_doorway.toml"),
    ),
];

/// Seed 001 §4's 150 traversals of 0.86–0.90 m doors by a Nomad 200-like base with the
/// uncalibrated 6 mm camera: long and short range, window light, persons walking through
/// the view, and a frame side occluded on either side (40 + 35 + 25 + 30 + 10 + 10 trials,
/// each file's own count).
const SEED001: Files = &[
    (
        "seed001_long_range",
        include_str!("../../suites/seed001/seed001_long_range.toml"),
    ),
    (
        "seed001_short_range",
        include_str!("../../suites/seed001/seed001_short_range.toml"),
    ),
    (
        "seed001_window_light",
        include_str!("../../suites/seed001/seed001_window_light.toml"),
    ),
    (
        "seed001_persons",
        include_str!("../../suites/seed001/seed001_persons.toml"),
    ),
    (
        "seed001_occluded_left",
        include_str!("../../suites/seed001/seed001_occluded_left.toml"),
    ),
    (
        "seed001_occluded_right",
        include_str!("../../suites/seed001/seed001_occluded_right.toml"),
    ),
];

/// Seed 001 §4's integrated door traversal: the VDT fused with the sonar ring's door
/// traverser, a person standing in the doorway for a while (30 trials).
const SEED001_INTEGRATED: Files = &[(
    "seed001_integrated",
    include_str!("../../suites/seed001_integrated/seed001_integrated.toml"),
)];

/// Trials per scenario of the `faults` suite.
pub const FAULTS_TRIALS: u64 = 100;

/// Trials per scenario of the `regression` suite: enough for the one-sided Fisher test
/// to see a drop of about 20 points, small enough for CI (`scenarios/baselines/`).
pub const REGRESSION_TRIALS: u64 = 60;

/// The `regression` suite's reduced seed 001 (beside the smoke scenarios): the long-range
/// VDT traversal, rendered camera and all.
const REGRESSION_SEED001: Files = &[(
    "seed001_long_range",
    include_str!("../../suites/seed001/seed001_long_range.toml"),
)];

/// The built-in suites, embedded in the binary: (suite, lists of scenario files, trial
/// override). `regression` is the smoke scenarios and seed 001's long range with more
/// trials, compared against the committed baseline `scenarios/baselines/regression.json`
/// by CI; `faults` runs each injected fault;
/// `seed001` is seed 001 §4's experiment (`doorsim eval seed001`); `seed002` seed 002
/// §5's door opening; `seed003` seed 003's recogniser in the loop (`doorsim eval
/// seed003`).
const BUILTIN: &[(&str, &[Files], Option<u64>)] = &[
    ("smoke", &[SMOKE], None),
    (
        "regression",
        &[SMOKE, REGRESSION_SEED001],
        Some(REGRESSION_TRIALS),
    ),
    ("faults", &[FAULTS], Some(FAULTS_TRIALS)),
    ("seed001", &[SEED001], None),
    ("seed001_integrated", &[SEED001_INTEGRATED], None),
    ("seed002", &[SEED002], None),
    ("seed003", &[SEED003], None),
];

/// Every (file stem, text) of a built-in suite's lists, in order.
fn files_of(
    lists: &'static [Files],
) -> impl Iterator<Item = &'static (&'static str, &'static str)> {
    lists.iter().flat_map(|files| files.iter())
}

/// Names of the built-in suites.
pub fn builtin_suites() -> impl Iterator<Item = (&'static str, usize)> {
    BUILTIN
        .iter()
        .map(|(name, lists, _)| (*name, files_of(lists).count()))
}

/// The built-in suites with their scenarios' names and the trial count each runs with
/// (`None`: the file's own).
pub fn builtin_suite_contents()
-> impl Iterator<Item = (&'static str, Vec<&'static str>, Option<u64>)> {
    BUILTIN.iter().map(|(name, lists, trials)| {
        (
            *name,
            files_of(lists).map(|(stem, _)| *stem).collect(),
            *trials,
        )
    })
}

/// A suite file: `[suite] name = "…", scenarios = ["a.toml", …]` (paths relative to it).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SuiteFile {
    suite: SuiteTable,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SuiteTable {
    #[allow(dead_code)]
    name: Option<String>,
    #[serde(default)]
    #[allow(dead_code)]
    description: String,
    scenarios: Vec<String>,
    /// The success rate below which a scenario of the suite without its own fails in JUnit.
    min_success_rate: Option<f64>,
}

fn load_builtin(name: &str, presets: &Presets) -> Option<Result<Vec<Scenario>, InputError>> {
    let (suite, lists, trials) = BUILTIN.iter().find(|(n, _, _)| *n == name)?;
    Some(
        files_of(lists)
            .map(|(stem, text)| {
                let mut scenario = Scenario::from_text(
                    &format!("builtin:{suite}/{stem}.toml"),
                    stem,
                    text,
                    presets,
                )?;
                if let Some(t) = trials {
                    scenario.trials = *t;
                }
                Ok(scenario)
            })
            .collect(),
    )
}

fn read_text(path: &Path) -> Result<String, InputError> {
    let bytes = std::fs::read(path).map_err(|e| InputError::io(path, &e))?;
    decode_utf8(&path.display().to_string(), bytes)
}

fn load_file(
    path: &Path,
    presets: &Presets,
    out: &mut Vec<Scenario>,
    depth: usize,
) -> Result<(), InputError> {
    let origin = path.display().to_string();
    let text = read_text(path)?;
    let is_suite = text
        .parse::<toml::Table>()
        .is_ok_and(|t| t.contains_key("suite"));
    if is_suite {
        if depth > 8 {
            return Err(InputError::new(
                origin,
                "suite files nest more than 8 deep (a cycle?)",
            ));
        }
        let suite: SuiteFile = parse_toml(&origin, &text)?;
        if suite.suite.scenarios.is_empty() {
            return Err(InputError::field(
                &origin,
                "suite.scenarios",
                "a suite needs at least one scenario",
            ));
        }
        if let Some(r) = suite
            .suite
            .min_success_rate
            .filter(|r| !(0.0..=1.0).contains(r))
        {
            return Err(InputError::field(
                &origin,
                "suite.min_success_rate",
                format!("must be a rate in [0, 1], got {r}"),
            ));
        }
        let base = path.parent().unwrap_or(Path::new("."));
        let first = out.len();
        for (i, entry) in suite.suite.scenarios.iter().enumerate() {
            let entry_path = base.join(entry);
            if !entry_path.exists() {
                return Err(InputError::field(
                    &origin,
                    &format!("suite.scenarios[{i}]"),
                    format!(
                        "no such file: {} (paths are relative to the suite file)",
                        entry_path.display()
                    ),
                ));
            }
            load_path(&entry_path, presets, out, depth + 1)?;
        }
        for s in &mut out[first..] {
            s.min_success_rate = s.min_success_rate.or(suite.suite.min_success_rate);
        }
        return Ok(());
    }
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    out.push(Scenario::from_text(&origin, &stem, &text, presets)?);
    Ok(())
}

fn load_path(
    path: &Path,
    presets: &Presets,
    out: &mut Vec<Scenario>,
    depth: usize,
) -> Result<(), InputError> {
    if path.is_dir() {
        let entries = std::fs::read_dir(path).map_err(|e| InputError::io(path, &e))?;
        let mut files: Vec<PathBuf> = entries
            .filter_map(Result::ok)
            .map(|e| e.path())
            .filter(|p| p.is_file() && p.extension().is_some_and(|x| x == "toml"))
            .collect();
        files.sort();
        if files.is_empty() {
            return Err(InputError::new(
                path.display().to_string(),
                "folder holds no scenario files (*.toml)",
            ));
        }
        for file in files {
            load_file(&file, presets, out, depth)?;
        }
        Ok(())
    } else {
        load_file(path, presets, out, depth)
    }
}

/// Loads scenarios from paths or built-in suite names; no inputs means the `smoke` suite.
/// Scenario names must be unique across all inputs.
pub fn load_inputs(inputs: &[String], presets: &Presets) -> Result<Vec<Scenario>, InputError> {
    let mut scenarios = Vec::new();
    if inputs.is_empty() {
        scenarios = load_builtin("smoke", presets).unwrap_or_else(|| Ok(Vec::new()))?;
    }
    for input in inputs {
        let path = Path::new(input);
        if path.exists() {
            load_path(path, presets, &mut scenarios, 0)?;
        } else if let Some(builtin) = load_builtin(input, presets) {
            scenarios.extend(builtin?);
        } else {
            let known: Vec<_> = builtin_suites().map(|(n, _)| n).collect();
            return Err(InputError::new(
                input.clone(),
                format!(
                    "no such file or directory, nor a built-in suite (built-in: {})",
                    known.join(", ")
                ),
            ));
        }
    }
    for (i, s) in scenarios.iter().enumerate() {
        if let Some(first) = scenarios[..i].iter().find(|o| o.name == s.name) {
            return Err(InputError::field(
                &s.origin,
                "name",
                format!(
                    "scenario name '{}' is already used by {}",
                    s.name, first.origin
                ),
            ));
        }
    }
    Ok(scenarios)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_seed001_suite_holds_seed_001s_150_trials_of_both_pipelines() {
        let presets = Presets::builtin().unwrap();
        let scenarios = load_inputs(&["seed001".to_string()], &presets).unwrap();
        assert_eq!(scenarios.len(), 6);
        assert_eq!(scenarios.iter().map(|s| s.trials).sum::<u64>(), 150);
        let mut seeds: Vec<u64> = scenarios.iter().map(|s| s.seed).collect();
        seeds.sort_unstable();
        seeds.dedup();
        assert_eq!(seeds.len(), 6, "each file has its own seed");
        for s in &scenarios {
            let names: Vec<&str> = s.pipelines.iter().map(|p| p.name()).collect();
            assert_eq!(names, ["vdt", "dead-reckoning"], "{}", s.name);
        }
    }

    #[test]
    fn every_builtin_suite_loads() {
        let presets = Presets::builtin().unwrap();
        for (name, files) in builtin_suites() {
            let scenarios = load_inputs(&[name.to_string()], &presets).unwrap();
            assert_eq!(scenarios.len(), files, "{name}");
        }
    }
}

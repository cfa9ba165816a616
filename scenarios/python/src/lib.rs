//! The native module of the `doorsim` Python package (`doorsim._doorsim`): load and
//! validate scenarios, run a batch as `doorsim run` does, and step one trial with the base
//! twist chosen in Python — the Gymnasium environment `doorsim/DoorTraversal-v0`
//! (`python/doorsim/env.py`) is built on [`Episode`].
//!
//! Frames and units are doorsim's: REP-103 axes, metres, radians, seconds; poses are
//! `[x, y, theta]`.

use doorsim_batch::batch::{RunConfig, run_batch as batch_run};
use doorsim_msgs::{Commands, Observations, Pose2, Twist2};
use doorsim_runner::Trial;
use doorsim_scenario::presets::Presets;
use doorsim_scenario::suite::load_inputs;
use doorsim_scenario::{Pipeline, Scenario};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use std::borrow::Cow;
use std::path::PathBuf;

fn bad_input(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}

fn presets() -> PyResult<Presets> {
    Presets::builtin().map_err(bad_input)
}

fn one_scenario(path: &str) -> PyResult<Scenario> {
    let mut scenarios = load_inputs(&[path.to_string()], &presets()?).map_err(bad_input)?;
    match scenarios.len() {
        1 => Ok(scenarios.remove(0)),
        n => Err(PyValueError::new_err(format!(
            "{path}: holds {n} scenarios; an episode needs one file"
        ))),
    }
}

/// Loads and validates scenario files, folders or suites as `doorsim validate` does:
/// `[(name, trials, [pipeline, ...]), ...]`; bad input raises `ValueError` naming the
/// place (file:line:column or field).
#[pyfunction]
fn validate(inputs: Vec<String>) -> PyResult<Vec<(String, u64, Vec<String>)>> {
    let scenarios = load_inputs(&inputs, &presets()?).map_err(bad_input)?;
    Ok(scenarios
        .iter()
        .map(|s| {
            let pipelines = s.pipelines.iter().map(|p| p.name().to_string()).collect();
            (s.name.clone(), s.trials, pipelines)
        })
        .collect())
}

/// Runs a batch exactly as `doorsim run INPUTS --out OUT [...]` does (the same
/// `results.jsonl`, `summary.json`, `plan.json`), and returns `summary.json`'s text.
#[pyfunction]
#[pyo3(signature = (inputs, out, trials=None, pipelines=None, jobs=None, seed=None))]
fn run_batch(
    inputs: Vec<String>,
    out: PathBuf,
    trials: Option<u64>,
    pipelines: Option<Vec<String>>,
    jobs: Option<usize>,
    seed: Option<u64>,
) -> PyResult<String> {
    let mut scenarios = load_inputs(&inputs, &presets()?).map_err(bad_input)?;
    let pipelines = pipelines
        .map(|names| {
            names
                .iter()
                .map(|n| Pipeline::parse(n).map_err(|m| bad_input(format!("pipelines: {m}"))))
                .collect::<PyResult<Vec<_>>>()
        })
        .transpose()?;
    let jobs = match jobs {
        Some(0) => return Err(bad_input("jobs: must be at least 1")),
        Some(j) => j,
        None => std::thread::available_parallelism().map_or(1, |n| n.get()),
    };
    let config = RunConfig {
        trials,
        seed,
        pipelines,
        ..RunConfig::new(jobs, out.clone())
    };
    doorsim_batch::batch::apply_overrides(&mut scenarios, &config).map_err(bad_input)?;
    batch_run(&scenarios, &config).map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    let summary = out.join("summary.json");
    std::fs::read_to_string(&summary)
        .map_err(|e| PyRuntimeError::new_err(format!("{}: {e}", summary.display())))
}

/// What the controller sees at a control tick: `(stamp_s, scan ranges (metres, the
/// latest scan; `inf`: no return), odom_from_base, believed map_from_base, true
/// map_from_base, goal in the map, the door's [hinge x, hinge y, lock x, lock y] in the
/// map as the door database has it, the grey image of a camera frame that arrived this
/// tick (row-major, [`Episode::image_size`]))`.
type Seen = (
    f64,
    Vec<f32>,
    [f64; 3],
    [f64; 3],
    [f64; 3],
    [f64; 2],
    [f64; 4],
    Option<Cow<'static, [u8]>>,
);

/// How a step ended: `(seen, over, outcome, reason)`; `outcome` is `"success"` or
/// `"failure"` once over, `reason` the failure's as in `results.jsonl` (`timeout`,
/// `collision:frame`, …).
type Stepped = (Seen, bool, Option<String>, Option<String>);

fn pose(p: Pose2) -> [f64; 3] {
    [p.x, p.y, p.theta]
}

/// One trial of one scenario, stepped from Python: trial `k` is the world, start, sensor
/// noise and faults of `doorsim run`'s trial `k` (the sensing of the `sensors` pipeline),
/// driven by the base twists given to [`Episode::step`] instead of that pipeline's stack.
#[pyclass(unsendable)]
struct Episode {
    scenario: &'static Scenario,
    pipeline: Pipeline,
    trial: Option<Trial<'static>>,
    /// The latest scan's ranges, metres.
    scan: Vec<f32>,
}

#[pymethods]
impl Episode {
    /// An episode of the scenario file `path`, sensing as the pipeline `sensors` does
    /// (default `laser`: the LiDAR at its native rate).
    #[new]
    #[pyo3(signature = (path, sensors="laser"))]
    fn new(path: &str, sensors: &str) -> PyResult<Self> {
        let scenario = one_scenario(path)?;
        let pipeline = Pipeline::parse(sensors).map_err(|m| bad_input(format!("sensors: {m}")))?;
        scenario
            .check_sensors(pipeline)
            .map_err(|m| bad_input(format!("{path}: {m}")))?;
        // A trial borrows its scenario for its whole life; an episode keeps one scenario
        // for all its trials, so it is kept for the life of the process.
        let scenario: &'static Scenario = Box::leak(Box::new(scenario));
        Ok(Self {
            scenario,
            pipeline,
            trial: None,
            scan: Vec::new(),
        })
    }

    /// The scenario's name.
    #[getter]
    fn name(&self) -> String {
        self.scenario.name.clone()
    }

    /// The scenario's trial count.
    #[getter]
    fn trials(&self) -> u64 {
        self.scenario.trials
    }

    /// Beams per scan.
    #[getter]
    fn beams(&self) -> usize {
        self.scenario.lidar.beam_count()
    }

    /// `(width, height)` of the grey images, pixels, when the episode's sensing reads the
    /// camera; `None` otherwise.
    #[getter]
    fn image_size(&self) -> Option<(u32, u32)> {
        let reads = self.pipeline.needs().camera.is_some();
        let camera = self.scenario.camera.as_ref().filter(|_| reads)?;
        Some((camera.intrinsics.width, camera.intrinsics.height))
    }

    /// The LiDAR's largest range, metres.
    #[getter]
    fn range_max_m(&self) -> f64 {
        self.scenario.lidar.range_max_m
    }

    /// The control period, seconds.
    #[getter]
    fn control_period_s(&self) -> f64 {
        self.scenario.control_period_s
    }

    /// The trial's time limit, seconds.
    #[getter]
    fn time_limit_s(&self) -> f64 {
        self.scenario.time_limit_s
    }

    /// Starts trial `trial` and returns what the controller sees at its first tick.
    fn reset(&mut self, trial: u64) -> PyResult<Seen> {
        let mut t = Trial::new(self.scenario, self.pipeline, trial).map_err(bad_input)?;
        self.scan = vec![f32::INFINITY; self.beams()];
        let first = t
            .next_observations()
            .ok_or_else(|| PyRuntimeError::new_err("the trial ended before its first tick"))?;
        let seen = seen(&mut self.scan, first);
        self.trial = Some(t);
        Ok(seen)
    }

    /// Drives the base at `v_mps` (m/s forward) and `omega_radps` (rad/s, counter-
    /// clockwise) until the next control tick.
    fn step(&mut self, v_mps: f64, omega_radps: f64) -> PyResult<Stepped> {
        let Self { trial, scan, .. } = self;
        let trial = trial
            .as_mut()
            .ok_or_else(|| PyRuntimeError::new_err("step() before reset()"))?;
        let commands = Commands {
            base: Twist2 { v_mps, omega_radps },
            head: None,
            arm: None,
        };
        trial.answer(&commands);
        // Once over, what the controller saw at the last tick stands.
        let over = trial.next_observations().is_none();
        let observed = if over {
            trial.last_answered()
        } else {
            trial.next_observations()
        };
        let seen = seen(
            scan,
            observed.ok_or_else(|| PyRuntimeError::new_err("no tick was ever seen"))?,
        );
        let (outcome, reason) = if over {
            let result = trial.result();
            let outcome = format!("{:?}", result.outcome).to_lowercase();
            (Some(outcome), result.reason.map(|r| r.to_string()))
        } else {
            (None, None)
        };
        Ok((seen, over, outcome, reason))
    }

    /// The trial's result so far as `results.jsonl` has it (JSON text).
    fn result_json(&self) -> PyResult<String> {
        let trial = self
            .trial
            .as_ref()
            .ok_or_else(|| PyRuntimeError::new_err("result_json() before reset()"))?;
        serde_json::to_string(&trial.result()).map_err(|e| PyRuntimeError::new_err(e.to_string()))
    }
}

/// What the controller sees in `o`, `scan` (the latest ranges) updated by its scan.
fn seen(scan: &mut Vec<f32>, o: &Observations) -> Seen {
    if let Some(new) = &o.scan {
        scan.clone_from(&new.ranges);
    }
    let truth = o
        .truth
        .as_ref()
        .map_or(Pose2::IDENTITY, |t| t.map_from_base);
    (
        o.stamp_s,
        scan.clone(),
        pose(o.odom_from_base),
        pose(o.believed_map_from_base()),
        pose(truth),
        [o.goal_in_map.x, o.goal_in_map.y],
        [o.door.hinge.x, o.door.hinge.y, o.door.lock.x, o.door.lock.y],
        // As `bytes`, not a list of 300 000 ints.
        o.camera
            .as_ref()
            .and_then(|f| f.grey.as_ref())
            .map(|g| Cow::Owned(g.grey.clone())),
    )
}

/// The native module.
#[pymodule]
fn _doorsim(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(validate, m)?)?;
    m.add_function(wrap_pyfunction!(run_batch, m)?)?;
    m.add_class::<Episode>()?;
    Ok(())
}

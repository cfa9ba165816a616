//! The native module of the `doorsim` Python package (`doorsim._doorsim`): load and
//! validate scenarios, run a batch as `doorsim run` does, and step one trial with the base
//! twist chosen in Python — the Gymnasium environment `doorsim/DoorTraversal-v0`
//! (`python/doorsim/env.py`) is built on [`Episode`].
//!
//! Frames and units are doorsim's: REP-103 axes, metres, radians, seconds; poses are
//! `[x, y, theta]`.

use doorsim_batch::batch::{RunConfig, run_batch as batch_run};
use doorsim_msgs::{ARM_JOINTS, ArmCommand, Commands, HeadCommand, Observations, Pose2, Twist2};
use doorsim_runner::Trial;
use doorsim_scenario::presets::Presets;
use doorsim_scenario::scenario::CameraConfig;
use doorsim_scenario::suite::load_inputs;
use doorsim_scenario::{Pipeline, Scenario};
use doorsim_stack::CameraNeeds;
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

/// What the controller sees at a control tick, a dict in Python. Frames: `odom` is
/// `odom_from_base`, the poses and points are in the map; metres, radians, seconds.
#[derive(IntoPyObject)]
struct Seen {
    /// Time of the tick, seconds.
    stamp_s: f64,
    /// The latest scan's ranges, metres (`inf`: no return).
    scan: Vec<f32>,
    /// `odom_from_base` `[x, y, theta]` (wheel odometry).
    odom: [f64; 3],
    /// `map_from_base` as the robot believes it.
    believed_pose: [f64; 3],
    /// The true `map_from_base`.
    true_pose: [f64; 3],
    /// The goal in the map.
    goal: [f64; 2],
    /// The door database's `[hinge x, hinge y, lock x, lock y]` in the map.
    door: [f64; 4],
    /// The grey image of a camera frame that arrived this tick (row-major,
    /// [`Episode::image_size`]), as `bytes`, not a list of 300 000 ints.
    grey: Option<Cow<'static, [u8]>>,
    /// The depth image of a camera frame that arrived this tick: row-major `f32` metres
    /// along the optical axis (0: no return), little-endian `bytes`.
    depth: Option<Cow<'static, [u8]>>,
    /// The head's measured `[pan, tilt]`, radians, when the episode reads the camera.
    head: Option<[f64; 2]>,
    /// The arm's measured joints, radians, when the robot has an arm.
    arm: Option<Vec<f64>>,
    /// The arm's contact force, newtons, when the robot has an arm.
    arm_force_n: Option<f64>,
}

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

    /// `(width, height)` of the camera's images, pixels, when the episode's sensing reads
    /// the camera; `None` otherwise.
    #[getter]
    fn image_size(&self) -> Option<(u32, u32)> {
        let camera = self.camera()?;
        Some((camera.intrinsics.width, camera.intrinsics.height))
    }

    /// Whether the episode's sensing reads grey images.
    #[getter]
    fn grey(&self) -> bool {
        self.camera_needs().is_some_and(|c| c.grey)
    }

    /// Whether the episode's sensing reads depth images.
    #[getter]
    fn depth(&self) -> bool {
        self.camera_needs().is_some_and(|c| c.depth)
    }

    /// The head's `[[pan lo, pan hi], [tilt lo, tilt hi]]` joint limits, radians, when the
    /// episode reads the camera (its pan-tilt head then takes targets); `None` otherwise.
    #[getter]
    fn head_limits_rad(&self) -> Option<[[f64; 2]; 2]> {
        let head = &self.camera()?.head;
        Some([head.pan_limits_rad, head.tilt_limits_rad])
    }

    /// The arm's joint limits `[lo, hi]` (waist, shoulder, elbow), radians, when the robot
    /// has an arm; `None` otherwise.
    #[getter]
    fn arm_limits_rad(&self) -> Option<Vec<[f64; 2]>> {
        Some(self.scenario.arm.as_ref()?.limits_rad.to_vec())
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
    /// clockwise) until the next control tick; `head` is a `(pan, tilt)` target (radians,
    /// the head clamps it to its limits and moves at its own speed), `arm` joint targets
    /// (radians, waist, shoulder, elbow; the arm moves each at its own speed limit).
    /// `None` leaves the head or arm as it is going.
    #[pyo3(signature = (v_mps, omega_radps, head=None, arm=None))]
    fn step(
        &mut self,
        v_mps: f64,
        omega_radps: f64,
        head: Option<(f64, f64)>,
        arm: Option<Vec<f64>>,
    ) -> PyResult<Stepped> {
        let commands = self.commands(Twist2 { v_mps, omega_radps }, head, arm)?;
        let Self { trial, scan, .. } = self;
        let trial = trial
            .as_mut()
            .ok_or_else(|| PyRuntimeError::new_err("step() before reset()"))?;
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

impl Episode {
    /// The scenario's camera, when the episode's sensing reads it.
    fn camera(&self) -> Option<&CameraConfig> {
        self.camera_needs()?;
        self.scenario.camera.as_ref()
    }

    /// What the episode's sensing wants of the camera.
    fn camera_needs(&self) -> Option<CameraNeeds> {
        self.pipeline.needs().camera
    }

    /// The commands of one step, the head and arm targets checked against what the robot
    /// has.
    fn commands(
        &self,
        base: Twist2,
        head: Option<(f64, f64)>,
        arm: Option<Vec<f64>>,
    ) -> PyResult<Commands> {
        let head = match (head, self.camera()) {
            (None, _) => None,
            (Some(_), None) => {
                return Err(bad_input(
                    "head: this episode has no pan-tilt head (its sensing reads no camera)",
                ));
            }
            (Some((pan_rad, tilt_rad)), Some(_)) => Some(HeadCommand {
                pan_rad,
                tilt_rad,
                max_rate_radps: None,
            }),
        };
        let arm = match (arm, self.scenario.arm.as_ref()) {
            (None, _) => None,
            (Some(_), None) => return Err(bad_input("arm: the robot has no arm")),
            (Some(targets), Some(spec)) if targets.len() == ARM_JOINTS => {
                Some(ArmCommand::Joints {
                    targets,
                    max_rate: spec.max_speed_radps.iter().copied().fold(0.0, f64::max),
                })
            }
            (Some(targets), Some(_)) => {
                return Err(bad_input(format!(
                    "arm: {} joint targets given, the arm has {ARM_JOINTS}",
                    targets.len()
                )));
            }
        };
        Ok(Commands { base, head, arm })
    }
}

/// `f32` values as their little-endian bytes (numpy's `frombuffer(..., "<f4")`).
fn f32_bytes(values: &[f32]) -> Cow<'static, [u8]> {
    Cow::Owned(values.iter().flat_map(|v| v.to_le_bytes()).collect())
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
    let frame = o.camera.as_ref();
    Seen {
        stamp_s: o.stamp_s,
        scan: scan.clone(),
        odom: pose(o.odom_from_base),
        believed_pose: pose(o.believed_map_from_base()),
        true_pose: pose(truth),
        goal: [o.goal_in_map.x, o.goal_in_map.y],
        door: [o.door.hinge.x, o.door.hinge.y, o.door.lock.x, o.door.lock.y],
        grey: frame
            .and_then(|f| f.grey.as_ref())
            .map(|g| Cow::Owned(g.grey.clone())),
        depth: frame
            .and_then(|f| f.depth.as_ref())
            .map(|d| f32_bytes(&d.depth_m)),
        head: o.head.map(|h| [h.pan_rad, h.tilt_rad]),
        arm: o.arm.as_ref().map(|a| a.joints.clone()),
        arm_force_n: o.arm.as_ref().map(|a| a.force_n),
    }
}

/// The native module.
#[pymodule]
fn _doorsim(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(validate, m)?)?;
    m.add_function(wrap_pyfunction!(run_batch, m)?)?;
    m.add_class::<Episode>()?;
    Ok(())
}

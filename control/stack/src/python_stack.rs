//! A robot stack written in Python (`--pipeline python:MODULE:CLASS`), hosted in a child
//! process: each control tick's observations go to it as one JSON line, its base twist
//! comes back as one. No libpython is linked; any `python3` with the module on its path
//! serves (`DOORSIM_PYTHON` names another interpreter, e.g. a virtual environment's).
//!
//! The controller sees what the Gymnasium environment `doorsim/DoorTraversal-v0` shows
//! (`python_shim.py` documents the dict) and its twist is clipped as that environment's
//! action space clips it, so a controller scored with `doorsim run` and the same one
//! stepped through the environment drive the same trials.

use crate::pipeline::{Rate, SensorNeeds};
use crate::stack::{RobotStack, StackStatus};
use doorsim_control::{StageFailure, StageName, StageStatus};
use doorsim_msgs::draw::Canvas;
use doorsim_msgs::{Commands, Observations, Twist2};
use std::collections::BTreeSet;
use std::fmt::Write as _;
use std::io::{BufRead, BufReader, Write};
use std::process::{Child, ChildStdin, ChildStdout, Command, Stdio};
use std::sync::{Mutex, OnceLock, PoisonError};

/// The host script, run as `python3 -c SHIM MODULE CLASS`.
const SHIM: &str = include_str!("python_shim.py");

/// The forward speed a Python controller may ask for, m/s (the Gymnasium environment's
/// default action bound).
pub const PYTHON_MAX_SPEED_MPS: f64 = 0.5;

/// The yaw rate a Python controller may ask for, rad/s (the environment's default bound).
pub const PYTHON_MAX_YAW_RATE_RADPS: f64 = 1.5;

/// A Python controller class, `python:MODULE:CLASS` on the command line: a handle that is
/// `Copy` like every pipeline (its name is interned for the life of the process).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct PythonController {
    /// `python:MODULE:CLASS`.
    name: &'static str,
}

impl PythonController {
    /// The prefix of a Python pipeline's name.
    pub const PREFIX: &'static str = "python:";

    /// Parses `python:MODULE:CLASS` (MODULE dotted, both Python identifiers); `None` when
    /// `name` does not start with `python:`.
    pub fn parse(name: &str) -> Option<Result<Self, String>> {
        let rest = name.strip_prefix(Self::PREFIX)?;
        let valid = rest
            .split_once(':')
            .is_some_and(|(module, class)| module.split('.').all(identifier) && identifier(class));
        Some(if valid {
            Ok(Self { name: intern(name) })
        } else {
            Err(format!(
                "'{name}': a Python controller is named python:MODULE:CLASS \
                 (e.g. python:door_pursuit:DoorPursuit)"
            ))
        })
    }

    /// `python:MODULE:CLASS`.
    pub fn name(self) -> &'static str {
        self.name
    }

    /// `MODULE` and `CLASS`.
    fn parts(self) -> (&'static str, &'static str) {
        let rest = &self.name[Self::PREFIX.len()..];
        rest.split_once(':').unwrap_or((rest, ""))
    }

    /// The sensors a Python controller reads: the LiDAR at its own rate (and odometry,
    /// the believed pose and the door database, which every tick carries).
    pub fn needs(self) -> SensorNeeds {
        SensorNeeds {
            lidar: Some(Rate::Native),
            camera: None,
            sonar: None,
        }
    }

    /// Imports the module and builds the controller once, in a process of its own, so
    /// that a missing module or a failing constructor is bad input before any trial
    /// runs. The error names the controller; Python's traceback is on stderr.
    pub fn check(self) -> Result<(), String> {
        let (module, class) = self.parts();
        let output = interpreter()
            .args(["-c", SHIM, "--check", module, class])
            .stdin(Stdio::null())
            .stderr(Stdio::inherit())
            .output()
            .map_err(|e| format!("{}: cannot start {}: {e}", self.name, python()))?;
        if output.status.success() && output.stdout == b"ready\n" {
            Ok(())
        } else {
            Err(format!(
                "{}: the controller could not be built ({}; Python's traceback is above)",
                self.name, output.status
            ))
        }
    }

    fn spawn(self) -> Result<Host, String> {
        let (module, class) = self.parts();
        let mut child = interpreter()
            .args(["-c", SHIM, module, class])
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .map_err(|e| format!("cannot start {}: {e}", python()))?;
        match (child.stdin.take(), child.stdout.take()) {
            (Some(stdin), Some(stdout)) => Ok(Host {
                child,
                stdin,
                stdout: BufReader::new(stdout),
            }),
            _ => Err("the child's pipes were not opened".into()),
        }
    }
}

fn identifier(s: &str) -> bool {
    let mut chars = s.chars();
    chars
        .next()
        .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
}

/// `name` as a `&'static str`, leaked once per distinct name for the process's life.
fn intern(name: &str) -> &'static str {
    static NAMES: OnceLock<Mutex<BTreeSet<&'static str>>> = OnceLock::new();
    let mut names = NAMES
        .get_or_init(Default::default)
        .lock()
        .unwrap_or_else(PoisonError::into_inner);
    if let Some(known) = names.get(name) {
        return known;
    }
    let leaked: &'static str = Box::leak(name.to_owned().into_boxed_str());
    names.insert(leaked);
    leaked
}

fn python() -> String {
    std::env::var("DOORSIM_PYTHON").unwrap_or_else(|_| "python3".into())
}

fn interpreter() -> Command {
    Command::new(python())
}

/// The child process and its pipes.
struct Host {
    child: Child,
    stdin: ChildStdin,
    stdout: BufReader<ChildStdout>,
}

impl Host {
    /// Sends one tick, reads the answer line.
    fn exchange(&mut self, line: &str) -> Result<String, String> {
        self.stdin
            .write_all(line.as_bytes())
            .and_then(|()| self.stdin.flush())
            .map_err(|e| format!("writing to the controller: {e}"))?;
        let mut answer = String::new();
        match self.stdout.read_line(&mut answer) {
            Ok(0) => Err("the controller exited (Python's traceback is above)".into()),
            Ok(_) => Ok(answer),
            Err(e) => Err(format!("reading from the controller: {e}")),
        }
    }
}

impl Drop for Host {
    fn drop(&mut self) {
        // Its work is over with the trial's: no answer is awaited.
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// A stack whose commands come from a Python controller in a child process.
pub struct PythonStack {
    controller: PythonController,
    host: Result<Host, String>,
    /// The latest scan's ranges, metres (empty before the first).
    scan: Vec<f32>,
    stage: StageName,
    status: StageStatus,
}

impl PythonStack {
    /// Starts `controller`'s process. A start that fails makes the first tick fail the
    /// trial as `controller_failed` (the CLI checks the controller before any trial).
    pub fn new(controller: PythonController) -> Self {
        Self {
            controller,
            host: controller.spawn(),
            scan: Vec::new(),
            stage: StageName::Detect,
            status: StageStatus::Running,
        }
    }

    fn ask(&mut self, observations: &Observations) -> Result<Twist2, String> {
        let host = self.host.as_mut().map_err(|e| e.clone())?;
        let answer = host.exchange(&tick_line(observations, &self.scan))?;
        let (twist, stage) = parse_answer(&answer)?;
        if let Some(stage) = stage {
            self.stage = stage;
        }
        Ok(twist)
    }
}

impl RobotStack for PythonStack {
    fn name(&self) -> &'static str {
        self.controller.name()
    }

    fn sensors(&self) -> SensorNeeds {
        self.controller.needs()
    }

    fn tick(&mut self, observations: &Observations) -> Commands {
        if self.status != StageStatus::Running {
            return Commands::default();
        }
        if let Some(scan) = &observations.scan {
            self.scan.clone_from(&scan.ranges);
        }
        match self.ask(observations) {
            Ok(base) => {
                let done = self.stage == StageName::Done;
                self.status = StageStatus::of(None, done);
                Commands {
                    base,
                    head: None,
                    arm: None,
                }
            }
            Err(message) => {
                // The one place a controller's failure is reported: the trial records
                // `controller_failed:STAGE`, the message says why.
                eprintln!("error: {}: {message}", self.controller.name());
                self.status = StageStatus::Failed(StageFailure::ControllerFailed(self.stage));
                Commands::default()
            }
        }
    }

    fn status(&self) -> StackStatus {
        StackStatus {
            stage: self.stage,
            status: self.status,
            estimate: None,
            retries: 0,
        }
    }

    fn draw(&self, _canvas: &mut dyn Canvas) {}
}

/// One tick as the JSON line the shim reads. Floats are written as Rust's `Debug` writes
/// them (shortest round trip, `-0.0` kept), non-finite ones as Python's `json` reads
/// them, so the controller gets every value bit for bit.
fn tick_line(o: &Observations, scan: &[f32]) -> String {
    let believed = o.believed_map_from_base();
    let door = [o.door.hinge.x, o.door.hinge.y, o.door.lock.x, o.door.lock.y];
    let mut line = String::with_capacity(16 * scan.len() + 256);
    line.push_str("{\"stamp_s\":");
    number(&mut line, o.stamp_s);
    line.push_str(",\"scan\":");
    list(&mut line, scan, |line, &r| {
        if r.is_finite() {
            let _ = write!(line, "{r:?}");
        } else {
            number(line, f64::from(r));
        }
    });
    let (odom, pose) = (o.odom_from_base, believed);
    let fields: [(&str, &[f64]); 4] = [
        ("odom", &[odom.x, odom.y, odom.theta]),
        ("believed_pose", &[pose.x, pose.y, pose.theta]),
        ("goal", &[o.goal_in_map.x, o.goal_in_map.y]),
        ("door", &door),
    ];
    for (key, values) in fields {
        let _ = write!(line, ",\"{key}\":");
        list(&mut line, values, |line, &v| number(line, v));
    }
    line.push_str("}\n");
    line
}

/// Writes `[v, ...]`, each value as `write` writes it.
fn list<T>(line: &mut String, values: &[T], write: impl Fn(&mut String, &T)) {
    line.push('[');
    for (i, v) in values.iter().enumerate() {
        if i > 0 {
            line.push(',');
        }
        write(line, v);
    }
    line.push(']');
}

fn number(line: &mut String, v: f64) {
    let _ = match v {
        v if v.is_nan() => write!(line, "NaN"),
        f64::INFINITY => write!(line, "Infinity"),
        f64::NEG_INFINITY => write!(line, "-Infinity"),
        v => write!(line, "{v:?}"),
    };
}

/// `[v_mps, omega_radps]` or `[v_mps, omega_radps, "stage"]`, the twist clipped to the
/// Python action bounds.
fn parse_answer(answer: &str) -> Result<(Twist2, Option<StageName>), String> {
    let bad = |why: &str| format!("the controller answered {:?}: {why}", answer.trim_end());
    let values: Vec<serde_json::Value> =
        serde_json::from_str(answer).map_err(|e| bad(&e.to_string()))?;
    let number = |i: usize| {
        values
            .get(i)
            .and_then(serde_json::Value::as_f64)
            .ok_or_else(|| bad("expected [v_mps, omega_radps] or [v_mps, omega_radps, stage]"))
    };
    let (v, omega) = (number(0)?, number(1)?);
    if values.len() > 3 {
        return Err(bad("more than three values"));
    }
    let stage = values
        .get(2)
        .map(|s| serde_json::from_value::<StageName>(s.clone()))
        .transpose()
        .map_err(|e| bad(&format!("stage: {e}")))?;
    let twist = Twist2 {
        v_mps: v.clamp(-PYTHON_MAX_SPEED_MPS, PYTHON_MAX_SPEED_MPS),
        omega_radps: omega.clamp(-PYTHON_MAX_YAW_RATE_RADPS, PYTHON_MAX_YAW_RATE_RADPS),
    };
    Ok((twist, stage))
}

#[cfg(test)]
mod tests;

//! `doorsim run --pipeline python:MODULE:CLASS`: a controller written in Python (this
//! machine's `python3`, no packages) scored on the CLI's trials.

use super::*;

/// A controller that drives straight at the door's centre from the believed pose and
/// names its stage; `Broken` raises at its third tick.
const CONTROLLERS: &str = r#"
import math

class Straight:
    def __init__(self):
        self.ticks = 0

    def act(self, obs):
        self.ticks += 1
        assert isinstance(obs["scan"], list) and obs["stamp_s"] >= 0.0
        x, y, theta = obs["believed_pose"]
        gx, gy = obs["goal"]
        error = math.atan2(gy - y, gx - x) - theta
        error = (error + math.pi) % (2 * math.pi) - math.pi
        print("tick", self.ticks)  # the protocol is on stdout: this must not break it
        return [9.0 * max(0.0, math.cos(error)), 2.0 * error, "pass"]

class Broken(Straight):
    def act(self, obs):
        if self.ticks == 2:
            raise RuntimeError("broken on purpose")
        return super().act(obs)

class Unbuildable:
    def __init__(self):
        raise ValueError("no config")
"#;

fn run_python(dir: &Path, pipeline: &str, trials: &str) -> Output {
    std::fs::write(dir.join("ctl.py"), CONTROLLERS).unwrap();
    let out = dir.join("run");
    Command::new(env!("CARGO_BIN_EXE_doorsim"))
        .args(["run", &smoke("wide_door_open.toml"), "--pipeline", pipeline])
        .args([
            "--trials",
            trials,
            "--jobs",
            "2",
            "--out",
            out.to_str().unwrap(),
        ])
        .env("PYTHONPATH", dir)
        .output()
        .unwrap()
}

#[test]
fn a_python_controller_is_scored_like_any_pipeline_and_the_same_for_any_jobs() {
    let dir = tempfile::tempdir().unwrap();
    let run = run_python(dir.path(), "python:ctl:Straight", "2");
    assert!(run.status.success(), "{}", stderr(&run));
    let rows = results(&dir.path().join("run"));
    assert_eq!(rows.len(), 2);
    for r in &rows {
        assert_eq!(r["pipeline"], "python:ctl:Straight", "{r}");
        // Its answers moved the robot (it names its stage, clipped to 0.5 m/s).
        assert!(r["path_length_m"].as_f64().unwrap() > 0.5, "{r}");
        assert_eq!(r["stage"], "pass", "{r}");
    }
    let table = String::from_utf8_lossy(&run.stdout);
    assert!(table.contains("python:ctl:Straight"), "{table}");
}

#[test]
fn a_controller_that_raises_fails_its_trial_as_controller_failed_and_the_run_goes_on() {
    let dir = tempfile::tempdir().unwrap();
    let run = run_python(dir.path(), "python:ctl:Broken", "2");
    let err = stderr(&run);
    assert!(err.contains("broken on purpose"), "{err}");
    let rows = results(&dir.path().join("run"));
    assert_eq!(rows.len(), 2);
    for r in &rows {
        assert_eq!(r["reason"], "controller_failed:pass", "{r}");
    }
}

#[test]
fn a_controller_that_cannot_be_built_is_bad_input_before_any_trial() {
    let dir = tempfile::tempdir().unwrap();
    for (pipeline, says) in [
        ("python:ctl:Unbuildable", "no config"),
        ("python:no_such_module:X", "No module named"),
        ("python:ctl", "python:MODULE:CLASS"),
    ] {
        let run = run_python(dir.path(), pipeline, "1");
        assert_eq!(run.status.code(), Some(2), "{pipeline}: {}", stderr(&run));
        assert!(stderr(&run).contains(says), "{pipeline}: {}", stderr(&run));
        assert!(
            stderr(&run).contains(pipeline),
            "{pipeline}: {}",
            stderr(&run)
        );
        assert!(!dir.path().join("run/results.jsonl").exists(), "{pipeline}");
    }
}

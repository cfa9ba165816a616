//! Observation logs: written by `run --log-observations`, replayed by `doorsim replay`.

use super::*;

#[test]
fn replaying_a_logged_trial_gives_exactly_the_commands_the_live_trial_produced() {
    let tmp = tempfile::tempdir().unwrap();
    let (out, logs) = (tmp.path().join("out"), tmp.path().join("logs"));
    let run = doorsim(&[
        "run",
        &smoke("laser_partly_open.toml"),
        "--trials",
        "2",
        "--pipeline",
        "laser",
        "--jobs",
        "1",
        "--out",
        out.to_str().unwrap(),
        "--log-observations",
        logs.to_str().unwrap(),
    ]);
    assert!(run.status.success(), "{}", stderr(&run));
    let log = logs.join("laser_partly_open__laser__trial00001.obslog");
    let ticks = tmp.path().join("ticks.jsonl");
    let replay = doorsim(&[
        "replay",
        log.to_str().unwrap(),
        "--out",
        ticks.to_str().unwrap(),
    ]);
    assert!(replay.status.success(), "{}", stderr(&replay));
    let stdout = String::from_utf8_lossy(&replay.stdout);
    assert!(stdout.contains(": 0 differ from the log"), "{stdout}");
    let lines: Vec<serde_json::Value> = std::fs::read_to_string(&ticks)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert!(lines.len() > 50, "{} ticks", lines.len());
    assert!(lines.iter().all(|t| t["matches_log"] == true));
    // The replayed stack ends in the stage the live trial ended in.
    let live = &results(&out)[1];
    assert_eq!(lines.last().unwrap()["status"]["stage"], live["stage"]);
}

#[test]
fn a_different_stack_on_the_same_log_is_reported_as_differing() {
    let tmp = tempfile::tempdir().unwrap();
    let logs = tmp.path().join("logs");
    let run = doorsim(&[
        "run",
        &smoke("laser_partly_open.toml"),
        "--trials",
        "1",
        "--pipeline",
        "laser",
        "--out",
        tmp.path().join("out").to_str().unwrap(),
        "--log-observations",
        logs.to_str().unwrap(),
    ]);
    assert!(run.status.success(), "{}", stderr(&run));
    let log = logs.join("laser_partly_open__laser__trial00000.obslog");
    let replay = doorsim(&["replay", log.to_str().unwrap(), "--pipeline", "oracle"]);
    assert!(replay.status.success(), "{}", stderr(&replay));
    let stdout = String::from_utf8_lossy(&replay.stdout);
    assert!(!stdout.contains(": 0 differ"), "{stdout}");
}

#[test]
fn a_file_that_is_not_an_observation_log_is_refused_with_exit_2() {
    let tmp = tempfile::tempdir().unwrap();
    let bogus = tmp.path().join("bogus.obslog");
    std::fs::write(&bogus, "not a log").unwrap();
    let replay = doorsim(&["replay", bogus.to_str().unwrap()]);
    assert_eq!(replay.status.code(), Some(2));
    assert!(
        stderr(&replay).contains("bogus.obslog"),
        "{}",
        stderr(&replay)
    );
}

#[test]
fn results_name_the_stage_each_trial_ended_in_and_the_time_in_every_stage() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    let run = doorsim(&[
        "run",
        &smoke("wide_door_open.toml"),
        "--trials",
        "3",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(run.status.success(), "{}", stderr(&run));
    for r in results(&out) {
        let stages = r["stage_times"].as_array().unwrap();
        let names: Vec<&str> = stages
            .iter()
            .map(|s| s["stage"].as_str().unwrap())
            .collect();
        assert_eq!(names.first(), Some(&"detect"), "{names:?}");
        assert_eq!(names.last().copied(), r["stage"].as_str());
        let total: f64 = stages
            .iter()
            .map(|s| s["duration_s"].as_f64().unwrap())
            .sum();
        assert!((total - r["time_s"].as_f64().unwrap()).abs() < 1e-9);
        if r["outcome"] == "success" {
            assert!(names.contains(&"pass"), "{names:?}");
        }
    }
    let summary = summary(&out);
    assert!(summary["scenarios"][0]["failures_by_stage"].is_object());
}

#[test]
fn a_stage_timeout_fails_the_trial_naming_the_stage() {
    let tmp = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(smoke("wide_door_open.toml")).unwrap();
    let file = tmp.path().join("impatient.toml");
    std::fs::write(
        &file,
        format!("{text}\n[task.stage_timeouts_s]\nalign = 0.5\n"),
    )
    .unwrap();
    let out = tmp.path().join("out");
    let run = doorsim(&[
        "run",
        file.to_str().unwrap(),
        "--trials",
        "1",
        "--pipeline",
        "oracle",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(run.status.success(), "{}", stderr(&run));
    let r = &results(&out)[0];
    assert_eq!(r["reason"], "stage_timeout:align");
    assert_eq!(r["stage"], "align");
}

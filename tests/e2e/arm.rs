//! A robot with an arm opens a closed, latched door (seed 002 §4.2): `doorsim run` on
//! the smoke scenario, and its observation log replayed to the same arm commands.

use super::*;

fn scenario() -> String {
    smoke("open_latched_door.toml")
}

#[test]
fn the_laser_robot_unlatches_pushes_and_passes_a_latched_door() {
    let tmp = tempfile::tempdir().unwrap();
    let (out, logs) = (tmp.path().join("out"), tmp.path().join("logs"));
    let run = doorsim(&[
        "run",
        &scenario(),
        "--trials",
        "3",
        "--pipeline",
        "laser",
        "--out",
        out.to_str().unwrap(),
        "--log-observations",
        logs.to_str().unwrap(),
    ]);
    assert!(run.status.success(), "{}", stderr(&run));
    for r in results(&out) {
        assert_eq!(r["outcome"], "success", "{r}");
        let stages: Vec<&str> = r["stage_times"]
            .as_array()
            .unwrap()
            .iter()
            .map(|s| s["stage"].as_str().unwrap())
            .collect();
        // The trial succeeds in the goal region, in clear or once done.
        let expected = ["detect", "align", "unlatch", "push", "pass", "clear"];
        assert_eq!(stages[..6], expected, "{stages:?}");
    }
    // The log carries the arm's state and commands: the replay reproduces them.
    let log = logs.join("open_latched_door__laser__trial00000.obslog");
    let replay = doorsim(&["replay", log.to_str().unwrap()]);
    assert!(replay.status.success(), "{}", stderr(&replay));
    let stdout = String::from_utf8_lossy(&replay.stdout);
    assert!(stdout.contains(": 0 differ from the log"), "{stdout}");
}

#[test]
fn an_unknown_arm_preset_is_refused_naming_the_field() {
    let tmp = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(scenario()).unwrap().replace(
        "preset = \"tiago\"",
        "preset = \"tiago\"\narm = \"octopus\"",
    );
    let path = tmp.path().join("bad_arm.toml");
    std::fs::write(&path, text).unwrap();
    let run = doorsim(&["run", path.to_str().unwrap(), "--trials", "1"]);
    assert_eq!(run.status.code(), Some(2), "{}", stderr(&run));
    let err = stderr(&run);
    assert!(
        err.contains("robot.arm") && err.contains("octopus"),
        "{err}"
    );
}

#[test]
fn a_recording_shows_the_arms_tip_and_its_contact_force() {
    let tmp = tempfile::tempdir().unwrap();
    let rrd = tmp.path().join("rrd");
    let run = doorsim(&[
        "run",
        &scenario(),
        "--trials",
        "1",
        "--pipeline",
        "oracle",
        "--out",
        tmp.path().join("out").to_str().unwrap(),
        "--record",
        rrd.to_str().unwrap(),
    ]);
    assert!(run.status.success(), "{}", stderr(&run));
    let file = std::fs::read_dir(&rrd)
        .unwrap()
        .next()
        .unwrap()
        .unwrap()
        .path();
    let paths = crate::record::entity_paths(&file);
    for expected in [
        "/world/robot/arm/tip",
        "/world/robot/arm/reach",
        "/plot/arm/force_n",
        "/plot/arm/tip_height_m",
    ] {
        assert!(
            paths.contains(expected),
            "{expected} missing from {paths:?}"
        );
    }
}

#[test]
fn eval_seed002_reports_each_stage_beside_the_paper_and_refuses_running_flags_with_from() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("eval");
    let o = doorsim(&[
        "eval",
        "seed002",
        "--scenario",
        "seed002_laser_tiago",
        "--trials",
        "1",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let md = std::fs::read_to_string(out.join("seed002_report.md")).unwrap();
    for expected in [
        "## laser on seed002_laser_tiago (1 trials)",
        "## oracle on seed002_laser_tiago (1 trials)",
        "| passages | 25/25 (100.0 %) |",
        "| handle found and turned at the first try | 24/25 (96.0 %) |",
    ] {
        assert!(md.contains(expected), "{expected} missing:\n{md}");
    }
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("seed002_report.json")).unwrap())
            .unwrap();
    assert_eq!(json["rows"].as_array().unwrap().len(), 2);
    // Reading the run back gives the same report; running flags do not apply to it.
    let again = doorsim(&["eval", "seed002", "--from", out.to_str().unwrap()]);
    assert!(again.status.success(), "{}", stderr(&again));
    assert_eq!(
        std::fs::read_to_string(out.join("seed002_report.md")).unwrap(),
        md
    );
    let bad = doorsim(&[
        "eval",
        "seed002",
        "--from",
        out.to_str().unwrap(),
        "--trials",
        "3",
    ]);
    assert_eq!(bad.status.code(), Some(2), "{}", stderr(&bad));
    assert!(stderr(&bad).contains("--trials"), "{}", stderr(&bad));
}

#[test]
fn train_handle_writes_a_cascade_and_its_held_out_score_and_refuses_bad_counts() {
    let tmp = tempfile::tempdir().unwrap();
    let model = tmp.path().join("models/handle.json");
    let run = |model: &Path| {
        doorsim(&[
            "train",
            "handle",
            "--frames",
            "20",
            "--test-frames",
            "4",
            "--stages",
            "2",
            "--out",
            model.to_str().unwrap(),
        ])
    };
    let o = run(&model);
    assert!(o.status.success(), "{}", stderr(&o));
    let cascade: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&model).unwrap()).unwrap();
    assert_eq!(cascade["window"], serde_json::json!([18, 24]));
    assert_eq!(cascade["stages"].as_array().unwrap().len(), 2);
    let report: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(model.with_file_name("handle_report.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(report["positives"], 40);
    assert_eq!(report["held_out"]["frames"], 4);
    // Deterministic: the same command trains the same cascade.
    let again = tmp.path().join("again.json");
    assert!(run(&again).status.success());
    assert_eq!(
        std::fs::read_to_string(&model).unwrap(),
        std::fs::read_to_string(&again).unwrap()
    );
    let bad = doorsim(&["train", "handle", "--frames", "3", "--out", "x.json"]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(stderr(&bad).contains("--frames"), "{}", stderr(&bad));
    let unknown = doorsim(&["train", "handle", "--scenario", "nope", "--out", "x.json"]);
    assert_eq!(unknown.status.code(), Some(2));
    assert!(
        stderr(&unknown).contains("seed002_playbot"),
        "{}",
        stderr(&unknown)
    );
}

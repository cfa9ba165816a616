//! Running scenarios: outcomes, determinism, the smoke suite, snapshots, validation and bad input.

use crate::*;

#[test]
fn open_door_passes_with_the_oracle() {
    let out = tempfile::tempdir().unwrap();
    let o = doorsim(&[
        "run",
        fixture("open_door.toml").to_str().unwrap(),
        "--out",
        out.path().to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let s = summary(out.path());
    let row = &s["scenarios"][0];
    assert_eq!(row["name"], "e2e_open_door");
    assert_eq!(row["trials"], 6);
    assert_eq!(row["successes"], 6, "{row}");
    assert!(row["ci95"][0].as_f64().unwrap() > 0.5);
    assert!(row["lateral_deviation_m"]["max"].as_f64().unwrap() < 0.10);
    assert_eq!(results_without_wall_time(out.path()).len(), 6);
    assert!(String::from_utf8_lossy(&o.stdout).contains("e2e_open_door"));
}

#[test]
fn blocked_doorway_fails_with_a_collision_reason() {
    let out = tempfile::tempdir().unwrap();
    let o = doorsim(&[
        "run",
        fixture("blocked_doorway.toml").to_str().unwrap(),
        "--out",
        out.path().to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let row = &summary(out.path())["scenarios"][0];
    assert_eq!(row["successes"], 0);
    assert_eq!(row["failures"]["collision:obstacle"], 6, "{row}");
    let results = results_without_wall_time(out.path());
    assert!(
        results
            .iter()
            .all(|r| r["collision"]["surface"] == "obstacle")
    );
}

#[test]
fn same_seed_and_any_jobs_give_identical_results() {
    let dirs: Vec<_> = (0..3).map(|_| tempfile::tempdir().unwrap()).collect();
    for (dir, jobs) in dirs.iter().zip(["1", "4", "1"]) {
        let o = doorsim(&[
            "run",
            "--trials",
            "4",
            "--seed",
            "5",
            "--jobs",
            jobs,
            "--out",
            dir.path().to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    let first = results_without_wall_time(dirs[0].path());
    assert_eq!(
        first.len(),
        28 * 4,
        "smoke suite: 28 scenario × pipeline rows of 4 trials"
    );
    assert_eq!(
        first,
        results_without_wall_time(dirs[1].path()),
        "--jobs 1 vs --jobs 4"
    );
    assert_eq!(
        first,
        results_without_wall_time(dirs[2].path()),
        "run to run"
    );
    // A different seed changes the trials.
    let other = tempfile::tempdir().unwrap();
    let o = doorsim(&[
        "run",
        "--trials",
        "4",
        "--seed",
        "6",
        "--out",
        other.path().to_str().unwrap(),
    ]);
    assert!(o.status.success());
    assert_ne!(first, results_without_wall_time(other.path()));
}

#[test]
fn smoke_suite_shows_dead_reckoning_failing_where_the_oracle_passes() {
    let out = tempfile::tempdir().unwrap();
    let o = doorsim(&[
        "run",
        "smoke",
        "--trials",
        "10",
        "--out",
        out.path().to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let s = summary(out.path());
    let rate = |name: &str, pipeline: &str| {
        s["scenarios"]
            .as_array()
            .unwrap()
            .iter()
            .find(|r| r["name"] == name && r["pipeline"] == pipeline)
            .and_then(|r| r["success_rate"].as_f64())
            .unwrap()
    };
    assert_eq!(rate("narrow_door_open", "oracle"), 1.0);
    assert!(rate("narrow_door_open", "dead-reckoning") <= 0.2);
    assert!(rate("wide_door_open", "oracle") >= rate("wide_door_open", "dead-reckoning"));
    // Seed 000's detector corrects ±10 cm / ±10° of mislocalisation where dead reckoning
    // runs into the leaf and the frame.
    for name in ["wide_door_open", "laser_partly_open"] {
        let (laser, dead) = (rate(name, "laser"), rate(name, "dead-reckoning"));
        assert!(laser >= 0.8, "{name}: laser {laser}");
        assert!(
            laser >= dead + 0.3,
            "{name}: laser {laser} vs dead reckoning {dead}"
        );
    }
}

#[test]
fn snapshot_writes_a_labelled_scan_and_the_truth() {
    let out = tempfile::tempdir().unwrap();
    let o = doorsim(&[
        "snapshot",
        fixture("open_door.toml").to_str().unwrap(),
        "--out",
        out.path().to_str().unwrap(),
        "--time",
        "1.0",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let scan: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.path().join("scan.json")).unwrap())
            .unwrap();
    assert_eq!(scan["ranges"].as_array().unwrap().len(), 541);
    let labels = scan["labels"].as_array().unwrap();
    for label in ["wall", "frame", "door_leaf"] {
        assert!(labels.iter().any(|l| l == label), "no {label} beam");
    }
    let truth: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.path().join("truth.json")).unwrap())
            .unwrap();
    assert!((truth["time_s"].as_f64().unwrap() - 1.0).abs() < 0.02);
    assert_eq!(truth["doors"][0]["state"], "fully_open");
    // The hinge is the same point in both frames.
    let hinge_map = &truth["doors"][0]["keypoints_in_map"]["hinge"];
    assert_eq!(hinge_map[0].as_f64().unwrap(), -0.55);
    assert!(
        truth["doors"][0]["keypoints_in_laser"]["hinge"][0]
            .as_f64()
            .unwrap()
            > 0.5
    );
}

#[test]
fn list_and_validate() {
    let o = doorsim(&["list"]);
    assert!(o.status.success());
    let text = String::from_utf8_lossy(&o.stdout);
    for name in [
        "smoke",
        "nomad200",
        "tiago_base",
        "sick_s300",
        "tim571",
        "public_wide",
        "private_home",
        "faults_person_in_doorway",
        "seed001_occluded_right",
        "laser_fully_open_away",
        "azure_kinect_wfov",
        "lens_6mm",
        "playbot_manus",
        "seed002_laser_tiago",
        "open_latched_door",
        "turtlebot2",
        "turtlebot_kinect",
        "seed003_stairs_ahead",
    ] {
        assert!(text.contains(name), "list lacks {name}");
    }
    let o = doorsim(&["validate", fixture("open_door.toml").to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(String::from_utf8_lossy(&o.stdout).starts_with("ok"));
}

/// Each bad scenario gives exit status 2 and a message naming the place.
#[test]
fn bad_inputs_exit_2_and_name_the_place() {
    let good = std::fs::read_to_string(fixture("open_door.toml")).unwrap();
    let cases: Vec<(&str, String, &str)> = vec![
        (
            "syntax error",
            good.replace("trials = 6", "trials = "),
            "bad.toml:3:10",
        ),
        (
            "wrong type",
            good.replace("trials = 6", "trials = \"six\""),
            "bad.toml:3:10",
        ),
        (
            "unknown key",
            good.replace("trials = 6", "trials = 6\ntrails = 6"),
            "bad.toml:4:1",
        ),
        (
            "missing key",
            good.replace("time_limit_s = 30.0", ""),
            "missing field `time_limit_s`",
        ),
        (
            "zero dimension",
            good.replace("thickness_m = 0.12", "thickness_m = 0.0"),
            "walls[0].thickness_m",
        ),
        (
            "negative dimension",
            good.replace(
                "max = [3.0, 3.0]",
                "max = [3.0, 3.0]\nwall_thickness_m = -0.1",
            ),
            "rooms[0].wall_thickness_m",
        ),
        (
            "NaN",
            good.replace("time_limit_s = 30.0", "time_limit_s = nan"),
            "time_limit_s",
        ),
        (
            "infinity",
            good.replace("x_m = { uniform = [-0.3, 0.3] }", "x_m = inf"),
            "robot.x_m",
        ),
        (
            "leaf wider than opening",
            good.replace("lock = [0.55, 0.0]", "lock = [0.50, 0.0]"),
            "leaf wider than its opening",
        ),
        (
            "robot always inside a wall",
            good.replace("x_m = { uniform = [-0.3, 0.3] }", "x_m = 2.0")
                .replace("y_m = { uniform = [-2.1, -1.9] }", "y_m = -0.05"),
            "inside a wall",
        ),
        (
            "goal on the start side",
            good.replace("goal = [0.0, 1.5]", "goal = [0.0, -1.0]"),
            "task.goal",
        ),
        (
            "point with three coordinates",
            good.replace("goal = [0.0, 1.5]", "goal = [0.0, 1.5, 2.0]"),
            "two numbers",
        ),
        (
            "empty distribution",
            good.replace("uniform = [80.0, 100.0]", "uniform = [100.0, 80.0]"),
            "empty distribution",
        ),
        (
            "empty choice",
            good.replace("state = \"fully_open\"", "state = { choice = [] }"),
            "doors[0].state",
        ),
        (
            "unknown preset",
            good.replace("preset = \"nomad200\"", "preset = \"r2d2\""),
            "unknown robot preset 'r2d2'",
        ),
        (
            "trials = 0",
            good.replace("trials = 6", "trials = 0"),
            "trials",
        ),
        (
            "absurd trials",
            good.replace("trials = 6", "trials = 100000000000"),
            "trials",
        ),
        (
            "unknown door",
            good.replace("door = \"D1\"", "door = \"D9\""),
            "task.door",
        ),
        (
            "door off the wall",
            good.replace(
                "hinge = [-0.55, 0.0]\nlock = [0.55, 0.0]",
                "hinge = [-0.55, 1.0]\nlock = [0.55, 1.0]",
            ),
            "does not lie in any wall",
        ),
    ];
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.toml");
    for (what, text, expected) in cases {
        std::fs::write(&path, text).unwrap();
        for command in ["validate", "run"] {
            let o = doorsim(
                &[
                    command,
                    path.to_str().unwrap(),
                    "--out",
                    dir.path().join("out").to_str().unwrap(),
                ][..if command == "run" { 4 } else { 2 }],
            );
            assert_eq!(
                o.status.code(),
                Some(2),
                "{what} ({command}): {}",
                stderr(&o)
            );
            let message = stderr(&o);
            assert!(
                message.contains(expected),
                "{what} ({command}): expected '{expected}' in {message}"
            );
            assert!(!message.contains("panicked"), "{what}: {message}");
        }
    }
}

#[test]
fn bad_files_folders_and_flags_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("nope.toml");
    let o = doorsim(&["validate", missing.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("nope.toml: no such file"),
        "{}",
        stderr(&o)
    );

    let empty = dir.path().join("empty");
    std::fs::create_dir(&empty).unwrap();
    let o = doorsim(&["run", empty.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("folder holds no scenario files"),
        "{}",
        stderr(&o)
    );

    let binary = dir.path().join("binary.toml");
    std::fs::write(&binary, b"name = \"x\"\ntrials = \xff\xfe\n").unwrap();
    let o = doorsim(&["validate", binary.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("binary.toml:2:10: file is not valid UTF-8"),
        "{}",
        stderr(&o)
    );

    for flags in [
        &["run", "--jobs", "0"][..],
        &["run", "--pipeline", "telepathy"],
        &["run", "--trials", "0"],
        &["frobnicate"],
    ] {
        let o = doorsim(flags);
        assert_eq!(o.status.code(), Some(2), "{flags:?}: {}", stderr(&o));
    }
}

#[test]
fn a_suite_file_groups_scenarios_by_relative_path() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::copy(fixture("open_door.toml"), dir.path().join("a.toml")).unwrap();
    let suite = dir.path().join("suite.toml");
    std::fs::write(
        &suite,
        "[suite]\nname = \"mine\"\nscenarios = [\"a.toml\"]\n",
    )
    .unwrap();
    let o = doorsim(&["validate", suite.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains("e2e_open_door"));
}

#[test]
fn every_injected_fault_fires_and_ends_in_an_attributed_outcome() {
    let out = tempfile::tempdir().unwrap();
    let o = doorsim(&[
        "run",
        "faults",
        "--trials",
        "6",
        "--out",
        out.path().to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let results = std::fs::read_to_string(out.path().join("results.jsonl")).unwrap();
    let mut fired = std::collections::BTreeSet::new();
    for line in results.lines() {
        let r: serde_json::Value = serde_json::from_str(line).unwrap();
        for key in ["time_s", "path_length_m"] {
            assert!(r[key].as_f64().is_some_and(f64::is_finite), "{key}: {line}");
        }
        match r["outcome"].as_str() {
            Some("success") => {}
            Some("failure") => assert!(r["reason"].is_string(), "{line}"),
            _ => panic!("no outcome: {line}"),
        }
        for f in r["faults"].as_array().into_iter().flatten() {
            fired.insert(f["kind"].as_str().unwrap().to_string());
        }
    }
    for kind in [
        "lidar_scan_lost",
        "lidar_sector_lost",
        "localisation_jump",
        "wheel_slip",
        "person_in_doorway",
    ] {
        assert!(fired.contains(kind), "{kind} never fired: {fired:?}");
    }
}

/// `results.jsonl`'s lines without the wall-clock field.
fn trial_lines(dir: &Path) -> Vec<serde_json::Value> {
    std::fs::read_to_string(dir.join("results.jsonl"))
        .unwrap()
        .lines()
        .map(|l| {
            let mut v: serde_json::Value = serde_json::from_str(l).unwrap();
            v.as_object_mut().unwrap().remove("wall_time_s");
            v
        })
        .collect()
}

#[test]
fn the_report_names_a_command_that_reruns_a_failed_trial_alone_exactly() {
    let out = tempfile::tempdir().unwrap();
    let run = out.path().join("run");
    let o = doorsim(&[
        "run",
        "smoke",
        "--scenario",
        "narrow_door_open",
        "--pipeline",
        "laser",
        "--out",
        run.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let stdout = String::from_utf8_lossy(&o.stdout).into_owned();
    let command = stdout
        .lines()
        .find_map(|l| l.split_once("): doorsim ").map(|(_, c)| c.to_string()))
        .unwrap_or_else(|| panic!("no reproduce command in:\n{stdout}"));
    let mut args: Vec<String> = command.split(' ').map(str::to_string).collect();
    let at = args.iter().position(|a| a == "--out").unwrap();
    args[at + 1] = out.path().join("repro").to_str().unwrap().to_string();
    let trial: u64 = args[args.iter().position(|a| a == "--trial").unwrap() + 1]
        .parse()
        .unwrap();
    let refs: Vec<&str> = args.iter().map(String::as_str).collect();
    let o = doorsim(&refs);
    assert!(o.status.success(), "{command}: {}", stderr(&o));
    let again = trial_lines(&out.path().join("repro"));
    let original: Vec<_> = trial_lines(&run)
        .into_iter()
        .filter(|v| v["trial"] == trial)
        .collect();
    assert_eq!(again, original, "{command}");
    assert_eq!(
        std::fs::read_dir(out.path().join("repro/recordings"))
            .unwrap()
            .count(),
        1
    );
}

#[test]
fn record_failures_records_exactly_the_failed_trials() {
    let out = tempfile::tempdir().unwrap();
    let o = doorsim(&[
        "run",
        "smoke",
        "--scenario",
        "narrow_door_open,wide_door_open",
        "--pipeline",
        "laser,dead-reckoning",
        "--trials",
        "6",
        "--record-failures",
        "--out",
        out.path().to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let failed: Vec<String> = trial_lines(out.path())
        .iter()
        .filter(|v| v["outcome"] == "failure")
        .map(|v| {
            format!(
                "{}__{}__trial{:05}",
                v["scenario"].as_str().unwrap(),
                v["pipeline"].as_str().unwrap(),
                v["trial"].as_u64().unwrap()
            )
        })
        .collect();
    assert!(!failed.is_empty());
    let mut recorded: Vec<String> = std::fs::read_dir(out.path().join("recordings"))
        .unwrap()
        .map(|e| {
            let name = e.unwrap().file_name().to_string_lossy().into_owned();
            name.split("__seed").next().unwrap().to_string()
        })
        .collect();
    recorded.sort();
    let mut expected = failed.clone();
    expected.sort();
    assert_eq!(recorded, expected);
}

#[test]
fn trial_selections_beyond_the_trial_count_or_unknown_scenarios_are_refused() {
    let out = tempfile::tempdir().unwrap();
    for (flag, value, place) in [
        ("--record-trials", "25", "--record-trials"),
        ("--trial", "25", "--trials-only"),
        ("--scenario", "nope", "--scenario"),
    ] {
        let o = doorsim(&[
            "run",
            "smoke",
            flag,
            value,
            "--out",
            out.path().join("x").to_str().unwrap(),
        ]);
        assert_eq!(o.status.code(), Some(2), "{flag}");
        assert!(stderr(&o).contains(place), "{}", stderr(&o));
    }
}

#[test]
fn report_writes_a_page_with_plots_and_links_to_the_recorded_failures() {
    let out = tempfile::tempdir().unwrap();
    let o = doorsim(&[
        "run",
        "smoke",
        "--scenario",
        "wide_door_open",
        "--trials",
        "8",
        "--record-failures",
        "--out",
        out.path().to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = doorsim(&["report", out.path().to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let html = std::fs::read_to_string(out.path().join("report.html")).unwrap();
    for expected in ["Wilson 95 %", "by reason", "by stage", "Failed trials"] {
        assert!(html.contains(expected), "{expected} missing");
    }
    let plots: Vec<&str> = html
        .split("<img src=\"")
        .skip(1)
        .filter_map(|s| s.split('"').next())
        .collect();
    assert!(
        plots.iter().any(|p| p.contains("success_by_door_angle")),
        "{plots:?}"
    );
    for p in &plots {
        let bytes = std::fs::read(out.path().join(p)).unwrap();
        assert_eq!(&bytes[1..4], b"PNG", "{p}");
    }
    // Dead reckoning fails some of its trials: each links to its recording.
    let links = html.matches("<a href=\"recordings/").count();
    let failed = trial_lines(out.path())
        .iter()
        .filter(|v| v["outcome"] == "failure")
        .count();
    assert!(
        failed > 0 && links == failed,
        "{links} links for {failed} failures"
    );
    let o = doorsim(&["report", out.path().join("nothing").to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
}

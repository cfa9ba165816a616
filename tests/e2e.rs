//! End-to-end tests: the real `doorsim` binary on temporary folders.
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests may panic

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn doorsim(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_doorsim"))
        .args(args)
        .output()
        .expect("doorsim binary runs")
}

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../tests/fixtures")
        .join(name)
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn summary(dir: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(dir.join("summary.json")).expect("summary.json written");
    serde_json::from_str(&text).expect("summary.json parses")
}

/// results.jsonl with the wall-clock field removed from every line.
fn results_without_wall_time(dir: &Path) -> Vec<serde_json::Value> {
    std::fs::read_to_string(dir.join("results.jsonl"))
        .expect("results.jsonl written")
        .lines()
        .map(|l| {
            let mut v: serde_json::Value = serde_json::from_str(l).expect("a JSON line");
            v.as_object_mut().map(|o| o.remove("wall_time_s"));
            v
        })
        .collect()
}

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
        10 * 4,
        "smoke suite: 10 scenario × pipeline rows of 4 trials"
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
            "robot inside a wall",
            good.replace(
                "x_m = { uniform = [-0.3, 0.3] }",
                "x_m = { uniform = [-0.3, 2.95] }",
            ),
            "inside a wall",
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
fn eval_laser_writes_the_papers_tables_and_plots() {
    let out = tempfile::tempdir().unwrap();
    let o = doorsim(&[
        "eval",
        "laser",
        "--samples",
        "96",
        "--out",
        out.path().to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        stdout.contains("Table 1") && stdout.contains("| both | all | 4.01 |"),
        "{stdout}"
    );
    for file in [
        "report.json",
        "report.md",
        "samples.csv",
        "histogram_both.csv",
        "histogram_both.png",
        "histogram_inside.csv",
        "histogram_inside.png",
    ] {
        let path = out.path().join(file);
        assert!(
            path.metadata().map(|m| m.len() > 0).unwrap_or(false),
            "{file} missing"
        );
    }
    let png = std::fs::read(out.path().join("histogram_both.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.path().join("report.json")).unwrap())
            .unwrap();
    assert_eq!(report["samples"], 96);
    // Every sample is in the confusion matrix, found or not.
    let total: u64 = report["confusion"]
        .as_array()
        .unwrap()
        .iter()
        .flat_map(|row| row.as_array().unwrap().iter().map(|v| v.as_u64().unwrap()))
        .sum();
    assert_eq!(total, 96);
    // samples.csv: a header and one row per sample.
    let csv = std::fs::read_to_string(out.path().join("samples.csv")).unwrap();
    assert_eq!(csv.lines().count(), 97);
    // 22 histogram rows: 20 bins of 1 cm, the overflow bin and the header.
    let hist = std::fs::read_to_string(out.path().join("histogram_both.csv")).unwrap();
    assert_eq!(hist.lines().count(), 22);
}

#[test]
fn dataset_laser_writes_one_labelled_line_per_sample() {
    let out = tempfile::tempdir().unwrap();
    let file = out.path().join("laser.jsonl");
    let o = doorsim(&[
        "dataset",
        "laser",
        "--samples",
        "30",
        "--out",
        file.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(&file).unwrap();
    let lines: Vec<serde_json::Value> = text
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 30);
    for (i, line) in lines.iter().enumerate() {
        assert_eq!(line["index"], i);
        assert!(line["ranges"].as_array().unwrap().len() >= 541);
        assert!(line["keypoints_in_laser"]["hinge"].is_array());
        assert!(line["geometry"]["width_inside"].is_number());
    }
}

#[test]
fn eval_and_dataset_reject_bad_input_with_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let o = doorsim(&[
        "eval",
        "laser",
        "--samples",
        "0",
        "--out",
        dir.path().to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("--samples"), "{}", stderr(&o));
    let suite = dir.path().join("suite.toml");
    std::fs::write(&suite, "[eval]\nsamples = 10\nresolution = 0.5\n").unwrap();
    let o = doorsim(&[
        "eval",
        "laser",
        suite.to_str().unwrap(),
        "--out",
        dir.path().to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("suite.toml:3:1"), "{}", stderr(&o));
    std::fs::write(&suite, "[eval]\nnoise_std_m = [0.02, 0.01]\n").unwrap();
    let o = doorsim(&[
        "eval",
        "laser",
        suite.to_str().unwrap(),
        "--out",
        dir.path().to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("eval.noise_std_m"), "{}", stderr(&o));
    let o = doorsim(&[
        "dataset",
        "laser",
        "--out",
        "/nonexistent-dir/x.jsonl",
        "--samples",
        "3",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("/nonexistent-dir/x.jsonl"),
        "{}",
        stderr(&o)
    );
}

/// summary.json as text (it has no wall-clock field).
fn summary_text(dir: &Path) -> String {
    std::fs::read_to_string(dir.join("summary.json")).expect("summary.json written")
}

fn run_smoke(dir: &Path, extra: &[&str]) -> Output {
    let mut args = vec![
        "run",
        "--trials",
        "3",
        "--seed",
        "9",
        "--out",
        dir.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    doorsim(&args)
}

#[test]
fn shards_merge_into_the_unsharded_run() {
    let whole = tempfile::tempdir().unwrap();
    let o = run_smoke(whole.path(), &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let shards: Vec<_> = (0..3).map(|_| tempfile::tempdir().unwrap()).collect();
    for (i, dir) in shards.iter().enumerate() {
        let shard = format!("{i}/3");
        let o = run_smoke(dir.path(), &["--shard", &shard, "--jobs", "1"]);
        assert!(o.status.success(), "{}", stderr(&o));
        assert!(results_without_wall_time(dir.path()).len() < 30);
    }
    let merged = tempfile::tempdir().unwrap();
    let mut args = vec!["merge"];
    let paths: Vec<String> = shards
        .iter()
        .rev()
        .map(|d| d.path().display().to_string())
        .collect();
    args.extend(paths.iter().map(String::as_str));
    args.extend(["--out", merged.path().to_str().unwrap()]);
    let o = doorsim(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        results_without_wall_time(merged.path()),
        results_without_wall_time(whole.path())
    );
    assert_eq!(summary_text(merged.path()), summary_text(whole.path()));
    // A missing shard is bad input.
    let o = doorsim(&[
        "merge",
        &paths[0],
        &paths[1],
        "--out",
        merged.path().to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("missing"), "{}", stderr(&o));
    // A bad shard spec names the flag.
    let o = run_smoke(merged.path(), &["--shard", "3/3"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--shard"), "{}", stderr(&o));
}

#[test]
fn resume_after_a_kill_equals_the_uninterrupted_run() {
    let whole = tempfile::tempdir().unwrap();
    let o = run_smoke(whole.path(), &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    // What kill -9 leaves: the plan, 7 complete lines and half of the 8th.
    let killed = tempfile::tempdir().unwrap();
    std::fs::copy(
        whole.path().join("plan.json"),
        killed.path().join("plan.json"),
    )
    .unwrap();
    let text = std::fs::read_to_string(whole.path().join("results.jsonl")).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let mut partial: String = lines[..7].iter().map(|l| format!("{l}\n")).collect();
    partial.push_str(&lines[7][..lines[7].len() / 2]);
    std::fs::write(killed.path().join("results.jsonl"), partial).unwrap();
    let o = run_smoke(
        killed.path(),
        &["--resume", killed.path().to_str().unwrap(), "--jobs", "2"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains("resumed: 7 trials"));
    assert_eq!(
        results_without_wall_time(killed.path()),
        results_without_wall_time(whole.path())
    );
    assert_eq!(summary_text(killed.path()), summary_text(whole.path()));
    // Resuming with other inputs is refused.
    let o = doorsim(&[
        "run",
        "--trials",
        "4",
        "--seed",
        "9",
        "--resume",
        killed.path().to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
}

#[test]
fn ctrl_c_writes_the_summary_of_what_finished() {
    let dir = tempfile::tempdir().unwrap();
    let child = Command::new(env!("CARGO_BIN_EXE_doorsim"))
        .args([
            "run",
            "--trials",
            "100000",
            "--jobs",
            "1",
            "--out",
            dir.path().to_str().unwrap(),
        ])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Wait until trials are being written, then interrupt.
    let results = dir.path().join("results.jsonl");
    for _ in 0..200 {
        if std::fs::metadata(&results)
            .map(|m| m.len() > 0)
            .unwrap_or(false)
        {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    let status = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(130), "{}", stderr(&o));
    let s = summary(dir.path());
    assert_eq!(s["complete"], false);
    let done = results_without_wall_time(dir.path()).len() as u64;
    assert_eq!(s["total_trials"].as_u64().unwrap(), done);
    assert!(done > 0 && done < 1_000_000);
    assert!(String::from_utf8_lossy(&o.stdout).contains("--resume"));
}

#[test]
fn compare_passes_identical_runs_and_fails_a_significant_drop() {
    let dir = tempfile::tempdir().unwrap();
    let o = doorsim(&[
        "run",
        "smoke",
        "--trials",
        "20",
        "--out",
        dir.path().to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let d = dir.path().to_str().unwrap();
    let o = doorsim(&["compare", d, d]);
    assert!(
        o.status.success(),
        "{}{}",
        stderr(&o),
        String::from_utf8_lossy(&o.stdout)
    );
    // Craft a drop: wide_door_open/oracle from 20/20 down to 8/20.
    let mut s = summary(dir.path());
    let row = s["scenarios"]
        .as_array_mut()
        .unwrap()
        .iter_mut()
        .find(|r| r["name"] == "wide_door_open" && r["pipeline"] == "oracle")
        .unwrap();
    assert!(row["successes"].as_u64().unwrap() >= 19);
    row["successes"] = 8.into();
    row["success_rate"] = 0.4.into();
    let worse = dir.path().join("worse.json");
    std::fs::write(&worse, serde_json::to_string(&s).unwrap()).unwrap();
    let o = doorsim(&["compare", d, worse.to_str().unwrap()]);
    assert_eq!(
        o.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&o.stdout)
    );
    let table = String::from_utf8_lossy(&o.stdout);
    assert!(table.contains("WORSE"), "{table}");
    // The other way round it is an improvement: reported, exit 0.
    let o = doorsim(&["compare", worse.to_str().unwrap(), d]);
    assert!(o.status.success());
    assert!(String::from_utf8_lossy(&o.stdout).contains("raise the baseline"));
    // A scenario missing from the current run fails.
    s["scenarios"].as_array_mut().unwrap().remove(0);
    std::fs::write(&worse, serde_json::to_string(&s).unwrap()).unwrap();
    let o = doorsim(&["compare", d, worse.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stdout).contains("MISSING"));
    // Bad input names the place.
    std::fs::write(&worse, "{ not json").unwrap();
    let o = doorsim(&["compare", d, worse.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("worse.json:1:"), "{}", stderr(&o));
}

#[test]
fn regression_suite_matches_the_committed_baseline() {
    let dir = tempfile::tempdir().unwrap();
    let o = doorsim(&["run", "regression", "--out", dir.path().to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let baseline = Path::new(env!("CARGO_MANIFEST_DIR")).join("baselines/regression.json");
    let o = doorsim(&[
        "compare",
        baseline.to_str().unwrap(),
        dir.path().to_str().unwrap(),
    ]);
    assert!(
        o.status.success(),
        "regression against {}:\n{}",
        baseline.display(),
        String::from_utf8_lossy(&o.stdout)
    );
}

#[test]
fn junit_lists_every_trial_with_failures_carrying_reason_and_seed() {
    let dir = tempfile::tempdir().unwrap();
    let junit = dir.path().join("junit.xml");
    let o = doorsim(&[
        "run",
        fixture("blocked_doorway.toml").to_str().unwrap(),
        "--out",
        dir.path().to_str().unwrap(),
        "--junit",
        junit.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let xml = std::fs::read_to_string(&junit).unwrap();
    assert_eq!(xml.matches("<testsuite ").count(), 1);
    assert_eq!(xml.matches("<testcase ").count(), 6);
    assert_eq!(xml.matches("<failure ").count(), 6);
    assert!(
        xml.contains("collision:obstacle") && xml.contains("seed "),
        "{xml}"
    );
}

/// Entity paths in an .rrd file, decoded with the SDK's own decoder.
fn entity_paths(path: &Path) -> std::collections::BTreeSet<String> {
    use rerun::external::re_log_encoding::DecoderApp;
    use rerun::external::re_log_types::LogMsg;
    let file = std::io::BufReader::new(std::fs::File::open(path).unwrap());
    let mut paths = std::collections::BTreeSet::new();
    for msg in DecoderApp::decode_lazy(file) {
        if let LogMsg::ArrowMsg(_, arrow) = msg.unwrap() {
            let chunk =
                rerun::external::re_chunk_store::external::re_chunk::Chunk::from_arrow_msg(&arrow)
                    .unwrap();
            paths.insert(chunk.entity_path().to_string());
        }
    }
    paths
}

#[test]
fn recordings_hold_the_scene_and_do_not_change_results() {
    let plain = tempfile::tempdir().unwrap();
    let recorded = tempfile::tempdir().unwrap();
    let scenario = fixture("open_door.toml");
    let o = doorsim(&[
        "run",
        scenario.to_str().unwrap(),
        "--out",
        plain.path().to_str().unwrap(),
        "--pipeline",
        "laser",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let rec_dir = recorded.path().join("rrd");
    let o = doorsim(&[
        "run",
        scenario.to_str().unwrap(),
        "--out",
        recorded.path().to_str().unwrap(),
        "--pipeline",
        "laser",
        "--record",
        rec_dir.to_str().unwrap(),
        "--record-trials",
        "0,2",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        results_without_wall_time(plain.path()),
        results_without_wall_time(recorded.path())
    );
    let mut files: Vec<PathBuf> = std::fs::read_dir(&rec_dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    files.sort();
    assert_eq!(files.len(), 2, "{files:?}");
    let name = files[0].file_name().unwrap().to_string_lossy().into_owned();
    let first = &results_without_wall_time(plain.path())[0];
    assert!(
        name.starts_with("e2e_open_door__laser__trial00000__seed"),
        "{name}"
    );
    assert!(
        name.ends_with(&format!(
            "__{}.rrd",
            if first["outcome"] == "success" {
                "success".to_string()
            } else {
                first["reason"].as_str().unwrap().replace(':', "-")
            }
        )),
        "{name}"
    );
    let paths = entity_paths(&files[0]);
    for expected in [
        "/world/map/wall",
        "/world/map/frame",
        "/world/map/door/leaf",
        "/world/robot",
        "/world/robot/footprint",
        "/world/believed",
        "/world/odometry",
        "/world/robot/laser/scan",
        "/world/robot/laser/detection/keypoints",
        "/plot/door_angle_deg",
        "/plot/cmd/linear_mps",
        "/state/controller",
        "/log/outcome",
    ] {
        assert!(
            paths.contains(expected),
            "{expected} missing from {paths:?}"
        );
    }
}

#[test]
fn snapshot_renders_grey_and_depth_images_with_the_camera_truth() {
    let out = tempfile::tempdir().unwrap();
    let o = doorsim(&[
        "snapshot",
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("suites/smoke/laser_partly_open.toml")
            .to_str()
            .unwrap(),
        "--out",
        out.path().to_str().unwrap(),
        "--camera",
        "kinect_v1",
        "--tilt-deg",
        "5",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let grey = std::fs::read(out.path().join("gray.png")).unwrap();
    assert_eq!(&grey[1..4], b"PNG");
    let depth_png = std::fs::read(out.path().join("depth_mm.png")).unwrap();
    assert_eq!(&depth_png[1..4], b"PNG");
    let npy = std::fs::read(out.path().join("depth_m.npy")).unwrap();
    let header_len = u16::from_le_bytes([npy[8], npy[9]]) as usize;
    assert_eq!(npy.len(), 10 + header_len + 4 * 640 * 480);
    let truth: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.path().join("truth.json")).unwrap())
            .unwrap();
    let camera = &truth["camera"];
    assert_eq!(camera["intrinsics"]["width"], 640);
    assert_eq!(camera["world_from_optical"].as_array().unwrap().len(), 4);
    // The robot starts facing the door: its outside handle is in view and not hidden.
    let features = camera["door_features"].as_array().unwrap();
    assert_eq!(features.len(), 10);
    let handle = features
        .iter()
        .find(|f| f["name"] == "D1/handle/outside")
        .unwrap();
    assert_eq!(handle["visible"], true, "{handle}");
    // Unknown camera and backend names are bad input.
    let o = doorsim(&[
        "snapshot",
        fixture("open_door.toml").to_str().unwrap(),
        "--out",
        out.path().to_str().unwrap(),
        "--camera",
        "hubble",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--camera"), "{}", stderr(&o));
    let o = doorsim(&[
        "snapshot",
        fixture("open_door.toml").to_str().unwrap(),
        "--out",
        out.path().to_str().unwrap(),
        "--camera",
        "kinect_v1",
        "--backend",
        "metal",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--backend"), "{}", stderr(&o));
}

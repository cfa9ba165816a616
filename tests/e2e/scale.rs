//! Shards, merge, resume, Ctrl-C, compare, the regression baseline and JUnit.

use crate::*;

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
    // ... naming the field that differs.
    assert!(
        stderr(&o)
            .contains("rows[0].trials (wide_door_open oracle): 3 in plan.json, 4 in this command"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn ctrl_c_writes_the_summary_of_what_finished() {
    interrupt_writes_the_summary_of_what_finished("-INT", 130);
}

#[test]
fn regression_sigterm_from_a_batch_scheduler_writes_the_summary_of_what_finished() {
    // Slurm, Kubernetes and systemd stop jobs with SIGTERM.
    interrupt_writes_the_summary_of_what_finished("-TERM", 143);
}

fn interrupt_writes_the_summary_of_what_finished(signal: &str, exit_code: i32) {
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
        .args([signal, &child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(exit_code), "{}", stderr(&o));
    let s = summary(dir.path());
    assert_eq!(s["complete"], false);
    let done = results_without_wall_time(dir.path()).len() as u64;
    assert_eq!(s["total_trials"].as_u64().unwrap(), done);
    assert!(done > 0 && done < 1_000_000);
    let expected = format!(
        "continue with: doorsim run --trials 100000 --jobs 1 --resume {}",
        dir.path().display()
    );
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains(&expected), "{stdout}");
}

#[test]
fn regression_out_on_a_folder_holding_a_run_is_refused_unless_resumed_or_forced() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = fixture("open_door.toml");
    let run = |extra: &[&str]| {
        let mut args = vec![
            "run",
            scenario.to_str().unwrap(),
            "--trials",
            "1",
            "--out",
            dir.path().to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        doorsim(&args)
    };
    let o = run(&[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let before = std::fs::read(dir.path().join("results.jsonl")).unwrap();
    let o = run(&["--seed", "3"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("--resume") && stderr(&o).contains("--force"),
        "{}",
        stderr(&o)
    );
    assert_eq!(
        std::fs::read(dir.path().join("results.jsonl")).unwrap(),
        before
    );
    let o = run(&["--seed", "3", "--force"]);
    assert!(o.status.success(), "{}", stderr(&o));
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
fn regression_compare_does_not_flag_a_reseed_of_the_same_stack() {
    // Dead reckoning fails early in many trials; before clearance and deviation were taken
    // over trials that passed the door only, a reseed moved their means past tolerance.
    let smoke = Path::new(env!("CARGO_MANIFEST_DIR")).join("suites/smoke");
    let runs: Vec<_> = ["1", "2"]
        .iter()
        .map(|seed| {
            let dir = tempfile::tempdir().unwrap();
            let o = doorsim(&[
                "run",
                smoke.join("wide_door_open.toml").to_str().unwrap(),
                smoke.join("laser_partly_open.toml").to_str().unwrap(),
                "--pipeline",
                "dead-reckoning",
                "--trials",
                "60",
                "--seed",
                seed,
                "--out",
                dir.path().to_str().unwrap(),
            ]);
            assert!(o.status.success(), "{}", stderr(&o));
            dir
        })
        .collect();
    let o = doorsim(&[
        "compare",
        runs[0].path().join("summary.json").to_str().unwrap(),
        runs[1].path().to_str().unwrap(),
    ]);
    assert!(
        o.status.success(),
        "a reseed was called a regression:\n{}",
        String::from_utf8_lossy(&o.stdout)
    );
}

#[test]
fn junit_has_a_testcase_per_row_failing_on_a_regression_or_below_its_minimum_rate() {
    let dir = tempfile::tempdir().unwrap();
    let junit = dir.path().join("junit.xml");
    // Dead reckoning fails some trials; with no baseline and no minimum rate that is not a
    // failing row: a stack may fail trials.
    let run = |out: &str, trials: &str, extra: &[&str]| {
        let mut args = vec![
            "run",
            "smoke",
            "--scenario",
            "wide_door_open",
            "--trials",
            trials,
            "--out",
            out,
            "--junit",
            junit.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        doorsim(&args)
    };
    let base = dir.path().join("base");
    let o = run(base.to_str().unwrap(), "4", &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let xml = std::fs::read_to_string(&junit).unwrap();
    // One row per pipeline: oracle, dead-reckoning, laser, laser-cnn, laser-pointnet.
    assert_eq!(xml.matches("<testcase ").count(), 5, "{xml}");
    assert_eq!(xml.matches("<failure ").count(), 0, "{xml}");
    assert!(xml.contains("name=\"trial 3\""), "{xml}");
    // Against a baseline where every row succeeded 40 times out of 40, dead reckoning's
    // row is significantly worse: it fails, and the run exits 1.
    let mut summary: serde_json::Value = summary(&base);
    for row in summary["scenarios"].as_array_mut().unwrap() {
        row["trials"] = serde_json::json!(40);
        row["successes"] = serde_json::json!(40);
        row["success_rate"] = serde_json::json!(1.0);
    }
    let baseline = dir.path().join("baseline.json");
    std::fs::write(&baseline, summary.to_string()).unwrap();
    let o = run(
        dir.path().join("cur").to_str().unwrap(),
        "12",
        &["--baseline", baseline.to_str().unwrap()],
    );
    let xml = std::fs::read_to_string(&junit).unwrap();
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        xml.contains("significantly worse than the baseline"),
        "{xml}"
    );
    assert!(String::from_utf8_lossy(&o.stdout).contains("WORSE"));
}

#[test]
fn min_success_rate_fails_a_row_in_junit_and_is_validated() {
    let dir = tempfile::tempdir().unwrap();
    let junit = dir.path().join("junit.xml");
    let text = std::fs::read_to_string(fixture("blocked_doorway.toml")).unwrap();
    let scenario = dir.path().join("blocked.toml");
    std::fs::write(&scenario, format!("min_success_rate = 0.5\n{text}")).unwrap();
    let o = doorsim(&[
        "run",
        scenario.to_str().unwrap(),
        "--out",
        dir.path().join("run").to_str().unwrap(),
        "--junit",
        junit.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let xml = std::fs::read_to_string(&junit).unwrap();
    assert!(xml.contains("below the minimum 50.0 %"), "{xml}");
    assert!(
        xml.contains("collision:obstacle") && xml.contains("seed "),
        "{xml}"
    );
    std::fs::write(&scenario, format!("min_success_rate = 1.5\n{text}")).unwrap();
    let o = doorsim(&["validate", scenario.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("min_success_rate"), "{}", stderr(&o));
}

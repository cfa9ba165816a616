//! `eval rgbd`: seed 003's tables from rendered Kinect frames.

use crate::*;

#[test]
fn eval_rgbd_writes_tables_2_to_5_beside_the_paper_and_is_a_function_of_its_seed() {
    let run = |dir: &Path, jobs: &str| {
        let o = doorsim(&[
            "eval",
            "rgbd",
            "--frames",
            "3",
            "--jobs",
            jobs,
            "--out",
            dir.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        String::from_utf8_lossy(&o.stdout).into_owned()
    };
    let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let stdout = run(a.path(), "1");
    assert!(stdout.contains("## Table 2 at 45°"), "{stdout}");
    // The paper's stairs row at 0° in brackets beside ours.
    assert!(stdout.contains("| stairs | 0 (0) | 0 (0) |"), "{stdout}");
    // The hard cases, each its own row of three frames.
    assert!(stdout.contains("## Hard cases"), "{stdout}");
    assert!(
        stdout.contains("| straight corridor | none | 3 |"),
        "{stdout}"
    );
    for file in ["rgbd_report.md", "rgbd_report.json", "frames.csv"] {
        assert!(a.path().join(file).exists(), "{file}");
    }
    let csv = std::fs::read_to_string(a.path().join("frames.csv")).unwrap();
    // A header and 3 frames × 4 classes × 2 angles.
    assert_eq!(csv.lines().count(), 1 + 24);
    // The same frames with another worker count.
    run(b.path(), "2");
    assert_eq!(
        csv,
        std::fs::read_to_string(b.path().join("frames.csv")).unwrap()
    );
}

#[test]
fn eval_rgbd_refuses_a_box_of_no_width_and_names_the_flag() {
    let out = tempfile::tempdir().unwrap();
    let o = doorsim(&[
        "eval",
        "rgbd",
        "--frames",
        "1",
        "--box-half-width-m",
        "0",
        "--out",
        out.path().to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("--box-half-width-m"), "{}", stderr(&o));
}

#[test]
fn eval_rgbd_refuses_zero_frames_and_names_the_flag() {
    let out = tempfile::tempdir().unwrap();
    let o = doorsim(&[
        "eval",
        "rgbd",
        "--frames",
        "0",
        "--out",
        out.path().to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("--frames"), "{}", stderr(&o));
}

/// A scenario of the built-in `seed003` suite, by file name.
fn seed003(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join(format!("suites/seed003/{name}.toml"))
        .to_string_lossy()
        .into_owned()
}

#[test]
fn the_rgbd_pipeline_stops_before_a_closed_door_and_eval_seed003_counts_it_right() {
    let out = tempfile::tempdir().unwrap();
    let run = out.path().join("run");
    let o = doorsim(&[
        "run",
        &seed003("seed003_closed"),
        "--pipeline",
        "rgbd",
        "--trials",
        "2",
        "--trial",
        "1",
        "--out",
        run.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let results = std::fs::read_to_string(run.join("results.jsonl")).unwrap();
    let trial: serde_json::Value = serde_json::from_str(results.lines().next().unwrap()).unwrap();
    let reason = trial["reason"].as_str().unwrap_or_default();
    assert!(reason.starts_with("door_closed:"), "{trial}");
    assert!(trial["collision"].is_null(), "{trial}");
    let report = out.path().join("report");
    let o = doorsim(&[
        "eval",
        "seed003",
        "--from",
        run.to_str().unwrap(),
        "--out",
        report.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let table = String::from_utf8_lossy(&o.stdout);
    let row = table
        .lines()
        .find(|l| l.starts_with("rgbd") && l.contains("closed"));
    assert!(row.is_some_and(|r| r.contains("1/1 (100.0 %)")), "{table}");
    assert!(report.join("seed003_report.md").exists());
}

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

//! `doorsim eval seed001`: seed 001 §4's traversal experiment and its report.

use crate::*;

#[test]
fn eval_seed001_runs_one_scenario_and_reports_it_beside_the_paper() {
    let out = tempfile::tempdir().unwrap();
    let dir = out.path().to_str().unwrap();
    let o = doorsim(&[
        "eval",
        "seed001",
        "--trials",
        "1",
        "--jobs",
        "2",
        "--scenario",
        "seed001_short_range",
        "--out",
        dir,
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("paper (150, total)"), "{stdout}");
    let md = std::fs::read_to_string(out.path().join("seed001_report.md")).unwrap();
    assert!(
        md.contains("| metric | short_range | total | paper (150, total) |"),
        "{md}"
    );
    assert!(md.contains("149/150"), "{md}");
    assert!(
        md.contains("## vdt") && md.contains("## dead-reckoning"),
        "{md}"
    );
    let json: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(out.path().join("seed001_report.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(
        json["scenarios"],
        serde_json::json!(["seed001_short_range"])
    );
    assert_eq!(json["rows"].as_array().unwrap().len(), 4, "{json}");
    assert_eq!(json["rows"][1]["scenario"], "total");
    assert_eq!(json["rows"][1]["trials"], 1);

    // Read back with --from into another folder: the same report.
    let again = tempfile::tempdir().unwrap();
    let o = doorsim(&[
        "eval",
        "seed001",
        "--from",
        dir,
        "--out",
        again.path().to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let md_again = std::fs::read_to_string(again.path().join("seed001_report.md")).unwrap();
    let without_wall_time = |t: &str| {
        t.lines()
            .filter(|l| !l.starts_with("| mean wall time"))
            .collect::<Vec<_>>()
            .join("\n")
    };
    assert_eq!(without_wall_time(&md_again), without_wall_time(&md));

    // The run is not overwritten without --force.
    let o = doorsim(&["eval", "seed001", "--trials", "1", "--out", dir]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("--from"), "{}", stderr(&o));
}

#[test]
fn eval_seed001_refuses_bad_input_naming_the_place() {
    let out = tempfile::tempdir().unwrap();
    let missing = out.path().join("no-run");
    let o = doorsim(&["eval", "seed001", "--from", missing.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("no-run"), "{}", stderr(&o));
    let o = doorsim(&[
        "eval",
        "seed001",
        "--scenario",
        "seed001_nowhere",
        "--out",
        out.path().to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("seed001_nowhere"), "{}", stderr(&o));
    let o = doorsim(&[
        "eval",
        "seed001",
        "--from",
        out.path().to_str().unwrap(),
        "--trials",
        "3",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--trials"), "{}", stderr(&o));
}

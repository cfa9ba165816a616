//! Rerun recordings.

use crate::*;

/// Entity paths in an .rrd file, decoded with the SDK's own decoder.
pub fn entity_paths(path: &Path) -> std::collections::BTreeSet<String> {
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

/// Component identifiers logged on `entity` in an .rrd file (e.g. `Transform3D:scale`).
pub fn components_of(path: &Path, entity: &str) -> std::collections::BTreeSet<String> {
    use rerun::external::re_log_encoding::DecoderApp;
    use rerun::external::re_log_types::LogMsg;
    let file = std::io::BufReader::new(std::fs::File::open(path).unwrap());
    let mut out = std::collections::BTreeSet::new();
    for msg in DecoderApp::decode_lazy(file) {
        if let LogMsg::ArrowMsg(_, arrow) = msg.unwrap() {
            let chunk =
                rerun::external::re_chunk_store::external::re_chunk::Chunk::from_arrow_msg(&arrow)
                    .unwrap();
            if chunk.entity_path().to_string() == entity {
                out.extend(chunk.components_identifiers().map(|c| c.to_string()));
            }
        }
    }
    out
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
        "/world/map/estimate/detection/keypoints",
        "/plot/door_angle_deg",
        "/plot/cmd/linear_mps",
        "/state/stage",
        "/log/outcome",
        // The trial's parameters and outcome as recording properties.
        "/__properties/trial",
        // The 3D view's scene mesh and the leaf at its angle.
        "/world/3d/scene",
        "/world/3d/door/leaf",
        // Goal region, headings and the three paths.
        "/world/map/goal",
        "/world/robot/heading",
        "/world/believed/heading",
        "/world/map/trail/true",
        "/world/map/trail/believed",
        "/world/map/trail/odometry",
        // The estimate against the truth over the trial.
        "/plot/estimate_error/keypoints_m",
        "/plot/estimate_error/opening_angle_deg",
        // Where the stage machine steers.
        "/world/robot/control/pre_door_pose",
        "/world/robot/control/tracked_line",
    ] {
        assert!(
            paths.contains(expected),
            "{expected} missing from {paths:?}"
        );
    }
    // The top view (2D, y down) sees the REP-103 world through a y mirror: x right, y up.
    let world = components_of(&files[0], "/world");
    assert!(world.contains("Transform3D:scale"), "{world:?}");
}

#[test]
fn record_every_n_records_the_trials_whose_index_n_divides() {
    let out = tempfile::tempdir().unwrap();
    let o = doorsim(&[
        "run",
        fixture("open_door.toml").to_str().unwrap(),
        "--trials",
        "5",
        "--record-every",
        "2",
        "--out",
        out.path().to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let mut trials: Vec<String> = std::fs::read_dir(out.path().join("recordings"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter_map(|n| n.split("__trial").nth(1).map(|t| t[..5].to_string()))
        .collect();
    trials.sort();
    let pipelines = trials.len() / 3;
    assert!(
        pipelines >= 1 && trials.len() == 3 * pipelines,
        "{trials:?}"
    );
    assert!(
        trials
            .iter()
            .all(|t| ["00000", "00002", "00004"].contains(&t.as_str()))
    );
    let o = doorsim(&[
        "run",
        fixture("open_door.toml").to_str().unwrap(),
        "--record-every",
        "0",
        "--out",
        out.path().join("zero").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--record-every"), "{}", stderr(&o));
}

//! Camera snapshots.

use crate::*;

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
    assert_eq!(features.len(), 14);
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

#[test]
fn recordings_of_a_camera_scenario_hold_images_under_the_pan_tilt_chain() {
    let plain = tempfile::tempdir().unwrap();
    let recorded = tempfile::tempdir().unwrap();
    let scenario = fixture("camera_door.toml");
    let o = doorsim(&[
        "run",
        scenario.to_str().unwrap(),
        "--out",
        plain.path().to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let rrd = recorded.path().join("rrd");
    let o = doorsim(&[
        "run",
        scenario.to_str().unwrap(),
        "--out",
        recorded.path().to_str().unwrap(),
        "--record",
        rrd.to_str().unwrap(),
        "--record-trials",
        "0",
        "--record-decimate",
        "2",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    // The camera only observes: results are the same with and without it rendering.
    assert_eq!(
        results_without_wall_time(plain.path()),
        results_without_wall_time(recorded.path())
    );
    let file = std::fs::read_dir(&rrd)
        .unwrap()
        .next()
        .unwrap()
        .unwrap()
        .path();
    let paths = crate::record::entity_paths(&file);
    for expected in [
        "/world/robot/pan",
        "/world/robot/pan/tilt",
        "/world/robot/pan/tilt/camera",
        "/world/robot/pan/tilt/camera/grey",
        "/world/robot/pan/tilt/camera/depth",
    ] {
        assert!(
            paths.contains(expected),
            "{expected} missing from {paths:?}"
        );
    }
    // Bad camera settings name their field.
    let bad = recorded.path().join("bad.toml");
    let text = std::fs::read_to_string(&scenario)
        .unwrap()
        .replace("rate_hz = 5.0", "rate_hz = 0.0");
    std::fs::write(&bad, text).unwrap();
    let o = doorsim(&["validate", bad.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("camera.rate_hz"), "{}", stderr(&o));
}

#[test]
fn snapshot_of_the_scenario_camera_carries_its_calibration_error_and_auto_exposure() {
    let out = tempfile::tempdir().unwrap();
    let scenario =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("suites/camera/window_and_stairs.toml");
    let camera_truth = |extra: &[&str]| -> serde_json::Value {
        let mut args = vec![
            "snapshot",
            scenario.to_str().unwrap(),
            "--out",
            out.path().to_str().unwrap(),
            "--camera",
            "scenario",
        ];
        args.extend(extra);
        let o = doorsim(&args);
        assert!(o.status.success(), "{}", stderr(&o));
        let truth: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.path().join("truth.json")).unwrap())
                .unwrap();
        truth["camera"].clone()
    };
    let camera = &camera_truth(&[]);
    // Perception is told the nominal Kinect; the image came from a 2 % longer lens, shifted
    // by (3, -2) px, with barrel distortion.
    assert_eq!(camera["intrinsics"]["fx"], 525.0);
    assert!((camera["actual_intrinsics"]["fx"].as_f64().unwrap() - 535.5).abs() < 1e-9);
    assert!((camera["actual_intrinsics"]["cx"].as_f64().unwrap() - 322.5).abs() < 1e-9);
    assert!((camera["distortion"]["k1"].as_f64().unwrap() + 0.12).abs() < 1e-9);
    // The camera body is pitched 1° and yawed −0.5° off its calibration.
    assert!(
        (camera["mount_error"]["rotation_rad"][1].as_f64().unwrap() - 1f64.to_radians()).abs()
            < 1e-12
    );
    assert_ne!(
        camera["world_from_optical"],
        camera["actual_world_from_optical"]
    );
    // The bright window in view makes automatic exposure turn the gain down from 1.
    let gain = camera["exposure_gain"].as_f64().unwrap();
    assert!(gain < 0.95, "exposure gain {gain}");
    // A fixed exposure from the flag overrides the scenario's.
    assert_eq!(camera_truth(&["--exposure", "1.5"])["exposure_gain"], 1.5);
    // `scenario` needs a [camera] section; exposure must be a gain or auto.
    let lidar_only = fixture("open_door.toml");
    for (args, place) in [
        (vec!["--camera", "scenario"], "--camera"),
        (
            vec!["--camera", "kinect_v1", "--exposure", "-1"],
            "--exposure",
        ),
    ] {
        let mut all = vec![
            "snapshot",
            lidar_only.to_str().unwrap(),
            "--out",
            out.path().to_str().unwrap(),
        ];
        all.extend(args);
        let o = doorsim(&all);
        assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
        assert!(stderr(&o).contains(place), "{}", stderr(&o));
    }
}

#[test]
fn bad_scene_materials_windows_and_stairs_name_their_field() {
    let dir = tempfile::tempdir().unwrap();
    let scenario =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("suites/camera/window_and_stairs.toml");
    let text = std::fs::read_to_string(&scenario).unwrap();
    let o = doorsim(&["validate", scenario.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    for (from, to, place) in [
        (
            "materials = \"low_contrast\"",
            "materials = \"marble\"",
            "scene.materials",
        ),
        (
            "lighting = \"evening\"",
            "lighting = \"disco\"",
            "scene.lighting",
        ),
        ("head_m = 2.1", "head_m = 0.5", "windows[0]"),
        ("steps = 4", "steps = 0", "stairs[0]"),
        (
            "lighting = \"evening\"",
            "lighting = \"evening\"\nambient = -1.0",
            "scene.ambient",
        ),
        ("intensity = 1.5", "intensity = -1.0", "scene.lights[0]"),
        (
            "height_m = 1.75",
            "height_m = -1.0",
            "obstacles[0].height_m",
        ),
        (
            "tilt_deg = 5.0",
            "tilt_deg = 5.0\nhead = \"gimbal\"",
            "camera.head",
        ),
        // Parse errors name file:line:column.
        (
            "exposure = \"auto\"",
            "exposure = \"manual\"",
            "bad.toml:63:12",
        ),
        (
            "materials = \"low_contrast\"",
            "materials = \"office\"\nmaterial.leaf = { albedo = 1.5, texture = 0.1 }",
            "scene.material",
        ),
    ] {
        let bad = dir.path().join("bad.toml");
        assert!(text.contains(from), "{from}");
        std::fs::write(&bad, text.replacen(from, to, 1)).unwrap();
        let o = doorsim(&["validate", bad.to_str().unwrap()]);
        assert_eq!(o.status.code(), Some(2), "{to}: {}", stderr(&o));
        assert!(stderr(&o).contains(place), "{to}: {}", stderr(&o));
    }
}

#[test]
fn the_depth_pipeline_drives_through_on_a_virtual_scan_from_the_camera() {
    let out = tempfile::tempdir().unwrap();
    let scenario =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("suites/camera/depth_partly_open.toml");
    let o = doorsim(&[
        "run",
        scenario.to_str().unwrap(),
        "--trials",
        "2",
        "--pipeline",
        "depth",
        "--out",
        out.path().to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.path().join("summary.json")).unwrap())
            .unwrap();
    let row = &summary["scenarios"][0];
    assert_eq!(row["pipeline"], "depth", "{summary}");
    assert_eq!(row["trials"], 2);
    // The detector locks on through the camera: both trials get through.
    assert_eq!(row["successes"], 2, "{row}");
    // Without a level camera the pipeline is refused, naming the place.
    let o = doorsim(&[
        "run",
        fixture("open_door.toml").to_str().unwrap(),
        "--pipeline",
        "depth",
        "--out",
        out.path().to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("--pipeline"), "{}", stderr(&o));
    let tilted = out.path().join("tilted.toml");
    std::fs::write(
        &tilted,
        std::fs::read_to_string(fixture("camera_door.toml"))
            .unwrap()
            .replace("pipelines = [\"laser\"]", "pipelines = [\"depth\"]"),
    )
    .unwrap();
    let o = doorsim(&["validate", tilted.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("pipelines") && stderr(&o).contains("level camera"),
        "{}",
        stderr(&o)
    );
}

//! `eval laser`, `eval depth` and `dataset laser`.

use crate::*;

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

#[test]
fn eval_depth_compares_the_lidar_with_a_depth_cameras_virtual_scan() {
    let out = tempfile::tempdir().unwrap();
    let run = |dir: &Path| {
        doorsim(&[
            "eval",
            "depth",
            "--samples",
            "48",
            "--camera",
            "kinect_v1",
            "--out",
            dir.to_str().unwrap(),
        ])
    };
    let o = run(out.path());
    assert!(o.status.success(), "{}", stderr(&o));
    let report: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(out.path().join("depth_report.json")).unwrap(),
    )
    .unwrap();
    let rows = report["rows"].as_array().unwrap();
    // Per family (all, public, private, flush) × (all states, closed).
    assert_eq!(rows.len(), 8);
    assert_eq!(rows[0]["lidar"]["samples"], 48);
    assert_eq!(rows[0]["depth"]["samples"], 48);
    assert!(rows[0]["depth"]["found"].as_u64().unwrap() > 0);
    let md = std::fs::read_to_string(out.path().join("depth_report.md")).unwrap();
    assert!(md.contains("| flush | closed |"), "{md}");
    // Deterministic: a second run writes the same report.
    let again = tempfile::tempdir().unwrap();
    let o = run(again.path());
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        std::fs::read_to_string(out.path().join("depth_report.json")).unwrap(),
        std::fs::read_to_string(again.path().join("depth_report.json")).unwrap()
    );
    // Bad input exits 2 and names the flag.
    for (flag, value) in [("--camera", "hubble"), ("--camera-height-m", "7")] {
        let o = doorsim(&[
            "eval",
            "depth",
            "--samples",
            "4",
            flag,
            value,
            "--out",
            out.path().to_str().unwrap(),
        ]);
        assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
        assert!(stderr(&o).contains(flag), "{}", stderr(&o));
    }
}

#[test]
fn train_laser_writes_a_model_that_eval_laser_then_scores() {
    let out = tempfile::tempdir().unwrap();
    for model in ["cnn", "pointnet", "unsupervised"] {
        let path = out.path().join(format!("{model}.safetensors"));
        let o = doorsim(&[
            "train",
            "laser",
            "--model",
            model,
            "--samples",
            "240",
            "--epochs",
            "1",
            "--out",
            path.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{model}: {}", stderr(&o));
        for ext in ["safetensors", "csv", "png"] {
            let f = path.with_extension(ext);
            assert!(
                f.metadata().is_ok_and(|m| m.len() > 0),
                "{model}: no .{ext}"
            );
        }
        // One header and one row per epoch.
        let csv = std::fs::read_to_string(path.with_extension("csv")).unwrap();
        assert_eq!(csv.lines().count(), 2, "{model}: {csv}");
    }
    let table4 = std::fs::read_to_string(out.path().join("unsupervised.table4.md")).unwrap();
    assert!(table4.contains("inside all states"), "{table4}");
    for detector in ["cnn", "pointnet"] {
        let eval = out.path().join(format!("eval_{detector}"));
        let model = out.path().join(format!("{detector}.safetensors"));
        let o = doorsim(&[
            "eval",
            "laser",
            "--detector",
            detector,
            "--model",
            model.to_str().unwrap(),
            "--samples",
            "48",
            "--out",
            eval.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{detector}: {}", stderr(&o));
        let report: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(eval.join("report.json")).unwrap())
                .unwrap();
        assert_eq!(report["samples"], 48);
    }
}

#[test]
fn a_model_of_the_wrong_family_is_bad_input_naming_the_file() {
    let out = tempfile::tempdir().unwrap();
    let path = out.path().join("p.safetensors");
    let o = doorsim(&[
        "train",
        "laser",
        "--model",
        "pointnet",
        "--samples",
        "60",
        "--epochs",
        "1",
        "--out",
        path.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = doorsim(&[
        "eval",
        "laser",
        "--detector",
        "cnn",
        "--model",
        path.to_str().unwrap(),
        "--samples",
        "8",
        "--out",
        out.path().join("e").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(
        err.contains("p.safetensors") && err.contains("pointnet"),
        "{err}"
    );
    let o = doorsim(&[
        "train",
        "laser",
        "--model",
        "transformer",
        "--out",
        path.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--model"), "{}", stderr(&o));
}

/// `train laser --data` trains on a `dataset laser` file and records it; a bad line is
/// bad input naming the file, line and column, and leaves no model.
#[test]
fn train_laser_reads_a_dataset_file_and_names_a_bad_line() {
    let out = tempfile::tempdir().unwrap();
    let data = out.path().join("d.jsonl");
    let o = doorsim(&[
        "dataset",
        "laser",
        "--samples",
        "120",
        "--seed",
        "9",
        "--out",
        data.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let model = out.path().join("m.safetensors");
    let train = |data: &std::path::Path, extra: &[&str]| {
        let mut args = vec![
            "train",
            "laser",
            "--data",
            data.to_str().unwrap(),
            "--epochs",
            "1",
            "--out",
            model.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        doorsim(&args)
    };
    let o = train(&data, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let bytes = std::fs::read(&model).unwrap();
    let header = String::from_utf8_lossy(&bytes[..bytes.len().min(4096)]).into_owned();
    assert!(
        header.contains("d.jsonl"),
        "the record does not name the file"
    );
    std::fs::remove_file(&model).unwrap();

    let text = std::fs::read_to_string(&data).unwrap();
    let bad: Vec<String> = text
        .lines()
        .enumerate()
        .map(|(i, l)| {
            if i == 4 {
                l.replacen("\"ranges\":[", "\"ranges\":[\"far\",", 1)
            } else {
                l.to_owned()
            }
        })
        .collect();
    let bad_path = out.path().join("bad.jsonl");
    std::fs::write(&bad_path, bad.join("\n")).unwrap();
    let o = train(&bad_path, &[]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("bad.jsonl:5:"), "{}", stderr(&o));
    assert!(!model.exists());
    let o = train(&data, &["--fresh-samples"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
}

/// `--fresh-samples` draws each later epoch anew: two epochs still write one row each.
#[test]
fn train_laser_with_fresh_samples_records_them() {
    let out = tempfile::tempdir().unwrap();
    let model = out.path().join("f.safetensors");
    let o = doorsim(&[
        "train",
        "laser",
        "--samples",
        "100",
        "--epochs",
        "2",
        "--fresh-samples",
        "--out",
        model.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let csv = std::fs::read_to_string(model.with_extension("csv")).unwrap();
    assert_eq!(csv.lines().count(), 3, "{csv}");
    let bytes = std::fs::read(&model).unwrap();
    let header = String::from_utf8_lossy(&bytes[..bytes.len().min(4096)]).into_owned();
    assert!(header.contains("fresh_draws\\\":true"), "{header}");
}

/// `--init` continues from a model: the record names it; the unsupervised model refuses.
#[test]
fn train_laser_continues_from_a_model_with_init() {
    let out = tempfile::tempdir().unwrap();
    let first = out.path().join("first.safetensors");
    let second = out.path().join("second.safetensors");
    let train = |extra: &[&str], to: &std::path::Path| {
        let mut args = vec!["train", "laser", "--samples", "80", "--epochs", "1"];
        args.extend_from_slice(extra);
        args.extend_from_slice(&["--out", to.to_str().unwrap()]);
        doorsim(&args)
    };
    let o = train(&[], &first);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = train(&["--init", first.to_str().unwrap()], &second);
    assert!(o.status.success(), "{}", stderr(&o));
    let bytes = std::fs::read(&second).unwrap();
    let header = String::from_utf8_lossy(&bytes[..bytes.len().min(4096)]).into_owned();
    assert!(header.contains("first.safetensors"), "{header}");
    let o = train(
        &["--model", "pointnet", "--init", first.to_str().unwrap()],
        &second,
    );
    assert_eq!(
        o.status.code(),
        Some(2),
        "a cnn is not a pointnet: {}",
        stderr(&o)
    );
    let o = train(
        &["--model", "unsupervised", "--init", first.to_str().unwrap()],
        &second,
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
}

//! `doorsim import map`: a ROS occupancy grid as the walls of a scenario that runs.

use super::*;

/// A 6 m × 4 m map at 5 cm (origin (−3, −2)): a border and a wall three cells thick
/// across the middle (y from −0.10 to 0.05 m), as a binary PGM; with `gap`, the wall has
/// a 0.9 m gap from x = −0.45 to 0.45 m.
fn write_map(dir: &Path, gap: bool) -> PathBuf {
    let (w, h) = (120usize, 80usize);
    let mut pgm = format!("P5\n# doorsim test map\n{w} {h}\n255\n").into_bytes();
    for row in 0..h {
        for col in 0..w {
            let middle = (39..=41).contains(&row) && !(gap && (51..69).contains(&col));
            let wall = row == 0 || row == h - 1 || col == 0 || col == w - 1 || middle;
            pgm.push(if wall { 0 } else { 254 });
        }
    }
    std::fs::write(dir.join("map.pgm"), pgm).unwrap();
    let yaml = dir.join("map.yaml");
    std::fs::write(
        &yaml,
        "image: map.pgm\nmode: trinary\nresolution: 0.05\norigin: [-3.0, -2.0, 0.0]\n\
         negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.25\n",
    )
    .unwrap();
    yaml
}

/// Runs `scenario` into `dir`: every trial is a success.
fn assert_every_trial_passes(scenario: &Path, dir: &Path) {
    let run = doorsim(&[
        "run",
        scenario.to_str().unwrap(),
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(run.status.success(), "{}", stderr(&run));
    for r in results(dir) {
        assert_eq!(r["outcome"], "success", "{r}");
    }
}

const REST: &str = r#"name = "imported_home"
trials = 2
seed = 5
pipelines = ["oracle"]
time_limit_s = 40.0

[[doors]]
id = "D1"
preset = "private_home"
hinge = [-0.43, -0.025]
lock = [0.43, -0.025]
direction = "right"
state = "fully_open"

[robot]
preset = "nomad200"
x_m = { uniform = [-0.2, 0.2] }
y_m = { uniform = [-1.3, -1.1] }
yaw_deg = { uniform = [85.0, 95.0] }

[task]
door = "D1"
goal = [0.0, 1.2]
"#;

#[test]
fn an_imported_occupancy_grid_with_a_door_is_a_scenario_the_robot_passes() {
    let tmp = tempfile::tempdir().unwrap();
    let yaml = write_map(tmp.path(), false);
    let rest = tmp.path().join("doors.toml");
    std::fs::write(&rest, REST).unwrap();
    let out = tmp.path().join("home.toml");
    let import = doorsim(&[
        "import",
        "map",
        yaml.to_str().unwrap(),
        "--with",
        rest.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(import.status.success(), "{}", stderr(&import));
    let text = std::fs::read_to_string(&out).unwrap();
    // The border's top and bottom rows, its sides above and below the middle wall (two
    // each), and the middle wall either side of the cleared opening.
    assert_eq!(text.matches("[[walls]]").count(), 8, "{text}");
    assert!(
        text.contains("points = [[-3, -0.025], [-0.45, -0.025]]\nthickness_m = 0.15"),
        "{text}"
    );
    let validate = doorsim(&["validate", out.to_str().unwrap()]);
    assert!(validate.status.success(), "{}", stderr(&validate));
    assert_every_trial_passes(&out, &tmp.path().join("run"));
}

#[test]
fn a_bad_map_yaml_is_refused_with_exit_2_naming_the_key() {
    let tmp = tempfile::tempdir().unwrap();
    let yaml = write_map(tmp.path(), false);
    let text = std::fs::read_to_string(&yaml)
        .unwrap()
        .replace("0.05", "-0.05");
    std::fs::write(&yaml, text).unwrap();
    let rest = tmp.path().join("doors.toml");
    std::fs::write(&rest, REST).unwrap();
    let import = doorsim(&[
        "import",
        "map",
        yaml.to_str().unwrap(),
        "--with",
        rest.to_str().unwrap(),
    ]);
    assert_eq!(import.status.code(), Some(2));
    assert!(
        stderr(&import).contains("map.yaml: resolution"),
        "{}",
        stderr(&import)
    );
}

#[test]
fn a_gap_of_door_width_in_the_map_becomes_a_door_the_robot_passes() {
    let tmp = tempfile::tempdir().unwrap();
    let yaml = write_map(tmp.path(), true);
    let start = REST.find("[robot]").unwrap();
    let rest = format!(
        "name = \"gap_home\"\ntrials = 2\nseed = 5\npipelines = [\"oracle\"]\ntime_limit_s = 40.0\n{}",
        // A found door swings `left`, its open leaf in the robot's room: start centred.
        REST[start..]
            .replace("door = \"D1\"", "door = \"G1\"")
            .replace(
                "x_m = { uniform = [-0.2, 0.2] }",
                "x_m = { uniform = [-0.05, 0.05] }"
            )
    );
    let rest_file = tmp.path().join("rest.toml");
    std::fs::write(&rest_file, rest).unwrap();
    let out = tmp.path().join("gap.toml");
    let import = doorsim(&[
        "import",
        "map",
        yaml.to_str().unwrap(),
        "--with",
        rest_file.to_str().unwrap(),
        "--detect-doors",
        "private_home",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(import.status.success(), "{}", stderr(&import));
    let text = std::fs::read_to_string(&out).unwrap();
    assert_eq!(text.matches("[[doors]]").count(), 1, "{text}");
    assert!(
        text.contains("hinge = [-0.45, -0.025]\nlock = [0.45, -0.025]"),
        "{text}"
    );
    assert_every_trial_passes(&out, &tmp.path().join("run"));
}

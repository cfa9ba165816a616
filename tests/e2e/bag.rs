//! ROS 2 bags: written by `run --bag`, read back with the `mcap` crate and CDR.

use super::*;
use doorsim_bag::cdr;
use doorsim_bag::ros2::{LaserScanMsg, Odometry, TfMessage, Twist};

/// Each message of a bag: topic, schema name, log time (ns) and data.
fn messages(path: &Path) -> Vec<(String, String, u64, Vec<u8>)> {
    let bytes = std::fs::read(path).unwrap();
    mcap::MessageStream::new(&bytes)
        .unwrap()
        .map(|m| {
            let m = m.unwrap();
            let schema = m.channel.schema.as_ref().unwrap().name.clone();
            (m.channel.topic.clone(), schema, m.log_time, m.data.to_vec())
        })
        .collect()
}

fn laser_trial(dir: &Path, jobs: &str) -> Output {
    doorsim(&[
        "run",
        &smoke("laser_partly_open.toml"),
        "--trials",
        "2",
        "--pipeline",
        "laser",
        "--jobs",
        jobs,
        "--out",
        dir.join("out").to_str().unwrap(),
        "--bag",
        dir.join("bags").to_str().unwrap(),
        "--log-observations",
        dir.join("logs").to_str().unwrap(),
    ])
}

#[test]
fn a_bag_holds_the_trials_commands_scans_and_transforms_on_ros_topics() {
    let tmp = tempfile::tempdir().unwrap();
    let run = laser_trial(tmp.path(), "1");
    assert!(run.status.success(), "{}", stderr(&run));
    let bag = tmp.path().join("bags/laser_partly_open__laser__trial00001.mcap");
    let all = messages(&bag);
    let on = |topic: &str| all.iter().filter(move |m| m.0 == topic);
    // The commands, tick by tick, are those the observation log recorded (replayed).
    let ticks = tmp.path().join("ticks.jsonl");
    let log = tmp.path().join("logs/laser_partly_open__laser__trial00001.obslog");
    let replay = doorsim(&["replay", log.to_str().unwrap(), "--out", ticks.to_str().unwrap()]);
    assert!(replay.status.success(), "{}", stderr(&replay));
    let live: Vec<serde_json::Value> = std::fs::read_to_string(&ticks)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    let cmd_vel: Vec<Twist> = on("/cmd_vel").map(|m| cdr::decode(&m.3).unwrap()).collect();
    assert_eq!(cmd_vel.len(), live.len());
    for (twist, tick) in cmd_vel.iter().zip(&live) {
        let base = &tick["commands"]["base"];
        assert_eq!(twist.linear.x, base["v_mps"].as_f64().unwrap());
        assert_eq!(twist.angular.z, base["omega_radps"].as_f64().unwrap());
    }
    assert!(on("/cmd_vel").all(|m| m.1 == "geometry_msgs/msg/Twist"));
    // Odometry once per tick, in odom with its twist in base_link.
    let odom: Vec<Odometry> = on("/odom").map(|m| cdr::decode(&m.3).unwrap()).collect();
    assert_eq!(odom.len(), live.len());
    assert_eq!(odom[0].header.frame_id, "odom");
    assert_eq!(odom[0].child_frame_id, "base_link");
    // Scans in the laser frame, the mount latched on /tf_static.
    let scans: Vec<LaserScanMsg> = on("/scan").map(|m| cdr::decode(&m.3).unwrap()).collect();
    assert!(scans.len() > 10, "{} scans", scans.len());
    assert_eq!(scans[0].header.frame_id, "laser");
    assert!(scans[0].ranges.iter().any(|r| r.is_finite()));
    let statics: Vec<TfMessage> = on("/tf_static").map(|m| cdr::decode(&m.3).unwrap()).collect();
    assert_eq!(statics.len(), 1);
    let mount = &statics[0].transforms[0];
    assert_eq!((mount.header.frame_id.as_str(), mount.child_frame_id.as_str()), ("base_link", "laser"));
    let tf: TfMessage = cdr::decode(&on("/tf").next().unwrap().3).unwrap();
    let pairs: Vec<(&str, &str)> = tf
        .transforms
        .iter()
        .map(|t| (t.header.frame_id.as_str(), t.child_frame_id.as_str()))
        .collect();
    assert_eq!(pairs, [("map", "odom"), ("odom", "base_link")]);
    assert!(on("/ground_truth/pose").count() == live.len());
}

#[test]
fn bags_are_byte_identical_for_any_jobs() {
    let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    for (dir, jobs) in [(&a, "1"), (&b, "2")] {
        let run = laser_trial(dir.path(), jobs);
        assert!(run.status.success(), "{}", stderr(&run));
    }
    for trial in ["00000", "00001"] {
        let name = format!("bags/laser_partly_open__laser__trial{trial}.mcap");
        let (x, y) = (a.path().join(&name), b.path().join(&name));
        assert!(std::fs::read(&x).unwrap() == std::fs::read(&y).unwrap(), "{name} differs");
    }
}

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

/// Trials 0 and 1 of `laser_partly_open` run with bags and observation logs into a
/// temporary folder; the folder and trial `trial`'s bag.
fn laser_bag(trial: u64) -> (tempfile::TempDir, PathBuf) {
    let tmp = tempfile::tempdir().unwrap();
    let run = laser_trial(tmp.path(), "1");
    assert!(run.status.success(), "{}", stderr(&run));
    let name = format!("bags/laser_partly_open__laser__trial{trial:05}.mcap");
    let bag = tmp.path().join(name);
    (tmp, bag)
}

#[test]
fn a_bag_holds_the_trials_commands_scans_and_transforms_on_ros_topics() {
    let (tmp, bag) = laser_bag(1);
    let all = messages(&bag);
    let on = |topic: &'static str| all.iter().filter(move |m| m.0 == topic);
    // The commands, tick by tick, are those the observation log recorded (replayed).
    let ticks = tmp.path().join("ticks.jsonl");
    let log = tmp
        .path()
        .join("logs/laser_partly_open__laser__trial00001.obslog");
    let replay = doorsim(&[
        "replay",
        log.to_str().unwrap(),
        "--out",
        ticks.to_str().unwrap(),
    ]);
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
    let statics: Vec<TfMessage> = on("/tf_static")
        .map(|m| cdr::decode(&m.3).unwrap())
        .collect();
    assert_eq!(statics.len(), 1);
    let mount = &statics[0].transforms[0];
    assert_eq!(
        (
            mount.header.frame_id.as_str(),
            mount.child_frame_id.as_str()
        ),
        ("base_link", "laser")
    );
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
        assert!(
            std::fs::read(&x).unwrap() == std::fs::read(&y).unwrap(),
            "{name} differs"
        );
    }
}

/// `bag` rewritten as another recorder might have it: topics renamed by `rename`, other
/// QoS metadata, messages out of time order within blocks of seven, and doorsim's
/// metadata record last (or, without `keep_metadata`, left out).
fn rewrite(bag: &Path, to: &Path, rename: &[(&str, &str)], keep_metadata: bool) {
    let bytes = std::fs::read(bag).unwrap();
    let file = std::io::BufWriter::new(std::fs::File::create(to).unwrap());
    let mut out = mcap::WriteOptions::new()
        .profile("ros2")
        .create(file)
        .unwrap();
    let qos = std::collections::BTreeMap::from([(
        "offered_qos_profiles".to_string(),
        "- history: 1\n  depth: 10\n  reliability: 2\n  durability: 2".to_string(),
    )]);
    let mut channels = std::collections::BTreeMap::new();
    let mut messages: Vec<mcap::Message> = mcap::MessageStream::new(&bytes)
        .unwrap()
        .map(|m| m.unwrap())
        .collect();
    for block in messages.chunks_mut(7) {
        block.reverse();
    }
    for (i, m) in messages.iter().enumerate() {
        let topic = rename
            .iter()
            .find(|(from, _)| *from == m.channel.topic)
            .map_or(m.channel.topic.as_str(), |(_, to)| to);
        let id = *channels.entry(topic.to_string()).or_insert_with(|| {
            let schema = m.channel.schema.as_ref().unwrap();
            let sid = out
                .add_schema(&schema.name, &schema.encoding, &schema.data)
                .unwrap();
            out.add_channel(sid, topic, "cdr", &qos).unwrap()
        });
        let header = mcap::records::MessageHeader {
            channel_id: id,
            sequence: i as u32,
            log_time: m.log_time,
            publish_time: m.publish_time,
        };
        out.write_to_known_channel(&header, &m.data).unwrap();
    }
    for record in mcap::read::LinearReader::new(&bytes).unwrap() {
        if let mcap::records::Record::Metadata(meta) = record.unwrap()
            && keep_metadata
        {
            out.write_metadata(&meta).unwrap();
        }
    }
    out.finish().unwrap();
}

/// Through ROS messages headings are quaternions and stamps nanoseconds, so a bag's
/// replay agrees with the live commands to rounding (or exactly): its largest base
/// difference, from `doorsim replay`'s summary line, is at most 1e-9.
fn assert_replays_to_live(stdout: &str) {
    assert_replays_within(stdout, 1e-9);
}

/// The largest base difference `doorsim replay` reports is at most `limit` (m/s, rad/s).
fn assert_replays_within(stdout: &str, limit: f64) {
    if stdout.contains(": 0 differ from the log") {
        return;
    }
    let numbers: Vec<f64> = stdout
        .split("largest base difference ")
        .nth(1)
        .unwrap_or_else(|| panic!("no difference reported: {stdout}"))
        .split([' ', ','])
        .filter_map(|w| w.parse().ok())
        .collect();
    assert_eq!(numbers.len(), 2, "{stdout}");
    assert!(numbers.iter().all(|d| *d <= limit), "{stdout}");
}

#[test]
fn a_bag_replays_to_the_live_commands_even_renamed_and_out_of_order() {
    let (tmp, bag) = laser_bag(1);
    let replay = doorsim(&["replay", bag.to_str().unwrap()]);
    assert!(replay.status.success(), "{}", stderr(&replay));
    assert_replays_to_live(&String::from_utf8_lossy(&replay.stdout));

    let other = tmp.path().join("other.mcap");
    let rename = [
        ("/scan", "/robot/front_scan"),
        ("/odom", "/wheel/odometry"),
        ("/cmd_vel", "/robot/cmd_vel"),
    ];
    rewrite(&bag, &other, &rename, true);
    let default_topics = doorsim(&["replay", other.to_str().unwrap()]);
    assert_eq!(
        default_topics.status.code(),
        Some(2),
        "{}",
        stderr(&default_topics)
    );
    assert!(
        stderr(&default_topics).contains("/odom"),
        "{}",
        stderr(&default_topics)
    );
    let ticks = tmp.path().join("ticks.jsonl");
    let replay = doorsim(&[
        "replay",
        other.to_str().unwrap(),
        "--scan-topic",
        "/robot/front_scan",
        "--odom-topic",
        "/wheel/odometry",
        "--cmd-vel-topic",
        "/robot/cmd_vel",
        "--out",
        ticks.to_str().unwrap(),
    ]);
    assert!(replay.status.success(), "{}", stderr(&replay));
    assert_replays_to_live(&String::from_utf8_lossy(&replay.stdout));
    let live = &results(&tmp.path().join("out"))[1];
    let last = std::fs::read_to_string(&ticks).unwrap();
    let last: serde_json::Value = serde_json::from_str(last.lines().last().unwrap()).unwrap();
    assert_eq!(last["status"]["stage"], live["stage"]);
}

#[test]
fn a_bag_without_doorsim_metadata_is_refused_with_exit_2() {
    let tmp = tempfile::tempdir().unwrap();
    let bag = tmp.path().join("bare.mcap");
    let file = std::io::BufWriter::new(std::fs::File::create(&bag).unwrap());
    mcap::WriteOptions::new()
        .create(file)
        .unwrap()
        .finish()
        .unwrap();
    let replay = doorsim(&["replay", bag.to_str().unwrap()]);
    assert_eq!(replay.status.code(), Some(2));
    let err = stderr(&replay);
    assert!(
        err.contains("bare.mcap") && err.contains("metadata"),
        "{err}"
    );
    let obslog_flag = doorsim(&["replay", "x.obslog", "--scan-topic", "/s"]);
    assert_eq!(obslog_flag.status.code(), Some(2));
    assert!(stderr(&obslog_flag).contains("--scan-topic"));
}

#[test]
fn a_bag_from_another_recorder_replays_with_the_door_and_stack_of_a_scenario() {
    let tmp = tempfile::tempdir().unwrap();
    let run = laser_trial(tmp.path(), "1");
    assert!(run.status.success(), "{}", stderr(&run));
    let bag = tmp
        .path()
        .join("bags/laser_partly_open__laser__trial00000.mcap");
    let foreign = tmp.path().join("robot.mcap");
    rewrite(&bag, &foreign, &[("/scan", "/front/scan")], false);
    let bare = doorsim(&[
        "replay",
        foreign.to_str().unwrap(),
        "--scan-topic",
        "/front/scan",
    ]);
    assert_eq!(bare.status.code(), Some(2));
    assert!(stderr(&bare).contains("--scenario"), "{}", stderr(&bare));
    let replay = doorsim(&[
        "replay",
        foreign.to_str().unwrap(),
        "--scan-topic",
        "/front/scan",
        "--scenario",
        &smoke("laser_partly_open.toml"),
        "--pipeline",
        "laser",
    ]);
    assert!(replay.status.success(), "{}", stderr(&replay));
    let stdout = String::from_utf8_lossy(&replay.stdout);
    // Without doorsim's record the scan geometry is the message's float32: the replay
    // agrees with the live trial to that rounding.
    assert!(
        stdout.contains("replayed 215 ticks of laser_partly_open trial 0"),
        "{stdout}"
    );
    assert_replays_within(&stdout, 1e-4);
}

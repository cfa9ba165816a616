//! A ROS 2 bag as an observation source: the stack's control ticks rebuilt from the
//! bag's messages, so that `doorsim replay` runs a stack on it as on an `.obslog`.
//!
//! Each odometry message is a tick. Messages are taken in log-time order (the file's
//! order does not matter); at one time, transforms first, then the sensors, then the
//! odometry that makes the tick, then the command answered in it. A tick's observations
//! are the latest transforms, the scan, camera frame and joint states that arrived since
//! the previous tick, and doorsim's metadata record ([`crate::meta`]): the door, goal and
//! stack. Frames follow REP-105 by name: the odometry's `header.frame_id` and
//! `child_frame_id`, the scan's and the camera's `header.frame_id`; a transform is the
//! bag's own between the two frames, else the tf tree's path between them composed.

use crate::cdr;
use crate::meta::{BagMetadata, LaserGeometry, METADATA_KEY, METADATA_NAME, SonarGeometry};
use crate::observer::{HEAD_PAN, HEAD_TILT, frames, sonar_frame};
use crate::ros2::{
    CameraInfo, Image, JointState, LaserScanMsg, Odometry, Quaternion, Range, TfMessage, Transform,
    Twist, Vector3,
};
use doorsim_msgs::image::{DepthImage, GreyImage, Intrinsics};
use doorsim_msgs::{
    CameraFrame, Commands, HeadState, LaserScan, Observations, Pose2, Pose3, SonarReading, Twist2,
    normalize_angle,
};
use doorsim_stack::log::{LogError, LogHeader, LogRecord, LoggedCommands, ObservationSource};
use serde::de::DeserializeOwned;
use std::collections::{BTreeMap, BTreeSet, VecDeque};
use std::path::{Path, PathBuf};

/// The topics a bag's streams are read from.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Topics {
    /// `sensor_msgs/msg/LaserScan`.
    pub scan: String,
    /// `nav_msgs/msg/Odometry`: one control tick per message.
    pub odom: String,
    /// `tf2_msgs/msg/TFMessage`, dynamic.
    pub tf: String,
    /// `tf2_msgs/msg/TFMessage`, static.
    pub tf_static: String,
    /// `sensor_msgs/msg/Image`, `mono8`.
    pub image: String,
    /// `sensor_msgs/msg/Image`, `32FC1` metres.
    pub depth: String,
    /// `sensor_msgs/msg/CameraInfo`.
    pub camera_info: String,
    /// `sensor_msgs/msg/JointState` (`head_pan`, `head_tilt`).
    pub joint_states: String,
    /// `sensor_msgs/msg/Range`, one message per transducer (frames `sonar_N`).
    pub sonar: String,
    /// `geometry_msgs/msg/Twist`: the commands logged, to compare with.
    pub cmd_vel: String,
}

impl Default for Topics {
    /// The topics doorsim writes.
    fn default() -> Self {
        Self {
            scan: "/scan".into(),
            odom: "/odom".into(),
            tf: "/tf".into(),
            tf_static: "/tf_static".into(),
            image: "/camera/image_raw".into(),
            depth: "/camera/depth/image_raw".into(),
            camera_info: "/camera/camera_info".into(),
            joint_states: "/joint_states".into(),
            sonar: "/sonar".into(),
            cmd_vel: "/cmd_vel".into(),
        }
    }
}

/// Why a bag could not be read.
#[derive(Debug, thiserror::Error)]
pub enum BagReadError {
    /// The file could not be read.
    #[error("{path}: {source}")]
    Io {
        /// The bag.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// Not a readable MCAP file, or one without what a replay needs.
    #[error("{path}: {message}")]
    Format {
        /// The bag.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// A message could not be decoded.
    #[error("{path}: {topic} at {log_time_ns} ns: {message}")]
    Message {
        /// The bag.
        path: PathBuf,
        /// Its topic.
        topic: String,
        /// Its log time, nanoseconds.
        log_time_ns: u64,
        /// Why.
        message: String,
    },
}

/// A bag's ticks, ready to replay.
#[derive(Debug)]
pub struct BagSource {
    metadata: BagMetadata,
    records: VecDeque<LogRecord>,
}

impl BagSource {
    /// Reads the bag at `path`, its streams from `topics`; the door, goal, stack and
    /// sensor geometry from `given` when given (a bag from another recorder), else from
    /// the bag's `doorsim` record.
    pub fn open(
        path: &Path,
        topics: &Topics,
        given: Option<BagMetadata>,
    ) -> Result<Self, BagReadError> {
        let bytes = std::fs::read(path).map_err(|source| BagReadError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let format = |message: String| BagReadError::Format {
            path: path.to_path_buf(),
            message,
        };
        let metadata = match given {
            Some(m) => m,
            None => read_metadata(&bytes).map_err(format)?,
        };
        let mut messages = read_messages(&bytes, topics).map_err(format)?;
        // Log-time order, and at one time the order a tick happens in.
        messages.sort_by_key(|m| (m.log_time_ns, m.stream));
        let mut ticks = Ticks::new(&metadata);
        for m in &messages {
            ticks.take(m).map_err(|message| BagReadError::Message {
                path: path.to_path_buf(),
                topic: m.topic.clone(),
                log_time_ns: m.log_time_ns,
                message,
            })?;
        }
        if ticks.records.is_empty() {
            return Err(format(format!(
                "no odometry on {}: each odometry message is a control tick",
                topics.odom
            )));
        }
        Ok(Self {
            records: ticks.records.into(),
            metadata,
        })
    }

    /// doorsim's metadata record of the bag.
    pub fn metadata(&self) -> &BagMetadata {
        &self.metadata
    }

    /// Ticks left.
    pub fn len(&self) -> usize {
        self.records.len()
    }

    /// Whether no tick is left.
    pub fn is_empty(&self) -> bool {
        self.records.is_empty()
    }
}

impl ObservationSource for BagSource {
    fn header(&self) -> &LogHeader {
        &self.metadata.header
    }

    fn next_record(&mut self) -> Option<Result<LogRecord, LogError>> {
        self.records.pop_front().map(Ok)
    }

    /// A bag holds the base twist (`/cmd_vel`), not the head's or the arm's commands.
    fn logged_commands(&self) -> LoggedCommands {
        LoggedCommands::BaseOnly
    }
}

/// The streams, in the order they are taken at one log time.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
enum Stream {
    TfStatic,
    Tf,
    CameraInfo,
    Image,
    Depth,
    Scan,
    Sonar,
    JointStates,
    Odom,
    CmdVel,
}

/// One message of a stream.
struct Taken {
    stream: Stream,
    topic: String,
    log_time_ns: u64,
    data: Vec<u8>,
}

fn read_metadata(bytes: &[u8]) -> Result<BagMetadata, String> {
    let reader = mcap::read::LinearReader::new(bytes).map_err(|e| format!("not MCAP: {e}"))?;
    for record in reader {
        let record = record.map_err(|e| format!("damaged MCAP: {e}"))?;
        if let mcap::records::Record::Metadata(m) = record
            && m.name == METADATA_NAME
        {
            let json = m
                .metadata
                .get(METADATA_KEY)
                .ok_or_else(|| format!("metadata `{METADATA_NAME}` has no `{METADATA_KEY}`"))?;
            return serde_json::from_str(json)
                .map_err(|e| format!("metadata `{METADATA_NAME}`: {e}"));
        }
    }
    Err(format!(
        "no `{METADATA_NAME}` metadata record (the door, goal and stack doorsim writes \
         there): give them with --scenario FILE.toml"
    ))
}

fn read_messages(bytes: &[u8], topics: &Topics) -> Result<Vec<Taken>, String> {
    let by_topic: BTreeMap<&str, Stream> = [
        (topics.tf_static.as_str(), Stream::TfStatic),
        (topics.tf.as_str(), Stream::Tf),
        (topics.camera_info.as_str(), Stream::CameraInfo),
        (topics.image.as_str(), Stream::Image),
        (topics.depth.as_str(), Stream::Depth),
        (topics.scan.as_str(), Stream::Scan),
        (topics.sonar.as_str(), Stream::Sonar),
        (topics.joint_states.as_str(), Stream::JointStates),
        (topics.odom.as_str(), Stream::Odom),
        (topics.cmd_vel.as_str(), Stream::CmdVel),
    ]
    .into_iter()
    .collect();
    let stream = mcap::MessageStream::new(bytes).map_err(|e| format!("not MCAP: {e}"))?;
    let mut out = Vec::new();
    for m in stream {
        let m = m.map_err(|e| format!("damaged MCAP: {e}"))?;
        if let Some(&stream) = by_topic.get(m.channel.topic.as_str()) {
            out.push(Taken {
                stream,
                topic: m.channel.topic.clone(),
                log_time_ns: m.log_time,
                data: m.data.into_owned(),
            });
        }
    }
    Ok(out)
}

/// A camera frame being put together from its messages (one stamp).
#[derive(Default)]
struct PendingFrame {
    stamp_s: f64,
    frame_id: String,
    intrinsics: Option<Intrinsics>,
    grey: Option<Vec<u8>>,
    depth: Option<Vec<f32>>,
}

/// The ticks rebuilt so far and what the next one sees.
struct Ticks<'a> {
    metadata: &'a BagMetadata,
    /// Latest transforms, `parent_from_child` by (parent, child).
    transforms: BTreeMap<(String, String), Transform>,
    /// The latest scan and its frame.
    scan: Option<(LaserScan, String)>,
    frame: Option<PendingFrame>,
    head: Option<HeadState>,
    /// Each transducer's latest range (metres) and firing time (seconds), by index.
    sonar: BTreeMap<usize, (f64, f64)>,
    /// Whether a transducer fired since the previous tick.
    sonar_fired: bool,
    records: Vec<LogRecord>,
}

fn decoded<T: DeserializeOwned>(m: &Taken) -> Result<T, String> {
    cdr::decode(&m.data).map_err(|e| e.to_string())
}

impl<'a> Ticks<'a> {
    fn new(metadata: &'a BagMetadata) -> Self {
        Self {
            metadata,
            transforms: BTreeMap::new(),
            scan: None,
            frame: None,
            head: None,
            sonar: BTreeMap::new(),
            sonar_fired: false,
            records: Vec::new(),
        }
    }

    fn take(&mut self, m: &Taken) -> Result<(), String> {
        match m.stream {
            Stream::TfStatic | Stream::Tf => {
                let tf: TfMessage = decoded(m)?;
                for t in tf.transforms {
                    let key = (t.header.frame_id, t.child_frame_id);
                    self.transforms.insert(key, t.transform);
                }
            }
            Stream::CameraInfo => {
                let info: CameraInfo = decoded(m)?;
                self.frame_at(info.header.stamp.as_seconds(), &info.header.frame_id)
                    .intrinsics = Some(intrinsics(&info));
            }
            Stream::Image => self.image(decoded(m)?, false)?,
            Stream::Depth => self.image(decoded(m)?, true)?,
            Stream::Scan => {
                let msg: LaserScanMsg = decoded(m)?;
                let frame_id = msg.header.frame_id.clone();
                self.scan = Some((self.laser_scan(msg), frame_id));
            }
            Stream::JointStates => self.joints(decoded(m)?),
            Stream::Sonar => self.range(decoded(m)?)?,
            Stream::Odom => self.tick(decoded(m)?),
            Stream::CmdVel => {
                let twist: Twist = decoded(m)?;
                if let Some(last) = self.records.last_mut() {
                    last.commands.base = Twist2 {
                        v_mps: twist.linear.x,
                        omega_radps: twist.angular.z,
                    };
                }
            }
        }
        Ok(())
    }

    /// The pending frame of `stamp_s`, a new one when the stamp changed.
    fn frame_at(&mut self, stamp_s: f64, frame_id: &str) -> &mut PendingFrame {
        let stale = self.frame.as_ref().is_some_and(|f| f.stamp_s != stamp_s);
        if stale {
            self.frame = None;
        }
        self.frame.get_or_insert_with(|| PendingFrame {
            stamp_s,
            frame_id: frame_id.to_string(),
            ..PendingFrame::default()
        })
    }

    fn image(&mut self, image: Image, depth: bool) -> Result<(), String> {
        let expected = if depth { "32FC1" } else { "mono8" };
        if image.encoding != expected || image.is_bigendian != 0 {
            return Err(format!(
                "encoding {} (big-endian {}), expected little-endian {expected}",
                image.encoding, image.is_bigendian
            ));
        }
        let frame = self.frame_at(image.header.stamp.as_seconds(), &image.header.frame_id);
        if depth {
            let depth_m = image
                .data
                .chunks_exact(4)
                .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
                .collect();
            frame.depth = Some(depth_m);
        } else {
            frame.grey = Some(image.data);
        }
        Ok(())
    }

    fn range(&mut self, range: Range) -> Result<(), String> {
        let index = range
            .header
            .frame_id
            .strip_prefix("sonar_")
            .and_then(|i| i.parse::<usize>().ok())
            .ok_or_else(|| format!("frame `{}` is not sonar_N", range.header.frame_id))?;
        let stamp_s = range.header.stamp.as_seconds();
        self.sonar.insert(index, (f64::from(range.range), stamp_s));
        self.sonar_fired = true;
        Ok(())
    }

    /// The ring's reading if a transducer fired since the previous tick: the geometry of
    /// the metadata (or, without it, the mounts on `/tf` and a 25° cone), the latest
    /// range of each transducer.
    fn sonar_reading(&mut self, base: &str) -> Option<SonarReading> {
        if !std::mem::take(&mut self.sonar_fired) {
            return None;
        }
        let geometry = self.metadata.sonar.clone().unwrap_or_else(|| {
            let count = self.sonar.keys().next_back().map_or(0, |i| i + 1);
            SonarGeometry {
                base_from_sonar: (0..count)
                    .map(|i| {
                        self.lookup(base, &sonar_frame(i))
                            .as_ref()
                            .map_or(Pose2::IDENTITY, planar)
                    })
                    .collect(),
                beam_cone_rad: 25f64.to_radians(),
                range_min_m: 0.0,
                range_max_m: f64::INFINITY,
            }
        });
        let n = geometry.base_from_sonar.len();
        let latest = |i: usize| self.sonar.get(&i).copied();
        Some(SonarReading {
            stamp_s: self.sonar.values().map(|(_, t)| *t).fold(0.0, f64::max),
            ranges_m: (0..n)
                .map(|i| latest(i).map_or(f64::INFINITY, |r| r.0))
                .collect(),
            stamps_s: (0..n).map(|i| latest(i).map(|r| r.1)).collect(),
            base_from_sonar: geometry.base_from_sonar,
            beam_cone_rad: geometry.beam_cone_rad,
            range_min_m: geometry.range_min_m,
            range_max_m: geometry.range_max_m,
        })
    }

    fn joints(&mut self, joints: JointState) {
        let at = |name: &str| {
            let i = joints.name.iter().position(|n| n == name)?;
            joints.position.get(i).copied()
        };
        if let (Some(pan_rad), Some(tilt_rad)) = (at(HEAD_PAN), at(HEAD_TILT)) {
            self.head = Some(HeadState { pan_rad, tilt_rad });
        }
    }

    /// The scan in doorsim's terms, with the f64 geometry of the metadata when the
    /// message's float32 fields are it rounded.
    fn laser_scan(&self, msg: LaserScanMsg) -> LaserScan {
        let exact = self
            .metadata
            .laser
            .filter(|g| g.matches(msg.angle_min, msg.angle_increment))
            .unwrap_or(LaserGeometry {
                angle_min: f64::from(msg.angle_min),
                angle_increment: f64::from(msg.angle_increment),
                range_min: f64::from(msg.range_min),
                range_max: f64::from(msg.range_max),
            });
        LaserScan {
            stamp_s: msg.header.stamp.as_seconds(),
            angle_min: exact.angle_min,
            angle_increment: exact.angle_increment,
            range_min: exact.range_min,
            range_max: exact.range_max,
            ranges: msg.ranges,
            labels: Vec::new(),
        }
    }

    fn lookup(&self, parent: &str, child: &str) -> Option<Transform> {
        lookup(&self.transforms, parent, child)
    }

    /// One control tick at this odometry message.
    fn tick(&mut self, odom: Odometry) {
        let base = odom.child_frame_id.clone();
        let map_from_odom = self
            .lookup(frames::MAP, &odom.header.frame_id)
            .as_ref()
            .map_or(Pose2::IDENTITY, planar);
        let (scan, laser_frame) = match self.scan.take() {
            Some((scan, frame)) => (Some(scan), frame),
            None => (None, frames::LASER.to_string()),
        };
        let base_from_laser = self
            .lookup(&base, &laser_frame)
            .as_ref()
            .map_or(Pose2::IDENTITY, planar);
        let camera = self.frame.take().and_then(|f| self.camera_frame(&base, f));
        let sonar = self.sonar_reading(&base);
        let p = &odom.pose.pose;
        let observations = Observations {
            stamp_s: odom.header.stamp.as_seconds(),
            odom_from_base: Pose2::new(p.position.x, p.position.y, yaw(&p.orientation)),
            map_from_odom,
            scan,
            base_from_laser,
            camera,
            sonar,
            head: self.head,
            arm: None,
            door: self.metadata.door.clone(),
            goal_in_map: self.metadata.goal_in_map,
            truth: None,
        };
        self.records.push(LogRecord {
            observations,
            commands: Commands::default(),
        });
    }

    fn camera_frame(&self, base: &str, f: PendingFrame) -> Option<CameraFrame> {
        let intrinsics = f.intrinsics?;
        let mount = self.lookup(base, &f.frame_id)?;
        let grey = f.grey.map(|grey| GreyImage {
            stamp_s: f.stamp_s,
            intrinsics,
            grey,
        });
        let depth = f.depth.map(|depth_m| DepthImage {
            stamp_s: f.stamp_s,
            intrinsics,
            depth_m,
        });
        Some(CameraFrame {
            stamp_s: f.stamp_s,
            intrinsics,
            base_from_optical: pose3(&mount),
            grey,
            depth,
            right: None,
            colour: None,
        })
    }
}

/// `parent_from_child` in `transforms` (tf edges by (parent, child)): the bag's own
/// transform between the two when it has one (so a doorsim bag's mounts are taken as
/// written), else the transforms along the path between them in the tf tree composed,
/// each taken either way, breadth first.
fn lookup(
    transforms: &BTreeMap<(String, String), Transform>,
    parent: &str,
    child: &str,
) -> Option<Transform> {
    if let Some(t) = transforms.get(&(parent.to_string(), child.to_string())) {
        return Some(*t);
    }
    let mut seen = BTreeSet::from([parent.to_string()]);
    let mut queue = VecDeque::from([(parent.to_string(), Rigid::IDENTITY)]);
    while let Some((frame, parent_from_frame)) = queue.pop_front() {
        if frame == child {
            return Some(parent_from_frame.transform());
        }
        for ((a, b), edge) in transforms {
            let step = if *a == frame {
                Some((b, Rigid::of(edge)))
            } else if *b == frame {
                Some((a, Rigid::of(edge).inverse()))
            } else {
                None
            };
            if let Some((next, frame_from_next)) = step
                && seen.insert(next.clone())
            {
                queue.push_back((next.clone(), parent_from_frame.then(frame_from_next)));
            }
        }
    }
    None
}

/// A rigid transform for composing tf edges: rotation, then translation (metres).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Rigid {
    rotation: glam::DQuat,
    translation: glam::DVec3,
}

impl Rigid {
    const IDENTITY: Self = Self {
        rotation: glam::DQuat::IDENTITY,
        translation: glam::DVec3::ZERO,
    };

    fn of(t: &Transform) -> Self {
        let v = t.translation;
        Self {
            rotation: quat(&t.rotation),
            translation: glam::DVec3::new(v.x, v.y, v.z),
        }
    }

    fn inverse(self) -> Self {
        let rotation = self.rotation.inverse();
        Self {
            rotation,
            translation: -(rotation * self.translation),
        }
    }

    /// `a_from_c` of `self` = `a_from_b` and `b_from_c`.
    fn then(self, b_from_c: Self) -> Self {
        Self {
            rotation: self.rotation * b_from_c.rotation,
            translation: self.translation + self.rotation * b_from_c.translation,
        }
    }

    fn transform(self) -> Transform {
        let q = self.rotation.normalize();
        let v = self.translation;
        Transform {
            translation: Vector3 {
                x: v.x,
                y: v.y,
                z: v.z,
            },
            rotation: Quaternion {
                x: q.x,
                y: q.y,
                z: q.z,
                w: q.w,
            },
        }
    }
}

/// The heading of a rotation about +z, radians.
fn yaw(q: &Quaternion) -> f64 {
    normalize_angle(2.0 * q.z.atan2(q.w))
}

/// A transform flattened onto the floor: x, y and the heading.
fn planar(t: &Transform) -> Pose2 {
    let m = glam::DMat3::from_quat(quat(&t.rotation));
    let forward = m.x_axis;
    Pose2::new(t.translation.x, t.translation.y, forward.y.atan2(forward.x))
}

fn quat(q: &Quaternion) -> glam::DQuat {
    glam::DQuat::from_xyzw(q.x, q.y, q.z, q.w).normalize()
}

/// A ROS transform as doorsim's row-major 3D pose.
fn pose3(t: &Transform) -> Pose3 {
    let m = glam::DMat3::from_quat(quat(&t.rotation)).transpose();
    let Vector3 { x, y, z } = t.translation;
    Pose3 {
        rotation: m.to_cols_array_2d(),
        translation_m: [x, y, z],
    }
}

fn intrinsics(info: &CameraInfo) -> Intrinsics {
    Intrinsics {
        fx: info.k[0],
        fy: info.k[4],
        cx: info.k[2],
        cy: info.k[5],
        width: info.width,
        height: info.height,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ros2::{Header, TransformStamped};
    use std::f64::consts::FRAC_PI_2;

    fn edge(parent: &str, child: &str, xyz: [f64; 3], yaw_rad: f64) -> TransformStamped {
        let (s, c) = (0.5 * yaw_rad).sin_cos();
        TransformStamped {
            header: Header::new(0.0, parent),
            child_frame_id: child.into(),
            transform: Transform {
                translation: Vector3 {
                    x: xyz[0],
                    y: xyz[1],
                    z: xyz[2],
                },
                rotation: Quaternion {
                    x: 0.0,
                    y: 0.0,
                    z: s,
                    w: c,
                },
            },
        }
    }

    fn tree(edges: Vec<TransformStamped>) -> BTreeMap<(String, String), Transform> {
        edges
            .into_iter()
            .map(|t| ((t.header.frame_id, t.child_frame_id), t.transform))
            .collect()
    }

    /// A TurtleBot-like tree: base_footprint → base_link (up 0.1 m) → base_scan (0.2 m
    /// ahead, turned 90°), and an unrelated branch.
    #[test]
    fn a_mount_two_edges_down_the_tf_tree_is_composed_either_way() {
        let transforms = tree(vec![
            edge("base_footprint", "base_link", [0.0, 0.0, 0.1], 0.0),
            edge("base_link", "base_scan", [0.2, 0.0, 0.05], FRAC_PI_2),
            edge("base_link", "wheel_left", [0.0, 0.15, 0.0], 0.0),
        ]);
        let down = lookup(&transforms, "base_footprint", "base_scan").unwrap();
        let p = planar(&down);
        assert!((p.x - 0.2).abs() < 1e-12 && p.y.abs() < 1e-12, "{p:?}");
        assert!((p.theta - FRAC_PI_2).abs() < 1e-12);
        assert!((down.translation.z - 0.15).abs() < 1e-12);
        // Up the tree: the footprint seen from the scanner.
        let up = planar(&lookup(&transforms, "base_scan", "base_footprint").unwrap());
        assert!((up.theta + FRAC_PI_2).abs() < 1e-12);
        assert!((up.x).abs() < 1e-12 && (up.y - 0.2).abs() < 1e-12, "{up:?}");
        assert!(lookup(&transforms, "base_footprint", "camera").is_none());
    }
}

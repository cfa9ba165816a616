//! A trial as a ROS 2 bag: what the stack saw and asked for, on the topics and frames a
//! ROS 2 robot uses (REP-105 `map` → `odom` → `base_link` → sensors), plus ground truth on
//! its own topics.
//!
//! | topic | type | frame |
//! |---|---|---|
//! | `/tf` | `tf2_msgs/msg/TFMessage` | `map`→`odom`, `odom`→`base_link`, `base_link`→`camera_optical_frame` |
//! | `/tf_static` | `tf2_msgs/msg/TFMessage` | `base_link`→`laser` (latched) |
//! | `/odom` | `nav_msgs/msg/Odometry` | `odom`, twist in `base_link` |
//! | `/scan` | `sensor_msgs/msg/LaserScan` | `laser` |
//! | `/camera/image_raw` | `sensor_msgs/msg/Image` (`mono8`) | `camera_optical_frame` |
//! | `/camera/depth/image_raw` | `sensor_msgs/msg/Image` (`32FC1`, metres) | `camera_optical_frame` |
//! | `/camera/camera_info` | `sensor_msgs/msg/CameraInfo` (nominal intrinsics) | `camera_optical_frame` |
//! | `/sonar` | `sensor_msgs/msg/Range`, one per transducer fired | `sonar_0` … `sonar_15` (mounts on `/tf_static`) |
//! | `/joint_states` | `sensor_msgs/msg/JointState` (`head_pan`, `head_tilt`, radians) | — |
//! | `/cmd_vel` | `geometry_msgs/msg/Twist` | `base_link` |
//! | `/ground_truth/pose` | `geometry_msgs/msg/PoseStamped` (true `map_from_base`) | `map` |
//! | `/ground_truth/door_angle` | `std_msgs/msg/Float64` (radians) | — |
//!
//! The bag's clock is simulated time from 0 s at the trial start. An MCAP metadata record
//! `doorsim` ([`crate::meta::BagMetadata`]) holds what ROS messages do not: the stack that
//! ran, the door-database entry, the goal and the sensors' geometry in f64.

use crate::meta::{BagMetadata, LaserGeometry, SonarGeometry};
use crate::ros2::{
    CameraInfo, Float64, Header, Image, JointState, LaserScanMsg, Odometry, Pose, PoseStamped,
    PoseWithCovariance, Quaternion, Range, TfMessage, Transform, TransformStamped, Twist,
    TwistWithCovariance, Vector3,
};
use crate::writer::{BagError, BagWriter};
use doorsim_msgs::image::Intrinsics;
use doorsim_msgs::{
    CameraFrame, HeadState, LaserScan, Observations, Pose2, Pose3, SonarReading, Twist2,
};
use doorsim_runner::{ObserverError, SceneView, TickView, Trial, TrialObserver, TrialResult};
use doorsim_stack::RobotStack;
use doorsim_stack::log::LogHeader;
use std::path::{Path, PathBuf};

/// REP-105 frame names.
pub mod frames {
    /// The map.
    pub const MAP: &str = "map";
    /// Wheel odometry's origin.
    pub const ODOM: &str = "odom";
    /// The robot's base.
    pub const BASE: &str = "base_link";
    /// The LiDAR.
    pub const LASER: &str = "laser";
    /// The camera's optical frame (z forward, x right, y down).
    pub const CAMERA: &str = "camera_optical_frame";
}

/// The bag file of a trial: `SCENARIO__PIPELINE__trialNNNNN.mcap` in `dir`.
pub fn bag_path(dir: &Path, scenario: &str, pipeline: &str, trial: u64) -> PathBuf {
    dir.join(format!("{scenario}__{pipeline}__trial{trial:05}.mcap"))
}

/// Writes one trial's bag as it runs.
pub struct TrialBagger {
    bag: BagWriter,
    /// The first write error; later ticks are not written.
    error: Option<BagError>,
    /// The previous tick's time (seconds) and `odom_from_base`, for the odometry twist.
    previous: Option<(f64, Pose2)>,
    wrote_static: bool,
    /// The stack that runs, as an observation log's header has it.
    header: LogHeader,
    /// Filled from the first tick and the first scan; written when the bag closes.
    metadata: Option<BagMetadata>,
    /// When each sonar transducer's range last went into the bag, seconds.
    sonar_written: Vec<Option<f64>>,
}

impl TrialBagger {
    /// Starts the bag of `trial` at `path` (its folder is created).
    pub fn create(path: &Path, trial: &Trial<'_>) -> Result<Self, BagError> {
        let (scenario, _, index, seed) = trial.identity();
        let header = LogHeader {
            scenario: scenario.name.clone(),
            trial: index,
            seed,
            stack: trial.stack_config().clone(),
        };
        Self::with_header(path, header)
    }

    /// Starts a bag at `path` for the stack `header` describes (its folder is created).
    pub fn with_header(path: &Path, header: LogHeader) -> Result<Self, BagError> {
        if let Some(dir) = path.parent() {
            std::fs::create_dir_all(dir).map_err(|source| BagError::Io {
                path: dir.to_path_buf(),
                source,
            })?;
        }
        Ok(Self {
            bag: BagWriter::create(path)?,
            error: None,
            previous: None,
            wrote_static: false,
            header,
            metadata: None,
            sonar_written: Vec::new(),
        })
    }

    /// Notes what the metadata record needs from this tick.
    fn note_metadata(&mut self, obs: &Observations) {
        let metadata = self.metadata.get_or_insert_with(|| BagMetadata {
            header: self.header.clone(),
            door: obs.door.clone(),
            goal_in_map: obs.goal_in_map,
            laser: None,
            sonar: None,
        });
        if metadata.laser.is_none() {
            metadata.laser = obs.scan.as_ref().map(LaserGeometry::of);
        }
    }

    /// `/sonar`: a `Range` per transducer that fired since the previous reading (two
    /// groups may fire between ticks), the ring's mounts on `/tf_static` with the first.
    fn write_sonar(&mut self, reading: &SonarReading) -> Result<(), BagError> {
        let first = self.metadata.as_ref().is_some_and(|m| m.sonar.is_none());
        if first {
            if let Some(m) = self.metadata.as_mut() {
                m.sonar = Some(SonarGeometry::of(reading));
            }
            let t = reading.stamp_s;
            let mounts = (reading.base_from_sonar.iter().enumerate())
                .map(|(i, mount)| stamped(t, frames::BASE, &sonar_frame(i), *mount))
                .collect();
            self.bag.write("/tf_static", t, &tf(mounts))?;
        }
        self.sonar_written.resize(reading.ranges_m.len(), None);
        let fired = reading.ranges_m.iter().zip(&reading.stamps_s);
        for (i, (range, stamp)) in fired.enumerate() {
            let Some(stamp) = *stamp else { continue };
            if self.sonar_written[i] == Some(stamp) {
                continue;
            }
            self.sonar_written[i] = Some(stamp);
            let msg = Range {
                header: Header::new(stamp, &sonar_frame(i)),
                radiation_type: 0,
                field_of_view: reading.beam_cone_rad as f32,
                min_range: reading.range_min_m as f32,
                max_range: reading.range_max_m as f32,
                range: *range as f32,
            };
            self.bag.write("/sonar", stamp, &msg)?;
        }
        Ok(())
    }

    fn write_tick(&mut self, view: &TickView<'_>) -> Result<(), BagError> {
        let obs = view.observations;
        let t = obs.stamp_s;
        self.note_metadata(obs);
        if !self.wrote_static {
            self.wrote_static = true;
            let laser = stamped(t, frames::BASE, frames::LASER, obs.base_from_laser);
            self.bag.write("/tf_static", t, &tf(vec![laser]))?;
        }
        let map_odom = stamped(t, frames::MAP, frames::ODOM, obs.map_from_odom);
        let odom_base = stamped(t, frames::ODOM, frames::BASE, obs.odom_from_base);
        self.bag.write("/tf", t, &tf(vec![map_odom, odom_base]))?;
        let odom = self.odometry(obs);
        self.bag.write("/odom", t, &odom)?;
        if let Some(scan) = &obs.scan {
            self.bag.write("/scan", scan.stamp_s, &laser_scan(scan))?;
        }
        if let Some(frame) = &obs.camera {
            self.write_camera(frame)?;
        }
        if let Some(reading) = &obs.sonar {
            self.write_sonar(reading)?;
        }
        if let Some(head) = obs.head {
            self.bag.write("/joint_states", t, &joint_states(t, head))?;
        }
        self.bag.write("/cmd_vel", t, &twist(view.commands.base))?;
        let truth = PoseStamped {
            header: Header::new(view.time_s, frames::MAP),
            pose: pose(view.map_from_base),
        };
        self.bag.write("/ground_truth/pose", view.time_s, &truth)?;
        let angle = Float64 {
            data: view.door_angle_rad,
        };
        self.bag
            .write("/ground_truth/door_angle", view.time_s, &angle)
    }

    /// `/odom`: the pose, and the twist from the change since the previous tick.
    fn odometry(&mut self, obs: &Observations) -> Odometry {
        let now = (obs.stamp_s, obs.odom_from_base);
        let velocity = match self.previous.replace(now) {
            Some((t0, p0)) if obs.stamp_s > t0 => {
                let d = p0.inverse() * obs.odom_from_base;
                let dt = obs.stamp_s - t0;
                Twist2 {
                    v_mps: d.x / dt,
                    omega_radps: d.theta / dt,
                }
            }
            _ => Twist2::default(),
        };
        Odometry {
            header: Header::new(obs.stamp_s, frames::ODOM),
            child_frame_id: frames::BASE.into(),
            pose: PoseWithCovariance {
                pose: pose(obs.odom_from_base),
                ..PoseWithCovariance::default()
            },
            twist: TwistWithCovariance {
                twist: twist(velocity),
                ..TwistWithCovariance::default()
            },
        }
    }

    fn write_camera(&mut self, frame: &CameraFrame) -> Result<(), BagError> {
        let t = frame.stamp_s;
        let mount = TransformStamped {
            header: Header::new(t, frames::BASE),
            child_frame_id: frames::CAMERA.into(),
            transform: transform3(&frame.base_from_optical),
        };
        self.bag.write("/tf", t, &tf(vec![mount]))?;
        self.bag
            .write("/camera/camera_info", t, &camera_info(t, &frame.intrinsics))?;
        if let Some(grey) = &frame.grey {
            let image = image(t, &grey.intrinsics, "mono8", 1, grey.grey.clone());
            self.bag.write("/camera/image_raw", t, &image)?;
        }
        if let Some(depth) = &frame.depth {
            let data = depth.depth_m.iter().flat_map(|d| d.to_le_bytes()).collect();
            let image = image(t, &depth.intrinsics, "32FC1", 4, data);
            self.bag.write("/camera/depth/image_raw", t, &image)?;
        }
        Ok(())
    }
}

impl TrialObserver for TrialBagger {
    fn scene(&mut self, _scene: &SceneView<'_>) {}

    fn tick(&mut self, view: &TickView<'_>, _stack: &dyn RobotStack) {
        if self.error.is_none()
            && let Err(e) = self.write_tick(view)
        {
            self.error = Some(e);
        }
    }

    fn finish(mut self: Box<Self>, _result: &TrialResult) -> Result<PathBuf, ObserverError> {
        if let Some(e) = self.error.take() {
            return Err(Box::new(e));
        }
        let mut this = *self;
        if let Some(metadata) = &this.metadata {
            this.bag.write_metadata(metadata)?;
        }
        this.bag.finish().map_err(|e| Box::new(e) as ObserverError)
    }
}

/// The head's joints as `head_pan`, `head_tilt` (radians).
fn joint_states(t: f64, head: HeadState) -> JointState {
    JointState {
        header: Header::new(t, ""),
        name: vec![HEAD_PAN.into(), HEAD_TILT.into()],
        position: vec![head.pan_rad, head.tilt_rad],
        ..JointState::default()
    }
}

/// The frame of sonar transducer `index`.
pub fn sonar_frame(index: usize) -> String {
    format!("sonar_{index}")
}

/// The head's pan joint's name on `/joint_states`.
pub const HEAD_PAN: &str = "head_pan";
/// The head's tilt joint's name on `/joint_states`.
pub const HEAD_TILT: &str = "head_tilt";

fn tf(transforms: Vec<TransformStamped>) -> TfMessage {
    TfMessage { transforms }
}

/// `parent_from_child` at `t` seconds.
fn stamped(t: f64, parent: &str, child: &str, parent_from_child: Pose2) -> TransformStamped {
    let p = pose(parent_from_child);
    TransformStamped {
        header: Header::new(t, parent),
        child_frame_id: child.into(),
        transform: Transform {
            translation: p.position,
            rotation: p.orientation,
        },
    }
}

/// A planar pose (metres, radians) on the floor (z = 0), turned about +z.
pub fn pose(p: Pose2) -> Pose {
    let (s, c) = (0.5 * p.theta).sin_cos();
    Pose {
        position: Vector3 {
            x: p.x,
            y: p.y,
            z: 0.0,
        },
        orientation: Quaternion {
            x: 0.0,
            y: 0.0,
            z: s,
            w: c,
        },
    }
}

/// A 3D transform (row-major rotation, metres) as a ROS transform.
pub fn transform3(p: &Pose3) -> Transform {
    let rows = p.rotation;
    let m = glam::DMat3::from_cols_array_2d(&rows).transpose();
    let q = glam::DQuat::from_mat3(&m).normalize();
    let [x, y, z] = p.translation_m;
    Transform {
        translation: Vector3 { x, y, z },
        rotation: Quaternion {
            x: q.x,
            y: q.y,
            z: q.z,
            w: q.w,
        },
    }
}

/// A base twist (m/s forward, rad/s counter-clockwise).
fn twist(t: Twist2) -> Twist {
    Twist {
        linear: Vector3 {
            x: t.v_mps,
            ..Vector3::default()
        },
        angular: Vector3 {
            z: t.omega_radps,
            ..Vector3::default()
        },
    }
}

/// The scan as `sensor_msgs/LaserScan` (REP-117 infinities kept).
pub fn laser_scan(s: &LaserScan) -> LaserScanMsg {
    LaserScanMsg {
        header: Header::new(s.stamp_s, frames::LASER),
        angle_min: s.angle_min as f32,
        angle_max: s.angle_max() as f32,
        angle_increment: s.angle_increment as f32,
        time_increment: 0.0,
        scan_time: 0.0,
        range_min: s.range_min as f32,
        range_max: s.range_max as f32,
        ranges: s.ranges.clone(),
        intensities: Vec::new(),
    }
}

fn image(t: f64, k: &Intrinsics, encoding: &str, bytes_per_pixel: u32, data: Vec<u8>) -> Image {
    Image {
        header: Header::new(t, frames::CAMERA),
        height: k.height,
        width: k.width,
        encoding: encoding.into(),
        is_bigendian: 0,
        step: k.width * bytes_per_pixel,
        data,
    }
}

/// The nominal intrinsics as `sensor_msgs/CameraInfo` (pinhole, no distortion).
pub fn camera_info(t: f64, k: &Intrinsics) -> CameraInfo {
    CameraInfo {
        header: Header::new(t, frames::CAMERA),
        height: k.height,
        width: k.width,
        distortion_model: "plumb_bob".into(),
        d: vec![0.0; 5],
        k: [k.fx, 0.0, k.cx, 0.0, k.fy, k.cy, 0.0, 0.0, 1.0],
        r: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
        p: [
            k.fx, 0.0, k.cx, 0.0, 0.0, k.fy, k.cy, 0.0, 0.0, 0.0, 1.0, 0.0,
        ],
        binning_x: 0,
        binning_y: 0,
        roi: Default::default(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_planar_pose_turns_about_z_by_half_angle_quaternion() {
        let p = pose(Pose2::new(1.0, -2.0, std::f64::consts::FRAC_PI_2));
        let h = std::f64::consts::FRAC_1_SQRT_2;
        assert_eq!((p.position.x, p.position.y, p.position.z), (1.0, -2.0, 0.0));
        assert!((p.orientation.z - h).abs() < 1e-12 && (p.orientation.w - h).abs() < 1e-12);
    }

    #[test]
    fn an_optical_frame_looking_along_base_x_is_the_ros_optical_rotation() {
        // Optical z forward (base x), x right (base −y), y down (base −z): columns.
        let optical = Pose3 {
            rotation: [[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]],
            translation_m: [0.1, 0.0, 1.2],
        };
        let t = transform3(&optical);
        // The well-known base_link → optical quaternion (−0.5, 0.5, −0.5, 0.5), up to sign.
        let q = [t.rotation.x, t.rotation.y, t.rotation.z, t.rotation.w];
        let sign = q[3].signum();
        let expected = [-0.5, 0.5, -0.5, 0.5];
        for (a, b) in q.iter().zip(expected) {
            assert!((a * sign - b).abs() < 1e-12, "{q:?}");
        }
        assert_eq!(t.translation.z, 1.2);
    }

    #[test]
    fn camera_info_carries_the_intrinsic_and_projection_matrices() {
        let k = Intrinsics::LENS_6MM;
        let info = camera_info(0.0, &k);
        assert_eq!(info.k[0], k.fx);
        assert_eq!(info.k[2], k.cx);
        assert_eq!(info.p[6], k.cy);
        assert_eq!((info.width, info.height), (k.width, k.height));
    }
}

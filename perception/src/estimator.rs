//! The estimator interface.

pub use doorsim_msgs::GroundTruth;
use doorsim_msgs::draw::Canvas;
use doorsim_msgs::{CameraFrame, DoorEntry, DoorKeypoints, LaserScan, Pose2};
use serde::{Deserialize, Serialize};

/// Everything an estimator may look at in one tick.
#[derive(Debug, Clone, Copy)]
pub struct EstimatorInput<'a> {
    /// Time of this tick, seconds.
    pub stamp_s: f64,
    /// The door-database entry of the door to pass (seed 000 §2).
    pub door: &'a DoorEntry,
    /// Where the robot believes it is: localisation composed with odometry, `map_from_base`.
    pub believed_map_from_base: Pose2,
    /// Wheel odometry since the start, `odom_from_base` (metres, radians).
    pub odom_from_base: Pose2,
    /// Localisation, `map_from_odom` (`believed_map_from_base = map_from_odom · odom_from_base`).
    pub map_from_odom: Pose2,
    /// The LiDAR scan that arrived since the previous call, if one did (estimators keep
    /// what they need of older ones).
    pub scan: Option<&'a LaserScan>,
    /// The LiDAR mount, `base_from_laser`.
    pub base_from_laser: Pose2,
    /// The camera frame that arrived since the previous call, if one did.
    pub camera: Option<&'a CameraFrame>,
    /// Ground truth, in simulation only.
    pub truth: Option<&'a GroundTruth>,
}

/// A door estimate relative to the robot.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DoorEstimate {
    /// Time of the data it was computed from, seconds.
    pub stamp_s: f64,
    /// Pose of the base in the door frame (origin at the hinge, +x to the lock, +y the
    /// baseline's left normal).
    pub door_from_base: Pose2,
    /// Opening angle, radians, ≥ 0 towards the inside.
    pub opening_angle_rad: f64,
    /// Hinge, lock and corner in the base frame, metres.
    pub keypoints_in_base: DoorKeypoints,
}

/// Why an estimator has no estimate.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize, thiserror::Error)]
#[serde(rename_all = "snake_case")]
pub enum NotFound {
    /// The estimator needs ground truth and none was given.
    #[error("no ground truth given")]
    NoGroundTruth,
    /// The estimator needs a scan and none has arrived.
    #[error("no scan yet")]
    NoScan,
    /// The estimator needs a depth image and none has arrived.
    #[error("no depth image yet")]
    NoDepthImage,
}

/// A door estimator: one call per control tick.
pub trait DoorEstimator {
    /// Short name, as in `--pipeline`.
    fn name(&self) -> &'static str;

    /// The door estimate for this tick, or why there is none.
    fn estimate(&mut self, input: &EstimatorInput<'_>) -> Result<DoorEstimate, NotFound>;

    /// Hands what this estimator wants seen in a recording (detections, fitted lines,
    /// hypotheses) to `canvas`; called after [`Self::estimate`], only when recording.
    fn draw(&self, _canvas: &mut dyn Canvas) {}
}

impl DoorEstimate {
    /// The estimate for a robot at `map_from_base` in front of `door` opened by `opening_angle_rad`.
    pub fn from_map_pose(
        stamp_s: f64,
        door: &DoorEntry,
        map_from_base: Pose2,
        opening_angle_rad: f64,
    ) -> Self {
        let base_from_map = map_from_base.inverse();
        Self {
            stamp_s,
            door_from_base: door.map_from_door().inverse() * map_from_base,
            opening_angle_rad,
            keypoints_in_base: door
                .keypoints_in_map(opening_angle_rad)
                .transformed(&base_from_map),
        }
    }
}

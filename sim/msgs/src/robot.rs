//! What a robot stack sees and what it asks for, once per control tick.
//!
//! [`Observations`] carry everything a stack may read — time, wheel odometry,
//! localisation, the newest LiDAR scan and camera frame when they are new, the head's and
//! arm's joint state, the door-database entry, and ground truth in simulation only (the
//! oracle alone reads it). [`Commands`] carry everything it may ask for — a base twist,
//! head pan/tilt targets, an arm command. Both are plain serde data, so a stack runs the
//! same on the simulator, on a real robot and on a replayed log.

use crate::image::{ColourImage, DepthImage, GreyImage, Intrinsics};
use crate::{DoorEntry, DoorTruth, LaserScan, Point2, Pose2, SonarReading, Twist2};
use serde::{Deserialize, Serialize};

/// A rigid 3D transform `a_from_b`: `a_from_b.transform_point(p_in_b) = p_in_a`.
///
/// REP-103 axes in body frames (x forward, y left, z up); camera optical frames are
/// z forward, x right, y down. Translation in metres; `rotation` is row-major.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Pose3 {
    /// Rotation matrix, row-major: `rotation[r][c]`.
    pub rotation: [[f64; 3]; 3],
    /// Translation, metres.
    pub translation_m: [f64; 3],
}

impl Pose3 {
    /// The identity transform.
    pub const IDENTITY: Self = Self {
        rotation: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        translation_m: [0.0; 3],
    };

    /// Applies the rotation only (a direction), in the same units.
    pub fn transform_vector(&self, v: [f64; 3]) -> [f64; 3] {
        let r = &self.rotation;
        [0, 1, 2].map(|i| r[i][0] * v[0] + r[i][1] * v[1] + r[i][2] * v[2])
    }

    /// Applies the transform to a point, metres.
    pub fn transform_point(&self, p: [f64; 3]) -> [f64; 3] {
        let v = self.transform_vector(p);
        [0, 1, 2].map(|i| v[i] + self.translation_m[i])
    }

    /// The planar pose of an optical frame flattened onto the floor: its origin's x, y
    /// and the heading of its optical axis (+z) in this frame's x-y plane.
    pub fn optical_axis_on_floor(&self) -> Pose2 {
        let forward = [self.rotation[0][2], self.rotation[1][2]];
        let at = self.translation_m;
        Pose2::new(at[0], at[1], forward[1].atan2(forward[0]))
    }
}

/// One camera frame as the stack receives it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CameraFrame {
    /// When it was exposed, seconds.
    pub stamp_s: f64,
    /// The nominal (calibrated) intrinsics the stack must assume.
    pub intrinsics: Intrinsics,
    /// Camera optical frame in the base frame, from the head's measured joint angles and
    /// the nominal mount.
    pub base_from_optical: Pose3,
    /// Grey levels, when the camera gives them.
    pub grey: Option<GreyImage>,
    /// Metric depth along the optical axis, when the camera gives it (0 = invalid).
    pub depth: Option<DepthImage>,
    /// The right image of a rectified stereo pair whose left camera this is.
    #[serde(default)]
    pub right: Option<StereoRight>,
    /// Colour, when the camera gives it.
    #[serde(default)]
    pub colour: Option<ColourImage>,
}

/// The right camera of a rectified stereo pair: the same intrinsics, its optical centre
/// `baseline_m` along the left camera's optical +x (to the right), axes parallel.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StereoRight {
    /// Distance between the optical centres, metres.
    pub baseline_m: f64,
    /// Grey levels of the right image.
    pub grey: GreyImage,
}

/// A pan-tilt head's measured joints.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct HeadState {
    /// Pan angle about the head's +z, radians (left positive).
    pub pan_rad: f64,
    /// Tilt angle about the pan link's +y, radians (down positive).
    pub tilt_rad: f64,
}

/// A pan-tilt target.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct HeadCommand {
    /// Pan target, radians (left positive); clamped to the joint limits by the head.
    pub pan_rad: f64,
    /// Tilt target, radians (down positive); clamped to the joint limits by the head.
    pub tilt_rad: f64,
    /// Largest joint speed wanted, rad/s; `None` is the head's own limit. The head never
    /// exceeds its own limit.
    pub max_rate_radps: Option<f64>,
}

/// An arm's measured state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ArmState {
    /// Joint positions, radians (revolute) or metres (prismatic), in the arm's joint order.
    pub joints: Vec<f64>,
    /// End-effector contact point in the base frame, metres, when it touches something.
    pub contact_in_base_m: Option<[f64; 3]>,
    /// Magnitude of the end-effector contact force, newtons (0 when free).
    pub force_n: f64,
    /// Where the contact tip is, base frame, metres (forward kinematics of the measured
    /// joints, or where a contact holds it). Absent in older logs.
    #[serde(default)]
    pub tip_in_base_m: [f64; 3],
}

impl ArmState {
    /// The state of an arm that reports nothing: no joints, no contact, the tip at the
    /// base origin.
    pub fn empty() -> Self {
        Self {
            joints: Vec::new(),
            contact_in_base_m: None,
            force_n: 0.0,
            tip_in_base_m: [0.0; 3],
        }
    }
}

/// What the arm should do.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "mode")]
pub enum ArmCommand {
    /// Keep the current joint positions.
    Hold,
    /// Move the joints to these targets at most this fast.
    Joints {
        /// Targets, radians or metres, in the arm's joint order.
        targets: Vec<f64>,
        /// Largest joint speed, rad/s (or m/s).
        max_rate: f64,
    },
    /// Bring the end effector to a contact point and press along a direction, never
    /// exceeding a force (pressing a handle down, pushing a leaf): the arm drives its tip
    /// [`crate::CONTACT_PRESS_DEPTH_M`] past the point along the direction, so it presses
    /// with the force limit wherever something stops it.
    Contact {
        /// Target contact point in the base frame, metres.
        point_in_base_m: [f64; 3],
        /// Unit direction to press along, base frame.
        push_direction_in_base: [f64; 3],
        /// Largest contact force, newtons.
        max_force_n: f64,
    },
}

/// Ground truth handed to a stack in simulation only; only the oracle may read it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GroundTruth {
    /// The robot's true `map_from_base`.
    pub map_from_base: Pose2,
    /// The task door's true state.
    pub door: DoorTruth,
}

/// Everything a robot stack may read at one control tick.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Observations {
    /// Time of this tick, seconds.
    pub stamp_s: f64,
    /// Wheel odometry since the start, `odom_from_base`.
    pub odom_from_base: Pose2,
    /// Localisation, `map_from_odom` (the believed pose is `map_from_odom · odom_from_base`).
    pub map_from_odom: Pose2,
    /// The LiDAR scan that arrived since the previous tick, if one did.
    pub scan: Option<LaserScan>,
    /// The LiDAR mount, `base_from_laser`.
    pub base_from_laser: Pose2,
    /// The camera frame that arrived since the previous tick, if one did.
    pub camera: Option<CameraFrame>,
    /// The sonar ring's reading that arrived since the previous tick, if one did: every
    /// transducer's latest range (metres along its beam, mounts in the base frame; see
    /// [`SonarReading`]). `None` also when the robot has no ring or the stack reads none.
    /// Absent in logs written before the ring existed.
    #[serde(default)]
    pub sonar: Option<SonarReading>,
    /// The head's measured joints, when the robot has a head.
    pub head: Option<HeadState>,
    /// The arm's measured state, when the robot has an arm.
    pub arm: Option<ArmState>,
    /// The door-database entry of the door to pass (seed 000 §2).
    pub door: DoorEntry,
    /// The goal beyond the door, map frame, metres.
    pub goal_in_map: Point2,
    /// Ground truth, in simulation only.
    pub truth: Option<GroundTruth>,
}

impl Observations {
    /// Where the robot believes it is: `map_from_odom · odom_from_base`.
    pub fn believed_map_from_base(&self) -> Pose2 {
        self.map_from_odom * self.odom_from_base
    }
}

/// Everything a robot stack asks for at one control tick.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Commands {
    /// Body twist of the base; the base driver saturates it to its wheel limits.
    pub base: Twist2,
    /// Head target, or `None` to leave the head where it is going.
    pub head: Option<HeadCommand>,
    /// Arm command, or `None` to leave the arm as it is.
    pub arm: Option<ArmCommand>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_optical_frame_looking_left_flattens_to_a_heading_of_ninety_degrees() {
        // Optical z (forward) along base +y, x right = base −x, y down = base −z.
        let base_from_optical = Pose3 {
            rotation: [[-1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]],
            translation_m: [0.1, 0.2, 1.2],
        };
        let on_floor = base_from_optical.optical_axis_on_floor();
        assert_eq!((on_floor.x, on_floor.y), (0.1, 0.2));
        assert!((on_floor.theta - std::f64::consts::FRAC_PI_2).abs() < 1e-15);
        assert_eq!(
            base_from_optical.transform_point([0.0, 0.0, 1.0]),
            [0.1, 1.2, 1.2]
        );
    }
}

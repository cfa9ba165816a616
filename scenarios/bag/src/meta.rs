//! What a doorsim bag carries beyond its ROS messages, as the MCAP metadata record
//! [`METADATA_NAME`]: the stack that ran (an observation log's header), the door-database
//! entry and goal the stack was given, and the scan's and sonar ring's geometry in f64
//! (`LaserScan` and `Range` hold float32, `/tf_static` quaternions).

use doorsim_msgs::{DoorEntry, LaserScan, Point2, Pose2, SonarReading};
use doorsim_stack::log::LogHeader;
use serde::{Deserialize, Serialize};

/// The name of doorsim's metadata record.
pub const METADATA_NAME: &str = "doorsim";
/// The key of its JSON value.
pub const METADATA_KEY: &str = "json";

/// doorsim's metadata record.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BagMetadata {
    /// The trial and the stack that ran.
    pub header: LogHeader,
    /// The door to pass, as the door database has it (map frame).
    pub door: DoorEntry,
    /// The goal beyond the door, map frame, metres.
    pub goal_in_map: Point2,
    /// The scan geometry, when the trial had a LiDAR.
    pub laser: Option<LaserGeometry>,
    /// The sonar ring's geometry, when the trial had one.
    #[serde(default)]
    pub sonar: Option<SonarGeometry>,
}

/// A sonar ring's geometry, metres and radians, exactly as the stack saw it
/// (`sensor_msgs/Range` holds float32, the mounts on `/tf_static` a quaternion).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SonarGeometry {
    /// Each transducer's `base_from_sonar`.
    pub base_from_sonar: Vec<Pose2>,
    /// Full opening angle of each beam's cone, radians.
    pub beam_cone_rad: f64,
    /// Nearest measurable range, metres.
    pub range_min_m: f64,
    /// Farthest measurable range, metres.
    pub range_max_m: f64,
}

impl SonarGeometry {
    /// The geometry of `reading`'s ring.
    pub fn of(reading: &SonarReading) -> Self {
        Self {
            base_from_sonar: reading.base_from_sonar.clone(),
            beam_cone_rad: reading.beam_cone_rad,
            range_min_m: reading.range_min_m,
            range_max_m: reading.range_max_m,
        }
    }
}

/// A scan's geometry, radians and metres, exactly as the stack saw it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LaserGeometry {
    /// Angle of the first beam, radians.
    pub angle_min: f64,
    /// Angle between beams, radians.
    pub angle_increment: f64,
    /// Nearest valid range, metres.
    pub range_min: f64,
    /// Farthest valid range, metres.
    pub range_max: f64,
}

impl LaserGeometry {
    /// The geometry of `scan`.
    pub fn of(scan: &LaserScan) -> Self {
        Self {
            angle_min: scan.angle_min,
            angle_increment: scan.angle_increment,
            range_min: scan.range_min,
            range_max: scan.range_max,
        }
    }

    /// Whether a `LaserScan` message's float32 fields are this geometry rounded.
    pub fn matches(&self, angle_min: f32, angle_increment: f32) -> bool {
        self.angle_min as f32 == angle_min && self.angle_increment as f32 == angle_increment
    }
}

//! A planar laser scan with ROS `sensor_msgs/LaserScan` conventions.

use serde::{Deserialize, Serialize};

/// What a beam hit, as known only to the simulator; used for evaluation, never by estimators.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BeamLabel {
    /// No return within `range_max`.
    Nothing,
    /// A room or corridor wall.
    Wall,
    /// A door frame: jambs, stops, casings.
    Frame,
    /// A door leaf.
    DoorLeaf,
    /// Furniture, boxes, persons.
    Obstacle,
}

/// One planar scan in the laser frame (REP-103: x forward, y left; beam `i` points at
/// `angle_min + i * angle_increment`, radians, counter-clockwise about +z).
///
/// Ranges are metres. Following REP-117, a beam with no return is `+inf` and a return
/// closer than `range_min` is `-inf`; JSON writes both as `null`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LaserScan {
    /// Time of the scan, seconds since the trial start.
    pub stamp_s: f64,
    /// Angle of the first beam, radians.
    pub angle_min: f64,
    /// Angle step between consecutive beams, radians.
    pub angle_increment: f64,
    /// Minimum valid range, metres.
    pub range_min: f64,
    /// Maximum valid range, metres.
    pub range_max: f64,
    /// Measured ranges, metres; see the type docs for invalid values.
    pub ranges: Vec<f32>,
    /// Per-beam ground truth (simulation only); empty when unknown.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub labels: Vec<BeamLabel>,
}

impl LaserScan {
    /// Angle of beam `index` in the laser frame, radians.
    pub fn angle(&self, index: usize) -> f64 {
        self.angle_min + index as f64 * self.angle_increment
    }

    /// Angle of the last beam, radians.
    pub fn angle_max(&self) -> f64 {
        self.angle(self.ranges.len().saturating_sub(1))
    }

    /// Whether `range` is a valid return for this scan.
    pub fn is_valid(&self, range: f32) -> bool {
        let r = f64::from(range);
        r.is_finite() && r >= self.range_min && r <= self.range_max
    }

    /// The valid returns as points in the laser frame, metres, with their beam index.
    pub fn points(&self) -> impl Iterator<Item = (usize, crate::Point2)> + '_ {
        self.ranges
            .iter()
            .enumerate()
            .filter(|(_, r)| self.is_valid(**r))
            .map(|(i, r)| {
                (
                    i,
                    crate::Point2::from_angle(self.angle(i)).scale(f64::from(*r)),
                )
            })
    }
}

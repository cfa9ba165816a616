//! The map prior: the door-database pose seen through the robot's believed pose.
//!
//! This is dead reckoning: whatever error the localisation and odometry carry goes
//! straight into the door estimate (seed 000 §2: typically below 10 cm; seed 001 §4:
//! up to 15° and 25 % of the distance to the door).

use crate::estimator::{DoorEstimate, DoorEstimator, EstimatorInput, NotFound};

/// Reports the database door through the believed `map_from_base`.
#[derive(Debug, Clone, Copy)]
pub struct MapPriorEstimator {
    /// Opening angle assumed for the door, radians (the database holds no live state).
    pub assumed_opening_angle_rad: f64,
}

impl Default for MapPriorEstimator {
    fn default() -> Self {
        Self {
            assumed_opening_angle_rad: std::f64::consts::FRAC_PI_2,
        }
    }
}

impl DoorEstimator for MapPriorEstimator {
    fn name(&self) -> &'static str {
        "dead-reckoning"
    }

    fn estimate(&mut self, input: &EstimatorInput<'_>) -> Result<DoorEstimate, NotFound> {
        Ok(DoorEstimate::from_map_pose(
            input.stamp_s,
            input.door,
            input.believed_map_from_base,
            self.assumed_opening_angle_rad,
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use doorsim_msgs::{DoorEntry, DoorGeometry, OpeningDirection, Point2, Pose2};

    fn door() -> DoorEntry {
        DoorEntry {
            id: "d".into(),
            hinge: Point2::new(1.0, 2.0),
            lock: Point2::new(1.0, 2.9),
            direction: OpeningDirection::Right,
            geometry: DoorGeometry {
                width_inside: 0.88,
                width_outside: 0.84,
                hinge_offset: 0.01,
                depth_inside: 0.0,
                depth_outside: 0.02,
                leaf_thickness: 0.04,
                jamb_width: 0.05,
                casing_width: 0.0,
                casing_thickness: 0.0,
                frame_wall_gap: 0.0,
                handle_offset: 0.06,
                handle_height: 1.05,
            },
        }
    }

    #[test]
    fn believed_pose_error_shows_up_in_the_door_estimate() {
        let door = door();
        let truth = Pose2::new(0.0, 2.45, 0.0);
        let believed = Pose2::new(0.0, 2.55, 0.0);
        let input = EstimatorInput {
            stamp_s: 0.0,
            door: &door,
            believed_map_from_base: believed,
            odom_from_base: believed,
            map_from_odom: Pose2::IDENTITY,
            scan: None,
            base_from_laser: Pose2::IDENTITY,
            camera: None,
            truth: None,
        };
        let estimate = MapPriorEstimator::default().estimate(&input).unwrap();
        let true_estimate = DoorEstimate::from_map_pose(0.0, &door, truth, 0.0);
        // The door frame's x runs along +y of the map: a 10 cm belief error in map y is 10 cm in door x.
        assert!((estimate.door_from_base.x - true_estimate.door_from_base.x - 0.1).abs() < 1e-12);
        // The hinge at (1, 2) seen from (0, 2.45) facing +x is at (1, -0.45) in the base frame.
        let k = true_estimate.keypoints_in_base;
        assert!((k.hinge.x - 1.0).abs() < 1e-12 && (k.hinge.y + 0.45).abs() < 1e-12);
    }
}

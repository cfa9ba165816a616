//! One interface for every seed 000 keypoint detector (the §5.1 heuristic, the learned
//! §5.2 and §5.3 models), so the live estimator, the evaluation and the benchmarks take
//! any of them.

use super::detector::{BaselineSource, HeuristicDoorDetector, LaserDoorDetection, LaserNotFound};
use super::histogram::BaselineFrame;
use doorsim_msgs::{DoorEntry, DoorKeypoints, DoorState, LaserScan, Pose2, ViewSide};
use rand::RngCore;

/// Locates a database door's hinge, lock and corner in one scan.
pub trait DoorKeypointDetector {
    /// Finds `door` (the database prior) in `scan`, given the believed `map_from_laser`;
    /// `rng` drives any random sampling, so a fixed seed gives a fixed result.
    fn detect_door(
        &mut self,
        scan: &LaserScan,
        door: &DoorEntry,
        map_from_laser: Pose2,
        rng: &mut dyn RngCore,
    ) -> Result<LaserDoorDetection, LaserNotFound>;
}

impl DoorKeypointDetector for HeuristicDoorDetector {
    fn detect_door(
        &mut self,
        scan: &LaserScan,
        door: &DoorEntry,
        map_from_laser: Pose2,
        rng: &mut dyn RngCore,
    ) -> Result<LaserDoorDetection, LaserNotFound> {
        self.detect(scan, door, map_from_laser, rng)
    }
}

/// A detection from predicted keypoints (laser frame, metres): the opening angle is the
/// angle of hinge→corner from hinge→lock towards the swing side, in the baseline frame
/// of `frame` (which cancels a DIN-left door's reflection); the state follows from it.
pub fn detection_from_keypoints(
    keypoints_in_laser: DoorKeypoints,
    frame: &BaselineFrame,
    cropped_points: usize,
) -> LaserDoorDetection {
    let h = frame.from_laser(keypoints_in_laser.hinge);
    let l = frame.from_laser(keypoints_in_laser.lock);
    let c = frame.from_laser(keypoints_in_laser.corner);
    let (axis, leaf) = (l - h, c - h);
    let opening_angle_rad = axis.cross(leaf).atan2(axis.dot(leaf)).max(0.0);
    LaserDoorDetection {
        keypoints_in_laser,
        opening_angle_rad,
        state: DoorState::from_angle(opening_angle_rad, false),
        side: if frame.laser_origin().y >= 0.0 {
            ViewSide::Inside
        } else {
            ViewSide::Outside
        },
        confidence: 1.0,
        door_line_in_laser: [keypoints_in_laser.hinge, keypoints_in_laser.corner],
        baseline: BaselineSource::Learned,
        cropped_points,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use doorsim_msgs::{OpeningDirection, Point2};

    #[test]
    fn the_opening_angle_is_read_on_the_swing_side_for_both_directions() {
        for direction in [OpeningDirection::Right, OpeningDirection::Left] {
            let door = DoorEntry {
                hinge: Point2::new(1.0, 2.0),
                lock: Point2::new(1.0, 2.9),
                direction,
                ..crate::laser::test_support::door()
            };
            let map_from_laser = Pose2::new(-0.5, 2.4, 0.2);
            let frame = BaselineFrame::new(&door, map_from_laser);
            let k = door
                .keypoints_in_map(0.6)
                .transformed(&map_from_laser.inverse());
            let d = detection_from_keypoints(k, &frame, 10);
            assert!((d.opening_angle_rad - 0.6).abs() < 1e-9, "{direction:?}");
            assert_eq!(d.state, DoorState::PartlyOpen);
        }
    }
}

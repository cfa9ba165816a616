//! Seed 001 §4's integrated door traversal: the vision-based door traverser's twist fused
//! with the sonar-based door traverser's advice. Far from the door the twist is vision's
//! (only slowed or stopped for something in the way); within [`NEAR_DOOR_M`] of the door
//! plane the sonar steers alone, keeping the robot centred in the free passage, and it
//! always stops the robot for whatever blocks the way (a person in the doorway).
//!
//! Frames: the base frame (x forward, y left, metres, radians) and the door frame of the
//! estimate (`DoorView::door_from_base`; y = 0 is the door plane).

use doorsim_control::{
    DoorView, SonarDoorTraverser, SonarTraverserGains, StageName, near_door_weight,
};
use doorsim_msgs::{SonarReading, Twist2, normalize_angle};
use std::f64::consts::FRAC_PI_2;

/// Distance to the door plane (metres) within which the sonar traverser steers alone.
pub(crate) const NEAR_DOOR_M: f64 = 0.8;
/// Distance to the door plane (metres) from which vision steers alone.
pub(crate) const FAR_FROM_DOOR_M: f64 = 2.5;

/// The vision twist `vision` (m/s, rad/s) fused with `traverser`'s advice on `reading`.
///
/// The yaw rate is `(1 − w)·vision + w·sonar` with `w` = [`near_door_weight`] of
/// `distance_to_door_plane_m` (metres; 1 within [`NEAR_DOOR_M`], 0 beyond
/// [`FAR_FROM_DOOR_M`]) when the sonar sees both sides of a passage and vision drives
/// forward, vision's otherwise (turning on the spot, as in the final correction, has no
/// passage to centre in).
/// Forward speed is vision's, limited by the sonar's slow-down ramp whenever an echo lies in
/// the corridor ahead within the slow-down clearance (0 when blocked), at any distance;
/// reversing is never limited. `heading_in_base_rad` is the way through the door in the
/// base frame (radians, counter-clockwise from base +x). Without a reading, `vision`.
pub(crate) fn fuse_with_sonar(
    traverser: &SonarDoorTraverser,
    reading: Option<&SonarReading>,
    vision: Twist2,
    distance_to_door_plane_m: f64,
    heading_in_base_rad: f64,
) -> Twist2 {
    let Some(reading) = reading else {
        return vision;
    };
    let advice = traverser.advise(reading, heading_in_base_rad);
    let weight = near_door_weight(distance_to_door_plane_m, NEAR_DOOR_M, FAR_FROM_DOOR_M);
    let weight = if vision.v_mps > 0.0 { weight } else { 0.0 };
    let fused = advice.fuse(vision, weight);
    let in_the_way = advice.clearance_ahead_m < traverser.gains().slow_clearance_m;
    let v_mps = if in_the_way && vision.v_mps > 0.0 {
        vision.v_mps.min(advice.max_speed_mps.max(0.0))
    } else {
        vision.v_mps
    };
    Twist2 {
        v_mps,
        omega_radps: fused.omega_radps,
    }
}

/// The sonar side of a VDT stack: the traverser and the ring's latest reading.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct SonarFusion {
    traverser: SonarDoorTraverser,
    latest: Option<SonarReading>,
}

impl SonarFusion {
    /// Fusion for a robot whose footprint fits a circle of `robot_radius_m` (metres): the
    /// traverser's corridor is its width plus 4 cm, its front that radius.
    pub(crate) fn new(robot_radius_m: f64) -> Self {
        let gains = SonarTraverserGains::default();
        let r = if robot_radius_m.is_finite() && robot_radius_m > 0.0 {
            robot_radius_m
        } else {
            gains.front_m
        };
        Self {
            traverser: SonarDoorTraverser::new(SonarTraverserGains {
                robot_width_m: 2.0 * r + 0.04,
                front_m: r,
                ..gains
            }),
            latest: None,
        }
    }

    /// Keeps `reading` (the one that arrived this tick, if any) as the latest.
    pub(crate) fn observe(&mut self, reading: Option<&SonarReading>) {
        if let Some(r) = reading {
            self.latest = Some(r.clone());
        }
    }

    /// `vision` (m/s, rad/s) fused with the latest reading in the stages that drive
    /// towards and through the door (servo, final correction, blind traversal); `vision`
    /// unchanged in the others. `side` is the sign of the door-frame y the robot started
    /// at (it travels towards −side·y).
    pub(crate) fn fuse(
        &self,
        stage: StageName,
        view: &DoorView,
        side: f64,
        vision: Twist2,
    ) -> Twist2 {
        let pose = view.door_from_base;
        if !matches!(
            stage,
            StageName::Servo
                | StageName::FinalCorrection
                | StageName::NearCorrection
                | StageName::BlindTraversal
        ) {
            return vision;
        }
        let heading_in_base_rad = normalize_angle(-side * FRAC_PI_2 - pose.theta);
        fuse_with_sonar(
            &self.traverser,
            self.latest.as_ref(),
            vision,
            pose.y.abs(),
            heading_in_base_rad,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use doorsim_msgs::{Point2, Pose2, SonarSpec};

    const RING_M: f64 = 0.23;

    /// A Nomad 200 reading with ranges (metres from each transducer) only where given.
    fn reading(ranges: &[(usize, f64)]) -> SonarReading {
        SonarReading::with_echoes(&SonarSpec::nomad200(), ranges)
    }

    /// Jambs 0.4 m left and 0.6 m right of the base origin (transducers 4 and 12): the
    /// passage centre is 0.1 m to the right, so the sonar steers right.
    fn off_centre() -> SonarReading {
        reading(&[(4, 0.4 - RING_M), (12, 0.6 - RING_M)])
    }

    fn vision() -> Twist2 {
        Twist2 {
            v_mps: 0.25,
            omega_radps: 0.3,
        }
    }

    fn traverser() -> SonarDoorTraverser {
        SonarDoorTraverser::default()
    }

    #[test]
    fn far_from_the_door_the_vision_twist_passes_unchanged() {
        let far = fuse_with_sonar(&traverser(), Some(&off_centre()), vision(), 3.0, 0.0);
        assert_eq!(far, vision());
        let unread = fuse_with_sonar(&traverser(), None, vision(), 0.2, 0.0);
        assert_eq!(unread, vision());
    }

    #[test]
    fn far_from_the_door_something_in_the_way_still_slows_the_robot() {
        // An echo 0.85 m ahead of the front: inside the slow-down ramp.
        let ahead = reading(&[(0, 0.85)]);
        let fused = fuse_with_sonar(&traverser(), Some(&ahead), vision(), 3.0, 0.0);
        assert!(
            fused.v_mps > 0.0 && fused.v_mps < vision().v_mps,
            "{fused:?}"
        );
        assert_eq!(fused.omega_radps, vision().omega_radps);
    }

    #[test]
    fn near_the_door_the_sonar_yaw_rate_dominates() {
        let sonar = traverser().advise(&off_centre(), 0.0);
        let sonar_yaw = sonar.yaw_rate_radps.unwrap();
        assert!(sonar_yaw < 0.0, "{sonar_yaw}");
        let near = fuse_with_sonar(&traverser(), Some(&off_centre()), vision(), 0.5, 0.0);
        assert_eq!(near.omega_radps, sonar_yaw);
        assert_eq!(near.v_mps, vision().v_mps);
        // Half way along the ramp, half each.
        let mid_m = 0.5 * (NEAR_DOOR_M + FAR_FROM_DOOR_M);
        let mid = fuse_with_sonar(&traverser(), Some(&off_centre()), vision(), mid_m, 0.0);
        let expected = 0.5 * (vision().omega_radps + sonar_yaw);
        assert!((mid.omega_radps - expected).abs() < 1e-12, "{mid:?}");
    }

    #[test]
    fn something_blocking_the_doorway_stops_the_robot_at_any_distance() {
        let person = reading(&[(0, 0.4), (4, 0.4 - RING_M), (12, 0.6 - RING_M)]);
        for distance_m in [0.3, 1.5, 4.0] {
            let fused = fuse_with_sonar(&traverser(), Some(&person), vision(), distance_m, 0.0);
            assert_eq!(fused.v_mps, 0.0, "at {distance_m} m");
        }
        let backing = Twist2 {
            v_mps: -0.1,
            omega_radps: 0.0,
        };
        let fused = fuse_with_sonar(&traverser(), Some(&person), backing, 0.3, 0.0);
        assert_eq!(fused.v_mps, -0.1);
    }

    #[test]
    fn turning_on_the_spot_keeps_visions_yaw_rate() {
        let turning = Twist2 {
            v_mps: 0.0,
            omega_radps: 0.3,
        };
        let fused = fuse_with_sonar(&traverser(), Some(&off_centre()), turning, 0.5, 0.0);
        assert_eq!(fused, turning);
    }

    fn view(door_from_base: Pose2) -> DoorView {
        DoorView {
            door_from_base,
            passage_x_m: [-0.4, 0.4],
            goal_in_door: Point2::new(0.0, 1.0),
            approach_distance_m: 1.0,
            opening_angle_rad: FRAC_PI_2,
            leaf: doorsim_control::LeafInBase {
                handle_m: [0.0; 3],
                toward_hinge: Point2::new(0.0, -1.0),
                handle_radius_m: 0.8,
            },
        }
    }

    #[test]
    fn the_stack_fuses_only_while_driving_to_and_through_the_door() {
        let mut fusion = SonarFusion::new(0.23);
        fusion.observe(Some(&off_centre()));
        fusion.observe(None);
        // 0.5 m before the plane (y < 0), facing through the door (+y).
        let before = view(Pose2::new(0.0, -0.5, FRAC_PI_2));
        let search = fusion.fuse(StageName::InitialSearch, &before, -1.0, vision());
        assert_eq!(search, vision());
        let servo = fusion.fuse(StageName::Servo, &before, -1.0, vision());
        assert!(servo.omega_radps < 0.0, "{servo:?}");
        // Beyond the plane the start's side keeps the heading +y.
        let beyond = view(Pose2::new(0.0, 0.3, FRAC_PI_2));
        let blind = fusion.fuse(StageName::BlindTraversal, &beyond, -1.0, vision());
        assert_eq!(blind, servo);
    }
}

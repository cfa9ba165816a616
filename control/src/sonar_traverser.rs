//! Seed 001 §4's sonar-based door traverser: from a ring of ultrasonic ranges, keep the
//! robot centred in the free passage through a doorway and stop for whatever stands in
//! it (a person in the doorway).
//!
//! Seed 001 §4 fuses this behaviour with the vision-based door traverser in the vehicle
//! controller, "close to the door stronger influenced by the US-based door traverser":
//! [`SonarAdvice::fuse`] blends the two twists, [`near_door_weight`] ramps the weight.
//!
//! Frames: the base frame (x forward, y left, metres), and the *passage frame*, the base
//! frame turned to the desired heading through the door (x along it, y left of it, same
//! origin). Echoes are taken as points on their beam axes for the sides, and as the arc of
//! their range across the beam's cone for what stands in the way.

use doorsim_msgs::{Point2, Pose2, SonarReading, Twist2, normalize_angle};
use serde::{Deserialize, Serialize};
use std::f64::consts::FRAC_PI_2;

/// Points an echo's arc is checked at across its beam's cone, less one.
const ARC_SAMPLES: usize = 4;

/// Geometry, windows and gains of the sonar door traverser (seed 001 §4).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SonarTraverserGains {
    /// Width of the corridor the robot sweeps ahead (its width plus a margin), metres.
    pub robot_width_m: f64,
    /// Distance from the base origin to the robot's front, metres.
    pub front_m: f64,
    /// Gap ahead of the front (metres) at or under which the path counts as blocked:
    /// the speed limit is 0.
    pub stop_clearance_m: f64,
    /// Gap ahead of the front (metres) from which the full speed is allowed; the limit
    /// ramps linearly from 0 at `stop_clearance_m`.
    pub slow_clearance_m: f64,
    /// Speed limit with a clear path, m/s.
    pub max_speed_mps: f64,
    /// Side returns count from this far ahead of the base origin along the heading, metres.
    pub look_ahead_m: f64,
    /// … back to this far behind it, metres.
    pub look_behind_m: f64,
    /// Side returns count up to this far left or right of the heading line, metres.
    pub side_window_m: f64,
    /// A transducer looks to a side when its axis is within this angle of ±90° from the
    /// heading, radians.
    pub side_sector_rad: f64,
    /// The robot steers at the passage centre this far ahead along the heading, metres.
    pub aim_distance_m: f64,
    /// Yaw rate per radian of bearing error to the aim point, rad/s per rad.
    pub yaw_gain_per_s: f64,
    /// Largest yaw rate suggested, rad/s.
    pub max_yaw_rate_radps: f64,
}

impl Default for SonarTraverserGains {
    /// A Nomad 200 (0.46 m across, ring radius 0.23 m) at walking pace.
    fn default() -> Self {
        Self {
            robot_width_m: 0.5,
            front_m: 0.23,
            stop_clearance_m: 0.5,
            slow_clearance_m: 1.2,
            max_speed_mps: 0.3,
            look_ahead_m: 1.0,
            look_behind_m: 0.3,
            side_window_m: 1.0,
            side_sector_rad: 50f64.to_radians(),
            aim_distance_m: 0.8,
            yaw_gain_per_s: 1.5,
            max_yaw_rate_radps: 0.6,
        }
    }
}

/// What the sonar door traverser suggests for one reading (seed 001 §4).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SonarAdvice {
    /// Yaw rate that steers to the free passage's centre along the heading, rad/s
    /// (counter-clockwise positive); `None` unless returns were found on both sides.
    pub yaw_rate_radps: Option<f64>,
    /// Largest forward speed the path ahead allows, m/s (0 when blocked).
    pub max_speed_mps: f64,
    /// Lateral offset of the free passage's centre from the base origin, passage frame
    /// (perpendicular to the heading, left positive), metres; `None` unless both sides
    /// returned.
    pub free_passage_centre_m: Option<f64>,
    /// Width of the free passage between the nearest left and right returns, metres.
    pub free_passage_width_m: Option<f64>,
    /// Gap between the robot's front and the nearest return in its corridor ahead,
    /// metres (`+inf` when none).
    pub clearance_ahead_m: f64,
    /// Whether something in the corridor ahead is within the stop clearance.
    pub blocked: bool,
}

impl SonarAdvice {
    /// Blends a vision-based twist with this advice (seed 001 §4): the yaw rate is the
    /// weighted mean `(1 − w)·vision + w·sonar` (vision's alone when the sonar has none),
    /// the forward speed the lesser of vision's and the sonar's limit. `weight_near_door`
    /// (clamped to [0, 1]; 0 when not finite) is the sonar's weight `w`, higher close to
    /// the door. m/s and rad/s.
    pub fn fuse(&self, vision: Twist2, weight_near_door: f64) -> Twist2 {
        let w = if weight_near_door.is_finite() {
            weight_near_door.clamp(0.0, 1.0)
        } else {
            0.0
        };
        let omega_radps = match self.yaw_rate_radps {
            Some(sonar) => (1.0 - w) * vision.omega_radps + w * sonar,
            None => vision.omega_radps,
        };
        Twist2 {
            v_mps: vision.v_mps.min(self.max_speed_mps),
            omega_radps,
        }
    }
}

/// The sonar's weight in [`SonarAdvice::fuse`] at `distance_to_door_m` (metres): 1 at or
/// within `near_m`, 0 at or beyond `far_m`, linear between (seed 001 §4: "close to the
/// door stronger influenced by the US-based door traverser").
pub fn near_door_weight(distance_to_door_m: f64, near_m: f64, far_m: f64) -> f64 {
    if distance_to_door_m <= near_m {
        1.0
    } else if distance_to_door_m >= far_m || far_m <= near_m {
        0.0
    } else {
        (far_m - distance_to_door_m) / (far_m - near_m)
    }
}

/// The nearest returns left and right of the heading line, passage frame y, metres.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Sides {
    left_m: Option<f64>,
    right_m: Option<f64>,
}

/// Seed 001 §4's sonar-based door traverser.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SonarDoorTraverser {
    gains: SonarTraverserGains,
}

impl SonarDoorTraverser {
    /// A traverser with `gains`.
    pub fn new(gains: SonarTraverserGains) -> Self {
        Self { gains }
    }

    /// Its gains.
    pub fn gains(&self) -> &SonarTraverserGains {
        &self.gains
    }

    /// Advice for `reading` when the way through the door points at `heading_in_base_rad`
    /// (radians, base frame, counter-clockwise from base +x; 0: straight ahead).
    pub fn advise(&self, reading: &SonarReading, heading_in_base_rad: f64) -> SonarAdvice {
        let clearance_ahead_m = self.clearance_ahead_m(reading);
        let sides = self.sides(reading, heading_in_base_rad);
        let (centre, width) = match (sides.left_m, sides.right_m) {
            (Some(l), Some(r)) => (Some(0.5 * (l + r)), Some(l - r)),
            _ => (None, None),
        };
        let yaw_rate_radps = centre
            .filter(|_| heading_in_base_rad.is_finite())
            .map(|c| self.yaw_rate(heading_in_base_rad, c));
        SonarAdvice {
            yaw_rate_radps,
            max_speed_mps: self.speed_limit(clearance_ahead_m),
            free_passage_centre_m: centre,
            free_passage_width_m: width,
            clearance_ahead_m,
            blocked: clearance_ahead_m <= self.gains.stop_clearance_m,
        }
    }

    /// Gap from the front to the nearest echo certainly in the corridor ahead (base x > 0,
    /// |y| within half the robot width), metres; `+inf` when none. An echo says only that
    /// something lies on the arc of its range across the beam's cone, so it counts where
    /// the whole arc lies in the corridor: a jamb's corner beside the way, heard by a beam
    /// looking past it, is no obstacle in it.
    fn clearance_ahead_m(&self, reading: &SonarReading) -> f64 {
        let half_width = 0.5 * self.gains.robot_width_m;
        let half_cone = 0.5 * reading.beam_cone_rad;
        let arc = |i: usize, r: f64| -> Option<[Point2; ARC_SAMPLES + 1]> {
            let mount = reading.base_from_sonar.get(i)?;
            Some(std::array::from_fn(|k| {
                let a = -half_cone + 2.0 * half_cone * k as f64 / ARC_SAMPLES as f64;
                mount.transform_point(Point2::new(r * a.cos(), r * a.sin()))
            }))
        };
        reading
            .ranges_m
            .iter()
            .enumerate()
            .filter(|(_, r)| reading.is_echo(**r))
            .filter_map(|(i, r)| arc(i, *r))
            .filter(|points| points.iter().all(|p| p.x > 0.0 && p.y.abs() <= half_width))
            .flat_map(|points| points.into_iter().map(|p| p.x - self.gains.front_m))
            .fold(f64::INFINITY, f64::min)
    }

    /// The speed limit for a gap ahead, m/s: 0 at or under the stop clearance, full from
    /// the slow clearance on, linear between.
    fn speed_limit(&self, clearance_m: f64) -> f64 {
        let g = &self.gains;
        if clearance_m <= g.stop_clearance_m {
            0.0
        } else if clearance_m >= g.slow_clearance_m {
            g.max_speed_mps
        } else {
            g.max_speed_mps * (clearance_m - g.stop_clearance_m)
                / (g.slow_clearance_m - g.stop_clearance_m)
        }
    }

    /// The nearest side returns in the look-ahead window, passage frame y, metres: from
    /// transducers looking left (right) of the heading, on that side of its line.
    fn sides(&self, reading: &SonarReading, heading_rad: f64) -> Sides {
        let mut sides = Sides {
            left_m: None,
            right_m: None,
        };
        if !heading_rad.is_finite() {
            return sides;
        }
        for (i, p) in reading.points_in_base() {
            let Some(mount) = reading.base_from_sonar.get(i) else {
                continue;
            };
            let bearing = normalize_angle(mount.theta - heading_rad);
            let q = Pose2::new(0.0, 0.0, -heading_rad).transform_vector(p);
            if !self.in_window(q) {
                continue;
            }
            let sector = self.gains.side_sector_rad;
            if q.y > 0.0 && (bearing - FRAC_PI_2).abs() <= sector {
                sides.left_m = Some(sides.left_m.map_or(q.y, |l| l.min(q.y)));
            } else if q.y < 0.0 && (bearing + FRAC_PI_2).abs() <= sector {
                sides.right_m = Some(sides.right_m.map_or(q.y, |r| r.max(q.y)));
            }
        }
        sides
    }

    /// Whether a passage-frame point lies in the look-ahead window.
    fn in_window(&self, q: Point2) -> bool {
        let g = &self.gains;
        q.x >= -g.look_behind_m && q.x <= g.look_ahead_m && q.y.abs() <= g.side_window_m
    }

    /// Yaw rate towards the point `aim_distance_m` along the heading at the passage
    /// centre `centre_m` (passage frame y), rad/s, saturated.
    fn yaw_rate(&self, heading_rad: f64, centre_m: f64) -> f64 {
        let g = &self.gains;
        let bearing = normalize_angle(heading_rad + centre_m.atan2(g.aim_distance_m));
        let limit = g.max_yaw_rate_radps.abs();
        (g.yaw_gain_per_s * bearing).clamp(-limit, limit)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use doorsim_msgs::SonarSpec;

    const RING_M: f64 = 0.23;

    /// A Nomad 200 reading with ranges (metres from each transducer) only where given.
    fn reading(ranges: &[(usize, f64)]) -> SonarReading {
        SonarReading::with_echoes(&SonarSpec::nomad200(), ranges)
    }

    /// The side transducers' ranges with the jambs `left_m` and `right_m` (metres, base y)
    /// beside the base origin: transducer 4 looks left, 12 right.
    fn between_jambs(left_m: f64, right_m: f64) -> SonarReading {
        reading(&[(4, left_m - RING_M), (12, -right_m - RING_M)])
    }

    fn traverser() -> SonarDoorTraverser {
        SonarDoorTraverser::new(SonarTraverserGains::default())
    }

    #[test]
    fn centred_between_two_jambs_needs_no_correction() {
        let advice = traverser().advise(&between_jambs(0.45, -0.45), 0.0);
        assert!(advice.free_passage_centre_m.unwrap().abs() < 1e-12);
        assert!((advice.free_passage_width_m.unwrap() - 0.9).abs() < 1e-12);
        assert!(advice.yaw_rate_radps.unwrap().abs() < 1e-12);
    }

    #[test]
    fn offset_to_the_left_steers_to_the_right() {
        // The robot 0.1 m left of the middle of a 1.2 m passage.
        let advice = traverser().advise(&between_jambs(0.5, -0.7), 0.0);
        let centre = advice.free_passage_centre_m.unwrap();
        assert!((centre + 0.1).abs() < 1e-12, "{centre}");
        assert!(advice.yaw_rate_radps.unwrap() < 0.0);
    }

    #[test]
    fn the_heading_through_the_door_turns_the_passage_frame() {
        // Jambs at ±0.45 across a heading 0.2 rad to the left, seen by transducers
        // looking left (4) and right (12): centred, so steer onto the heading, leftwards.
        let advice = traverser().advise(&between_jambs(0.45, -0.45), 0.2);
        assert!(advice.yaw_rate_radps.unwrap() > 0.0);
        let one_side = traverser().advise(&reading(&[(4, 0.3)]), 0.0);
        assert_eq!(one_side.yaw_rate_radps, None);
        assert_eq!(one_side.free_passage_centre_m, None);
    }

    #[test]
    fn a_return_straight_ahead_at_forty_centimetres_blocks() {
        let advice = traverser().advise(&reading(&[(0, 0.4)]), 0.0);
        assert!(advice.blocked);
        assert_eq!(advice.max_speed_mps, 0.0);
        // The nearest point of the echo's arc: at the cone's edge, 12.5° off the axis.
        let nearest = 0.4 * 12.5f64.to_radians().cos();
        assert!((advice.clearance_ahead_m - nearest).abs() < 1e-9);
    }

    #[test]
    fn regression_a_corner_heard_past_the_corridor_edge_did_not_stop_the_robot() {
        // Seed001 long range 26 and window light 10, with corner echoes: a jamb's corner
        // beside the way, heard 0.35 m out by the transducer looking 22.5° left. Its beam's
        // axis passes inside the corridor (0.22 m left of the centre line), but the arc of
        // that range reaches 0.29 m, outside it: the corner may lie there, so it is no
        // obstacle, and the blind traversal had stood before the door until its timeout.
        let beside = traverser().advise(&reading(&[(1, 0.35)]), 0.0);
        assert!(!beside.blocked, "{beside:?}");
        assert_eq!(beside.clearance_ahead_m, f64::INFINITY);
        // Straight ahead at the same range the whole arc is in the corridor.
        let ahead = traverser().advise(&reading(&[(0, 0.35)]), 0.0);
        assert!(ahead.blocked, "{ahead:?}");
    }

    #[test]
    fn nothing_ahead_allows_full_speed() {
        let g = SonarTraverserGains::default();
        let advice = traverser().advise(&between_jambs(0.45, -0.45), 0.0);
        assert!(!advice.blocked);
        assert_eq!(advice.max_speed_mps, g.max_speed_mps);
        assert_eq!(advice.clearance_ahead_m, f64::INFINITY);
        let slowing = traverser().advise(&reading(&[(0, 0.85)]), 0.0);
        assert!(slowing.max_speed_mps > 0.0 && slowing.max_speed_mps < g.max_speed_mps);
    }

    #[test]
    fn fusion_weighs_yaw_rates_and_takes_the_lesser_speed() {
        let vision = Twist2 {
            v_mps: 0.4,
            omega_radps: 0.2,
        };
        let advice = SonarAdvice {
            yaw_rate_radps: Some(-0.2),
            max_speed_mps: 0.1,
            free_passage_centre_m: Some(-0.1),
            free_passage_width_m: Some(1.0),
            clearance_ahead_m: 0.6,
            blocked: false,
        };
        let near = advice.fuse(vision, 0.75);
        assert!((near.omega_radps + 0.1).abs() < 1e-12 && near.v_mps == 0.1);
        assert_eq!(advice.fuse(vision, 0.0).omega_radps, 0.2);
        assert_eq!(advice.fuse(vision, f64::NAN).omega_radps, 0.2);
        let blind = SonarAdvice {
            yaw_rate_radps: None,
            ..advice
        };
        assert_eq!(blind.fuse(vision, 1.0).omega_radps, 0.2);
    }

    #[test]
    fn the_sonar_weight_rises_towards_the_door() {
        assert_eq!(near_door_weight(0.5, 1.0, 3.0), 1.0);
        assert!((near_door_weight(2.0, 1.0, 3.0) - 0.5).abs() < 1e-12);
        assert_eq!(near_door_weight(4.0, 1.0, 3.0), 0.0);
    }
}

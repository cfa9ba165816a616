//! Arm kinematics shared by the simulated arm and the robot stack: a waist (yaw about
//! the base's z) carrying a two-link arm that pitches in the vertical plane the waist
//! points, with one contact point at its tip.
//!
//! Seed 002's MANUS arm has 6+2 degrees of freedom, but for opening a door what matters
//! (seed 002 §4.2) is the waist rotation that swings the leaf, the reach, the single
//! contact point and inverse kinematics for the circular contact path that turns the
//! handle; the wrist's orientation does not enter a point contact. This model keeps
//! exactly those: three revolute joints `[waist, shoulder, elbow]`, closed-form
//! inverse kinematics, joint and speed limits, and the force limit of the contact.

use serde::{Deserialize, Serialize};

/// Joints of the model, in this order.
pub const ARM_JOINTS: usize = 3;

/// How far past the point of an [`crate::ArmCommand::Contact`] the tip is driven along
/// its direction, metres: it presses there with the force limit instead of stopping at
/// the point.
pub const CONTACT_PRESS_DEPTH_M: f64 = 0.03;

/// An arm: where it is mounted, its links and its limits.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArmSpec {
    /// What it is modelled on.
    #[serde(default)]
    pub description: String,
    /// The shoulder (waist axis at shoulder height) in the base frame, metres.
    pub shoulder_in_base_m: [f64; 3],
    /// Shoulder to elbow, metres.
    pub upper_arm_m: f64,
    /// Elbow to the contact point, metres.
    pub forearm_m: f64,
    /// Joint limits `[lo, hi]` of waist (yaw, left positive), shoulder (pitch, up
    /// positive) and elbow (pitch relative to the upper arm, up positive), radians.
    pub limits_rad: [[f64; 2]; ARM_JOINTS],
    /// Largest speed of each joint, rad/s.
    pub max_speed_radps: [f64; ARM_JOINTS],
    /// Joints of the tucked pose it starts in and drives with, radians.
    pub rest_rad: [f64; ARM_JOINTS],
    /// Largest contact force the arm can apply, newtons.
    pub max_force_n: f64,
    /// Radius of the contact tip, metres.
    pub tip_radius_m: f64,
}

/// Why a point cannot be reached.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum IkError {
    /// Further from (or closer to) the shoulder than the links reach.
    #[error("point {distance_m:.3} m from the shoulder, the arm reaches {min_m:.3}–{max_m:.3} m")]
    OutOfReach {
        /// Distance of the point from the shoulder, metres.
        distance_m: f64,
        /// Shortest reach, metres.
        min_m: f64,
        /// Longest reach, metres.
        max_m: f64,
    },
    /// Reachable only past a joint limit.
    #[error("joint {joint} would leave its limits")]
    JointLimit {
        /// Joint index: 0 waist, 1 shoulder, 2 elbow.
        joint: usize,
    },
}

impl ArmSpec {
    /// The contact point of joint angles `joints` (radians), base frame, metres.
    pub fn forward(&self, joints: [f64; ARM_JOINTS]) -> [f64; 3] {
        let [waist, shoulder, elbow] = joints;
        let r = self.upper_arm_m * shoulder.cos() + self.forearm_m * (shoulder + elbow).cos();
        let z = self.upper_arm_m * shoulder.sin() + self.forearm_m * (shoulder + elbow).sin();
        let [x0, y0, z0] = self.shoulder_in_base_m;
        [x0 + r * waist.cos(), y0 + r * waist.sin(), z0 + z]
    }

    /// Joint angles (radians) that put the contact point at `point_in_base_m`, elbow up
    /// if that is within the limits, else elbow down.
    pub fn inverse(&self, point_in_base_m: [f64; 3]) -> Result<[f64; ARM_JOINTS], IkError> {
        let [x0, y0, z0] = self.shoulder_in_base_m;
        let (dx, dy, dz) = (
            point_in_base_m[0] - x0,
            point_in_base_m[1] - y0,
            point_in_base_m[2] - z0,
        );
        let (l1, l2) = (self.upper_arm_m, self.forearm_m);
        let r = dx.hypot(dy);
        let distance_m = r.hypot(dz);
        let (min_m, max_m) = ((l1 - l2).abs(), l1 + l2);
        if distance_m > max_m || distance_m < min_m {
            return Err(IkError::OutOfReach {
                distance_m,
                min_m,
                max_m,
            });
        }
        let waist = dy.atan2(dx);
        let cos_elbow =
            ((distance_m * distance_m - l1 * l1 - l2 * l2) / (2.0 * l1 * l2)).clamp(-1.0, 1.0);
        let mut last = IkError::JointLimit { joint: 0 };
        for elbow in [-cos_elbow.acos(), cos_elbow.acos()] {
            let shoulder = dz.atan2(r) - (l2 * elbow.sin()).atan2(l1 + l2 * elbow.cos());
            let joints = [waist, shoulder, elbow];
            match self.outside_limits(joints) {
                None => return Ok(joints),
                Some(joint) => last = IkError::JointLimit { joint },
            }
        }
        Err(last)
    }

    /// Whether a contact command at `point_in_base_m` pressing along `direction` is
    /// within reach (its pressed point, [`CONTACT_PRESS_DEPTH_M`] on).
    pub fn reaches_contact(&self, point_in_base_m: [f64; 3], direction: [f64; 3]) -> bool {
        self.inverse(pressed_point(point_in_base_m, direction))
            .is_ok()
    }

    /// The first joint outside its limits, if any.
    pub fn outside_limits(&self, joints: [f64; ARM_JOINTS]) -> Option<usize> {
        (0..ARM_JOINTS).find(|&i| {
            let [lo, hi] = self.limits_rad[i];
            !(lo - 1e-9..=hi + 1e-9).contains(&joints[i])
        })
    }

    /// `joints` moved towards `target` for `dt_s` seconds at each joint's speed limit (or
    /// `rate_cap_radps`, when given and slower).
    pub fn step_towards(
        &self,
        joints: [f64; ARM_JOINTS],
        target: [f64; ARM_JOINTS],
        dt_s: f64,
        rate_cap_radps: Option<f64>,
    ) -> [f64; ARM_JOINTS] {
        std::array::from_fn(|i| {
            let [lo, hi] = self.limits_rad[i];
            let speed =
                rate_cap_radps.map_or(self.max_speed_radps[i], |c| c.min(self.max_speed_radps[i]));
            let step = speed * dt_s;
            let goal = target[i].clamp(lo, hi);
            joints[i] + (goal - joints[i]).clamp(-step, step)
        })
    }

    /// The joints the arm rests in, within the limits, radians.
    pub fn rest(&self) -> [f64; ARM_JOINTS] {
        std::array::from_fn(|i| {
            self.rest_rad[i].clamp(self.limits_rad[i][0], self.limits_rad[i][1])
        })
    }
}

/// Where a contact command at `point` along `direction` drives the tip, metres.
pub fn pressed_point(point: [f64; 3], direction: [f64; 3]) -> [f64; 3] {
    let norm = direction
        .iter()
        .map(|d| d * d)
        .sum::<f64>()
        .sqrt()
        .max(1e-9);
    std::array::from_fn(|i| point[i] + CONTACT_PRESS_DEPTH_M * direction[i] / norm)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tiago_like() -> ArmSpec {
        ArmSpec {
            description: String::new(),
            shoulder_in_base_m: [0.05, 0.0, 0.95],
            upper_arm_m: 0.35,
            forearm_m: 0.40,
            limits_rad: [[-2.0, 2.0], [-1.4, 1.4], [-2.4, 2.4]],
            max_speed_radps: [1.0, 1.0, 1.5],
            rest_rad: [0.0, -1.3, 2.4],
            max_force_n: 50.0,
            tip_radius_m: 0.02,
        }
    }

    fn close(a: [f64; 3], b: [f64; 3]) -> bool {
        a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-9)
    }

    #[test]
    fn inverse_then_forward_returns_the_point() {
        let arm = tiago_like();
        for point in [
            [0.6, 0.2, 1.05],
            [0.5, -0.3, 0.8],
            [0.3, 0.4, 1.3],
            [0.7, 0.0, 0.95],
        ] {
            let joints = arm.inverse(point).unwrap();
            assert!(close(arm.forward(joints), point), "{point:?} → {joints:?}");
            assert_eq!(arm.outside_limits(joints), None);
        }
    }

    #[test]
    fn a_point_beyond_the_reach_is_refused_with_the_distances() {
        let arm = tiago_like();
        let err = arm.inverse([1.5, 0.0, 0.95]).unwrap_err();
        assert!(matches!(err, IkError::OutOfReach { max_m, .. } if (max_m - 0.75).abs() < 1e-12));
    }

    #[test]
    fn a_point_needing_a_joint_past_its_limit_is_refused() {
        let mut arm = tiago_like();
        arm.limits_rad[0] = [-0.5, 0.5];
        let err = arm.inverse([0.0, 0.6, 0.95]).unwrap_err();
        assert_eq!(err, IkError::JointLimit { joint: 0 });
    }

    #[test]
    fn joints_move_at_their_speed_limits_and_stop_at_the_target() {
        let arm = tiago_like();
        let moved = arm.step_towards([0.0; 3], [1.0, -1.0, 0.01], 0.1, None);
        assert!(close(moved, [0.1, -0.1, 0.01]), "{moved:?}");
        let clamped = arm.step_towards([1.95, 0.0, 0.0], [3.0, 0.0, 0.0], 1.0, None);
        assert!((clamped[0] - 2.0).abs() < 1e-12);
    }
}

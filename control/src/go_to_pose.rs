//! Go-to-pose control of a unicycle in polar coordinates (Siegwart, Nourbakhsh &
//! Scaramuzza, *Introduction to Autonomous Mobile Robots*, §3.6.2.4): distance `ρ` to the
//! goal, bearing `α` of the goal in the base frame, and `β` the goal heading error.

use doorsim_msgs::{Pose2, Twist2, normalize_angle};
use serde::{Deserialize, Serialize};

/// Gains and limits. Stability needs `k_rho > 0`, `k_beta < 0`, `k_alpha > k_rho`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GoToPoseGains {
    /// Gain on distance, 1/s.
    pub k_rho: f64,
    /// Gain on goal bearing, 1/s.
    pub k_alpha: f64,
    /// Gain on final heading error, 1/s (negative).
    pub k_beta: f64,
    /// Largest forward speed, m/s.
    pub max_speed_mps: f64,
    /// Largest yaw rate, rad/s.
    pub max_yaw_rate_radps: f64,
    /// Distance under which the goal counts as reached, metres.
    pub position_tolerance_m: f64,
}

impl Default for GoToPoseGains {
    fn default() -> Self {
        Self {
            k_rho: 0.8,
            k_alpha: 2.0,
            k_beta: -0.4,
            max_speed_mps: 0.5,
            max_yaw_rate_radps: 1.2,
            position_tolerance_m: 0.05,
        }
    }
}

/// A go-to-pose controller.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct GoToPose {
    /// Gains and limits.
    pub gains: GoToPoseGains,
}

impl GoToPose {
    /// The twist that drives a base at `frame_from_base` towards `frame_from_goal`
    /// (both in one frame); zero once within the position tolerance.
    pub fn command(&self, frame_from_base: Pose2, frame_from_goal: Pose2) -> Twist2 {
        let g = &self.gains;
        let to_goal = frame_from_goal.translation() - frame_from_base.translation();
        let rho = to_goal.norm();
        if rho < g.position_tolerance_m {
            return Twist2::default();
        }
        let mut alpha = normalize_angle(to_goal.angle() - frame_from_base.theta);
        // Drive forward only: a goal behind is first turned towards.
        let forward = alpha.abs() <= std::f64::consts::FRAC_PI_2;
        if !forward {
            return Twist2 {
                v_mps: 0.0,
                omega_radps: (g.k_alpha * alpha).clamp(-g.max_yaw_rate_radps, g.max_yaw_rate_radps),
            };
        }
        alpha = alpha.clamp(-std::f64::consts::FRAC_PI_2, std::f64::consts::FRAC_PI_2);
        let beta = normalize_angle(frame_from_goal.theta - frame_from_base.theta - alpha);
        let v = (g.k_rho * rho).min(g.max_speed_mps);
        let omega = (g.k_alpha * alpha + g.k_beta * beta)
            .clamp(-g.max_yaw_rate_radps, g.max_yaw_rate_radps);
        Twist2 {
            v_mps: v,
            omega_radps: omega,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Integrates the unicycle under the controller.
    fn simulate(start: Pose2, goal: Pose2) -> Pose2 {
        let controller = GoToPose::default();
        let mut pose = start;
        let dt = 0.02;
        for _ in 0..3000 {
            let twist = controller.command(pose, goal);
            let heading = pose.theta + 0.5 * twist.omega_radps * dt;
            pose = Pose2::new(
                pose.x + twist.v_mps * heading.cos() * dt,
                pose.y + twist.v_mps * heading.sin() * dt,
                normalize_angle(pose.theta + twist.omega_radps * dt),
            );
        }
        pose
    }

    #[test]
    fn reaches_a_goal_ahead_and_to_the_side() {
        let end = simulate(Pose2::IDENTITY, Pose2::new(2.0, 1.0, 0.0));
        assert!((end.x - 2.0).hypot(end.y - 1.0) < 0.06, "{end:?}");
    }

    #[test]
    fn reaches_a_goal_behind() {
        let end = simulate(Pose2::IDENTITY, Pose2::new(-1.5, 0.5, 0.0));
        assert!((end.x + 1.5).hypot(end.y - 0.5) < 0.06, "{end:?}");
    }
}

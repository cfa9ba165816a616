//! A first door-traversal controller: approach the door's centre line, pass through the
//! clear opening along it, then go to the goal beyond.
//!
//! Everything is in the door frame (origin at the hinge, +x towards the lock, +y the
//! baseline's left normal; the door plane is `y = 0`). The controller learns the start
//! side from its first input and always drives to the other side.

use crate::go_to_pose::{GoToPose, GoToPoseGains};
use doorsim_msgs::{Point2, Pose2, Twist2, normalize_angle};
use serde::{Deserialize, Serialize};

/// What the traversal controller needs each tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TraversalInput {
    /// Estimated pose of the base in the door frame.
    pub door_from_base: Pose2,
    /// The clear passage along the door's x axis, `[lo, hi]` metres.
    pub passage_x_m: [f64; 2],
    /// The goal position in the door frame, metres.
    pub goal_in_door: Point2,
    /// How far before the door plane the robot must be on the centre line, metres
    /// (longer when an open leaf reaches into the start side); at least the gains' pass distance.
    pub approach_distance_m: f64,
}

/// Phase of the traversal.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TraversalState {
    /// Going to the pre-door pose on the centre line, facing the door.
    Approach,
    /// In the doorway, on the centre line, slowly.
    Pass,
    /// Beyond the door, heading for the goal.
    ToGoal,
    /// At the goal; commands are zero.
    Done,
}

/// Gains and distances of the traversal controller.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TraversalGains {
    /// Cruise speed while approaching, m/s.
    pub approach_speed_mps: f64,
    /// Speed in the doorway, m/s.
    pub pass_speed_mps: f64,
    /// Shortest distance from the door plane where the pass begins, metres.
    pub pass_distance_m: f64,
    /// Distance beyond the door plane where the pass ends, metres.
    pub exit_distance_m: f64,
    /// Distance from the pre-door pose at which the pass begins, metres.
    pub pre_door_tolerance_m: f64,
    /// Look-ahead in the doorway, metres.
    pub pass_lookahead_m: f64,
    /// Proportional gain from heading error to yaw rate, 1/s.
    pub k_heading: f64,
    /// Largest yaw rate, rad/s.
    pub max_yaw_rate_radps: f64,
    /// Heading error beyond which the base turns on the spot, radians.
    pub turn_in_place_rad: f64,
    /// Distance to the goal at which the traversal is done, metres.
    pub goal_tolerance_m: f64,
}

impl Default for TraversalGains {
    fn default() -> Self {
        Self {
            approach_speed_mps: 0.5,
            pass_speed_mps: 0.35,
            pass_distance_m: 0.9,
            exit_distance_m: 0.6,
            pre_door_tolerance_m: 0.08,
            pass_lookahead_m: 0.5,
            k_heading: 2.5,
            max_yaw_rate_radps: 1.2,
            turn_in_place_rad: 1.0,
            goal_tolerance_m: 0.08,
        }
    }
}

/// The door-traversal controller.
#[derive(Debug, Clone, PartialEq)]
pub struct DoorTraversal {
    gains: TraversalGains,
    state: TraversalState,
    /// +1 when starting on the +y side of the door plane, −1 otherwise.
    start_side: Option<f64>,
}

impl DoorTraversal {
    /// A controller in the `Approach` state.
    pub fn new(gains: TraversalGains) -> Self {
        Self {
            gains,
            state: TraversalState::Approach,
            start_side: None,
        }
    }

    /// Current phase.
    pub fn state(&self) -> TraversalState {
        self.state
    }

    /// The body twist for this tick; advances the phase.
    pub fn command(&mut self, input: &TraversalInput) -> Twist2 {
        let g = self.gains;
        let pose = input.door_from_base;
        let side = *self
            .start_side
            .get_or_insert(if pose.y >= 0.0 { 1.0 } else { -1.0 });
        // Signed distance still to go to the door plane (negative once past it).
        let before_plane = side * pose.y;
        let center_x = 0.5 * (input.passage_x_m[0] + input.passage_x_m[1]);
        let approach_distance = input.approach_distance_m.max(g.pass_distance_m);
        let toward_door = if side > 0.0 {
            -std::f64::consts::FRAC_PI_2
        } else {
            std::f64::consts::FRAC_PI_2
        };
        let pre_door = Pose2::new(center_x, side * approach_distance, toward_door);
        let at_pre_door =
            pose.translation().distance(pre_door.translation()) < g.pre_door_tolerance_m;
        self.state = match self.state {
            TraversalState::Approach
                if at_pre_door || before_plane < approach_distance - g.pre_door_tolerance_m =>
            {
                TraversalState::Pass
            }
            TraversalState::Pass if -before_plane > g.exit_distance_m => TraversalState::ToGoal,
            TraversalState::ToGoal
                if pose.translation().distance(input.goal_in_door) < g.goal_tolerance_m =>
            {
                TraversalState::Done
            }
            other => other,
        };
        match self.state {
            TraversalState::Approach => {
                let goto = GoToPose {
                    gains: GoToPoseGains {
                        max_speed_mps: g.approach_speed_mps,
                        max_yaw_rate_radps: g.max_yaw_rate_radps,
                        position_tolerance_m: 0.0,
                        ..GoToPoseGains::default()
                    },
                };
                goto.command(pose, pre_door)
            }
            TraversalState::Pass => {
                self.follow_line(pose, center_x, side, g.pass_lookahead_m, g.pass_speed_mps)
            }
            TraversalState::ToGoal => {
                let goto = GoToPose {
                    gains: GoToPoseGains {
                        max_speed_mps: g.approach_speed_mps,
                        max_yaw_rate_radps: g.max_yaw_rate_radps,
                        position_tolerance_m: 0.5 * g.goal_tolerance_m,
                        k_beta: 0.0,
                        ..GoToPoseGains::default()
                    },
                };
                goto.command(pose, Pose2::from_parts(input.goal_in_door, toward_door))
            }
            TraversalState::Done => Twist2::default(),
        }
    }

    /// Pure pursuit of the line `x = center_x`, travelling towards `-side · y`.
    fn follow_line(
        &self,
        pose: Pose2,
        center_x: f64,
        side: f64,
        lookahead_m: f64,
        speed_mps: f64,
    ) -> Twist2 {
        let g = self.gains;
        let carrot = Point2::new(center_x, pose.y - side * lookahead_m);
        let heading = (carrot - pose.translation()).angle();
        let error = normalize_angle(heading - pose.theta);
        let omega = (g.k_heading * error).clamp(-g.max_yaw_rate_radps, g.max_yaw_rate_radps);
        let v = if error.abs() > g.turn_in_place_rad {
            0.0
        } else {
            speed_mps * error.cos().powi(2)
        };
        Twist2 {
            v_mps: v,
            omega_radps: omega,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unicycle_passes_the_door_on_its_centre_line_and_stops_at_the_goal() {
        let mut controller = DoorTraversal::new(TraversalGains::default());
        let mut pose = Pose2::new(0.2, -2.0, 0.9);
        let input = |pose| TraversalInput {
            door_from_base: pose,
            passage_x_m: [0.04, 0.9],
            goal_in_door: Point2::new(0.47, 1.5),
            approach_distance_m: 1.2,
        };
        let dt = 0.02;
        let mut crossing_x = None;
        for _ in 0..2000 {
            let twist = controller.command(&input(pose));
            let next = Pose2::new(
                pose.x + twist.v_mps * pose.theta.cos() * dt,
                pose.y + twist.v_mps * pose.theta.sin() * dt,
                normalize_angle(pose.theta + twist.omega_radps * dt),
            );
            if pose.y < 0.0 && next.y >= 0.0 {
                crossing_x = Some(next.x);
            }
            pose = next;
        }
        assert_eq!(controller.state(), TraversalState::Done);
        let crossing_x = crossing_x.unwrap_or(f64::NAN);
        assert!((crossing_x - 0.47).abs() < 0.02, "crossed at {crossing_x}");
        assert!(
            pose.translation().distance(Point2::new(0.47, 1.5)) < 0.08,
            "{pose:?}"
        );
    }
}

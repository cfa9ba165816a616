//! The `rgbd` stack: seed 003's recogniser on the depth camera as the door estimator of
//! the traversal stage machine, and its gating (seed 003 §1: doors and stairs are the
//! landmarks a robot must know; here their state decides what the base may do).
//!
//! - The recognised door corrects the door database's pose (see
//!   [`doorsim_perception::rgbd::estimator`]).
//! - A door voted closed stops a robot without an arm before it: the trial ends as
//!   `door_closed:STAGE`. A robot with an arm hands over to the unlatch and push stages,
//!   as for every closed door it estimates.
//! - The base lines up on the door's centre line [`LINE_UP_DISTANCE_M`] before it, facing
//!   it, so that its last sightings on the way in hold both jambs: a fixed Kinect's 62°
//!   view loses the jambs of a 1.1 m door within about 0.9 m, and Table 1's box (±0.6 m)
//!   holds them only when the door is nearly straight ahead.
//! - Stairs recognised in the base's path are a hazard: forward motion that would bring the
//!   footprint within [`StairsGuard::keep_out_m`] of a nosing is refused (turning is not),
//!   and a base held that way for [`StairsGuard::hold_s`] ends as `stairs_ahead:STAGE`.

use crate::door_stack::{Aim, draw_targets, estimator_input, goal_in_door};
use crate::pipeline::{Pipeline, SensorNeeds};
use crate::stack::{RobotStack, StackConfig, StackStatus};
use doorsim_control::{DoorView, StageFailure, StageName, StageStatus, TraversalMachine};
use doorsim_msgs::draw::Canvas;
use doorsim_msgs::{Commands, Observations, Point2, Twist2};
use doorsim_perception::rgbd::{Landmark, RgbdDoorEstimator, RgbdEstimatorConfig, RgbdGate};
use doorsim_perception::{DoorEstimate, DoorEstimator};

/// How far before the door plane the base lines up on the centre line, metres.
pub const LINE_UP_DISTANCE_M: f64 = 1.4;

/// How the base keeps off stairs it has recognised.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StairsGuard {
    /// Least distance from the footprint's front to a nosing ahead, metres.
    pub keep_out_m: f64,
    /// Half-width of the path ahead beyond the footprint's radius, metres.
    pub margin_m: f64,
    /// How long the base may be held before the trial ends as `stairs_ahead`, seconds.
    pub hold_s: f64,
}

impl Default for StairsGuard {
    fn default() -> Self {
        Self {
            keep_out_m: 0.5,
            margin_m: 0.1,
            hold_s: 2.0,
        }
    }
}

impl StairsGuard {
    /// Whether driving forward brings a base of `radius_m` towards a stairs segment
    /// (base frame) nearer than the keep-out distance.
    fn blocks(&self, stairs_in_base: &[[Point2; 2]], radius_m: f64) -> bool {
        let half_width = radius_m + self.margin_m;
        let reach = radius_m + self.keep_out_m;
        stairs_in_base.iter().any(|[a, b]| {
            (0..=10).any(|k| {
                let p = *a + (*b - *a).scale(f64::from(k) / 10.0);
                p.x > 0.0 && p.x < reach && p.y.abs() < half_width
            })
        })
    }
}

/// Seed 003's recogniser in front of the stage machine, with its gating.
pub struct RgbdStack {
    estimator: RgbdDoorEstimator,
    machine: TraversalMachine,
    aim: Aim,
    has_arm: bool,
    robot_radius_m: f64,
    guard: StairsGuard,
    estimate: Option<DoorEstimate>,
    /// Since when the guard has held the base, seconds.
    held_since_s: Option<f64>,
    /// Why the gating stopped the robot, once it has.
    stopped: Option<StageFailure>,
}

impl RgbdStack {
    /// The stack for `config` (its stage machine, footprint and arm).
    pub fn new(config: &StackConfig) -> Self {
        let estimator_config = RgbdEstimatorConfig {
            recogniser: doorsim_perception::rgbd::RgbdConfig {
                seed: config.perception_seed,
                ndf: doorsim_perception::rgbd::NarrowDownFilter {
                    x_m: [-0.8, 0.8],
                    ..Default::default()
                },
                ..Default::default()
            },
            ..Default::default()
        };
        Self {
            estimator: RgbdDoorEstimator::new(estimator_config),
            machine: TraversalMachine::new(config.gains, config.timeouts, config.has_arm)
                .with_arm(config.arm.clone()),
            aim: Aim::of(config),
            has_arm: config.has_arm,
            robot_radius_m: config.robot_radius_m,
            guard: StairsGuard::default(),
            estimate: None,
            held_since_s: None,
            stopped: None,
        }
    }

    /// Whether a closed door (as `gate` has it) must stop the robot in `stage`: it has no
    /// arm and is still before the door.
    fn stops_for_closed_door(&self, gate: &RgbdGate, stage: StageName) -> bool {
        !self.has_arm
            && gate.door == Some(Landmark::ClosedDoor)
            && matches!(
                stage,
                StageName::Detect | StageName::Align | StageName::Pass
            )
    }

    /// `twist` with forward motion refused towards the stairs `gate` holds; ends the trial
    /// when the base has been held too long.
    fn guard_stairs(
        &mut self,
        gate: &RgbdGate,
        twist: Twist2,
        stamp_s: f64,
        stage: StageName,
    ) -> Twist2 {
        if twist.v_mps <= 0.0 || !self.guard.blocks(&gate.stairs_in_base, self.robot_radius_m) {
            self.held_since_s = None;
            return twist;
        }
        let since = *self.held_since_s.get_or_insert(stamp_s);
        if stamp_s - since >= self.guard.hold_s {
            self.stopped = Some(StageFailure::StairsAhead(stage));
        }
        Twist2 {
            v_mps: 0.0,
            ..twist
        }
    }
}

impl RobotStack for RgbdStack {
    fn name(&self) -> &'static str {
        Pipeline::Rgbd.name()
    }

    fn sensors(&self) -> SensorNeeds {
        Pipeline::Rgbd.needs()
    }

    fn tick(&mut self, obs: &Observations) -> Commands {
        self.estimate = self.estimator.estimate(&estimator_input(obs)).ok();
        if self.stopped.is_some() {
            return Commands::default();
        }
        let gate = self.estimator.gate();
        let stage = self.machine.stage();
        if self.stops_for_closed_door(&gate, stage) {
            self.stopped = Some(StageFailure::DoorClosed(stage));
            return Commands::default();
        }
        let goal_in_door = goal_in_door(obs);
        let view = self
            .estimate
            .map(|e| self.aim.view(&obs.door, goal_in_door, &e))
            .map(|v| DoorView {
                approach_distance_m: v.approach_distance_m.max(LINE_UP_DISTANCE_M),
                ..v
            });
        let out = self
            .machine
            .tick(obs.stamp_s, view.as_ref(), obs.arm.as_ref());
        let base = self.guard_stairs(&gate, out.twist, obs.stamp_s, self.machine.stage());
        if self.stopped.is_some() {
            return Commands::default();
        }
        Commands {
            base,
            head: None,
            arm: out.arm,
        }
    }

    fn status(&self) -> StackStatus {
        let (stage, status) = match self.stopped {
            Some(failure) => (failure.stage(), StageStatus::Failed(failure)),
            None => (self.machine.stage(), self.machine.status()),
        };
        StackStatus {
            stage,
            status,
            estimate: self.estimate,
            retries: self.machine.retries(),
        }
    }

    fn draw(&self, canvas: &mut dyn Canvas) {
        self.estimator.draw(canvas);
        if let Some(t) = self.machine.targets() {
            draw_targets(canvas, &t);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stairs_block_the_path_ahead_only_within_the_keep_out_and_the_footprints_width() {
        let guard = StairsGuard::default();
        let across = |x: f64, y0: f64, y1: f64| [Point2::new(x, y0), Point2::new(x, y1)];
        // A nosing 0.6 m ahead of a 0.18 m base: within 0.18 + 0.5.
        assert!(guard.blocks(&[across(0.6, -0.5, 0.5)], 0.18));
        // 0.8 m ahead: outside the keep-out.
        assert!(!guard.blocks(&[across(0.8, -0.5, 0.5)], 0.18));
        // Beside the path, or behind the base.
        assert!(!guard.blocks(&[across(0.5, 0.4, 1.0)], 0.18));
        assert!(!guard.blocks(&[across(-0.3, -0.5, 0.5)], 0.18));
    }
}

//! The door-traversal stack: a door estimator feeding the traversal stage machine.

use crate::pipeline::{Pipeline, SensorNeeds};
use crate::stack::{RobotStack, StackConfig, StackStatus};
use doorsim_control::{DoorView, LeafInBase, TraversalMachine};
use doorsim_msgs::draw::{Canvas, DrawFrame, Rgba, Shape};
use doorsim_msgs::{Commands, DoorEntry, Observations, Point2, Pose2};
use doorsim_perception::{DoorEstimate, DoorEstimator, EstimatorInput};

/// A door estimator and the stage machine, wired as every registered pipeline is.
pub struct DoorStack {
    pipeline: Pipeline,
    estimator: Box<dyn DoorEstimator>,
    machine: TraversalMachine,
    aim: Aim,
    estimate: Option<DoorEstimate>,
}

impl DoorStack {
    /// `estimator` in front of a stage machine set up as `config` says.
    pub fn new(
        pipeline: Pipeline,
        estimator: Box<dyn DoorEstimator>,
        config: &StackConfig,
    ) -> Self {
        Self {
            pipeline,
            estimator,
            machine: TraversalMachine::new(config.gains, config.timeouts, config.has_arm)
                .with_arm(config.arm.clone()),
            aim: Aim::of(config),
            estimate: None,
        }
    }
}

/// How a stack aims through a door: whether the base may push the leaf, and the radius
/// of the circle about the base origin that holds its footprint, metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Aim {
    pub allow_leaf_contact: bool,
    pub robot_radius_m: f64,
}

impl Aim {
    pub(crate) fn of(config: &StackConfig) -> Self {
        Self {
            allow_leaf_contact: config.allow_leaf_contact,
            robot_radius_m: config.robot_radius_m,
        }
    }

    /// The door as the stage machines need it, from an estimate.
    pub(crate) fn view(
        &self,
        door: &DoorEntry,
        goal_in_door: Point2,
        e: &DoorEstimate,
    ) -> DoorView {
        // A leaf the robot may push ends up about fully open: aim for that passage.
        let passage_angle_rad = if self.allow_leaf_contact {
            e.opening_angle_rad.max(std::f64::consts::FRAC_PI_2)
        } else {
            e.opening_angle_rad
        };
        DoorView {
            door_from_base: e.door_from_base,
            passage_x_m: door.clear_passage_x(passage_angle_rad),
            goal_in_door,
            approach_distance_m: self.approach_distance_m(
                door,
                e.opening_angle_rad,
                e.door_from_base,
            ),
            opening_angle_rad: e.opening_angle_rad,
            leaf: leaf_in_base(door, e),
        }
    }

    /// Distance before the door plane at which the robot must be on the centre line: an
    /// open leaf on the start side must be passed first (its reach · sin θ plus the
    /// footprint and a margin), metres.
    fn approach_distance_m(
        &self,
        door: &DoorEntry,
        opening_angle_rad: f64,
        door_from_base: Pose2,
    ) -> f64 {
        const MARGIN_M: f64 = 0.15;
        if on_swing_side(door, door_from_base) && !self.allow_leaf_contact {
            let reach = door.geometry.leaf_reach()
                * opening_angle_rad.min(std::f64::consts::FRAC_PI_2).sin();
            reach + self.robot_radius_m + MARGIN_M
        } else {
            0.0
        }
    }
}

/// Whether the base at `door_from_base` is on the side the leaf swings towards.
fn on_swing_side(door: &DoorEntry, door_from_base: Pose2) -> bool {
    door_from_base.y * door.swing_sign() > 0.0
}

/// The goal in the door frame of the database entry, metres.
pub(crate) fn goal_in_door(obs: &Observations) -> Point2 {
    obs.door
        .map_from_door()
        .inverse()
        .transform_point(obs.goal_in_map)
}

/// The leaf as the arm needs it, base frame: the handle pivot `handle_offset` in from
/// the leaf's free corner towards the hinge at `handle_height`, on the face towards the
/// robot, and the direction to the hinge (seed 000's keypoints plus the door database's
/// handle offsets, §2). The corner keypoint lies on the swing-side face; from the other
/// side the robot's face is a leaf thickness nearer.
fn leaf_in_base(door: &DoorEntry, e: &DoorEstimate) -> LeafInBase {
    let k = &e.keypoints_in_base;
    let along = k.hinge - k.corner;
    let length = along.norm().max(1e-9);
    let toward_hinge = along.scale(1.0 / length);
    let at = k.corner + toward_hinge.scale(door.geometry.handle_offset);
    let mut leaf = LeafInBase {
        handle_m: [at.x, at.y, door.geometry.handle_height],
        toward_hinge,
        handle_radius_m: (length - door.geometry.handle_offset).max(0.0),
    };
    if !on_swing_side(door, e.door_from_base) {
        let shift = leaf.normal_to_robot().scale(door.geometry.leaf_thickness);
        leaf.handle_m[0] += shift.x;
        leaf.handle_m[1] += shift.y;
    }
    leaf
}

impl RobotStack for DoorStack {
    fn name(&self) -> &'static str {
        self.pipeline.name()
    }

    fn sensors(&self) -> SensorNeeds {
        self.pipeline.needs()
    }

    fn tick(&mut self, obs: &Observations) -> Commands {
        self.estimate = self.estimator.estimate(&estimator_input(obs)).ok();
        let goal_in_door = goal_in_door(obs);
        let view = self
            .estimate
            .map(|e| self.aim.view(&obs.door, goal_in_door, &e));
        let out = self
            .machine
            .tick(obs.stamp_s, view.as_ref(), obs.arm.as_ref());
        Commands {
            base: out.twist,
            head: None,
            arm: out.arm,
        }
    }

    fn status(&self) -> StackStatus {
        StackStatus {
            stage: self.machine.stage(),
            status: self.machine.status(),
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

/// What an estimator reads of one tick's observations.
pub(crate) fn estimator_input(obs: &Observations) -> EstimatorInput<'_> {
    EstimatorInput {
        stamp_s: obs.stamp_s,
        door: &obs.door,
        believed_map_from_base: obs.believed_map_from_base(),
        odom_from_base: obs.odom_from_base,
        map_from_odom: obs.map_from_odom,
        scan: obs.scan.as_ref(),
        base_from_laser: obs.base_from_laser,
        camera: obs.camera.as_ref(),
        truth: obs.truth.as_ref(),
    }
}

/// The pre-door pose (a point and a 0.3 m heading line) and the tracked centre line, in
/// the base frame through the estimate they were computed with.
pub(crate) fn draw_targets(canvas: &mut dyn Canvas, t: &doorsim_control::TrackedTargets) {
    let base_from_door = t.door_from_base.inverse();
    let to_base = |p: Point2| base_from_door.transform_point(p);
    let pre = t.pre_door_in_door;
    let ahead = pre.transform_point(Point2::new(0.3, 0.0));
    canvas.draw(
        DrawFrame::Base,
        "control/pre_door_pose",
        Shape::Points {
            points: vec![to_base(pre.translation())],
            colour: Rgba::BLUE,
            radius_m: 0.04,
            labels: vec!["pre-door".into()],
        },
    );
    canvas.draw(
        DrawFrame::Base,
        "control/pre_door_heading",
        Shape::Lines {
            strips: vec![vec![to_base(pre.translation()), to_base(ahead)]],
            colour: Rgba::BLUE,
        },
    );
    canvas.draw(
        DrawFrame::Base,
        "control/tracked_line",
        Shape::Lines {
            strips: vec![t.line_in_door.iter().map(|p| to_base(*p)).collect()],
            colour: Rgba::BLUE,
        },
    );
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use doorsim_control::{StageName, StageStatus, StageTimeouts, TraversalGains};
    use doorsim_msgs::hal::{FakeOdometry, Localiser, WheelOdometer};
    use doorsim_msgs::{DoorGeometry, DoorState, DoorTruth, GroundTruth, OpeningDirection, Twist2};

    /// An 0.9 m door in the wall y = 0, hinge at the origin, opening to +y.
    fn door() -> DoorEntry {
        DoorEntry {
            id: "d".into(),
            hinge: Point2::new(0.0, 0.0),
            lock: Point2::new(0.9, 0.0),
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

    /// Observations from fake odometry, with ground truth when `truth` is set.
    pub(crate) fn observations(odometry: &FakeOdometry, truth: bool) -> Observations {
        let door = door();
        let angle = std::f64::consts::FRAC_PI_2;
        let map_from_base = odometry.map_from_odom() * odometry.odom_from_base();
        Observations {
            stamp_s: 0.0,
            odom_from_base: odometry.odom_from_base(),
            map_from_odom: odometry.map_from_odom(),
            scan: None,
            base_from_laser: Pose2::default(),
            camera: None,
            sonar: None,
            head: None,
            arm: None,
            goal_in_map: Point2::new(0.45, 1.5),
            truth: truth.then(|| GroundTruth {
                map_from_base,
                door: DoorTruth {
                    id: door.id.clone(),
                    opening_angle_rad: angle,
                    latched: false,
                    state: DoorState::from_angle(angle, false),
                    keypoints_in_map: door.keypoints_in_map(angle),
                },
            }),
            door,
        }
    }

    fn stack(pipeline: Pipeline) -> Box<dyn RobotStack> {
        pipeline.build(&StackConfig {
            pipeline,
            perception_seed: 1,
            allow_leaf_contact: false,
            robot_radius_m: 0.3,
            has_arm: false,
            has_sonar: false,
            arm: None,
            gains: TraversalGains::default(),
            timeouts: StageTimeouts::default(),
        })
    }

    pub(crate) fn two_metres_before_the_door() -> FakeOdometry {
        FakeOdometry {
            odom_from_base: Pose2::new(0.45, -2.0, std::f64::consts::FRAC_PI_2),
            map_from_odom: Pose2::default(),
        }
    }

    #[test]
    fn the_oracle_stack_aligns_on_its_first_tick_with_ground_truth() {
        let mut oracle = stack(Pipeline::Oracle);
        let commands = oracle.tick(&observations(&two_metres_before_the_door(), true));
        let status = oracle.status();
        assert_eq!(
            (status.stage, status.status),
            (StageName::Align, StageStatus::Running)
        );
        assert!(commands.base.v_mps > 0.0, "{commands:?}");
        assert!(status.estimate.is_some());
    }

    #[test]
    fn the_oracle_stack_without_ground_truth_stays_in_detect_and_stands_still() {
        let mut oracle = stack(Pipeline::Oracle);
        let commands = oracle.tick(&observations(&two_metres_before_the_door(), false));
        assert_eq!(oracle.status().stage, StageName::Detect);
        assert_eq!(commands.base, Twist2::default());
    }

    #[test]
    fn dead_reckoning_aims_for_the_database_door_through_the_believed_pose() {
        let mut dead_reckoning = stack(Pipeline::DeadReckoning);
        let commands = dead_reckoning.tick(&observations(&two_metres_before_the_door(), false));
        let estimate = dead_reckoning.status().estimate.map(|e| e.door_from_base);
        // The believed base is 0.45 m along the door and 2 m before its plane, facing it.
        let at = estimate.map(|p| (p.x, p.y));
        assert!(
            at.is_some_and(|(x, y)| (x - 0.45).abs() < 1e-9 && (y + 2.0).abs() < 1e-9),
            "{at:?}"
        );
        assert!(commands.base.v_mps > 0.0);
    }
}

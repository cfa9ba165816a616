//! Seed 001's vision-based door traversal as a robot stack: the VDT estimator on the
//! grey images of the pan-tilt camera and wheel odometry, and the five-state behaviour
//! that drives the base and points the head.

use crate::door_stack::{Aim, estimator_input, goal_in_door};
use crate::pipeline::{Pipeline, SensorNeeds};
use crate::sonar_fusion::SonarFusion;
use crate::stack::{RobotStack, StackConfig, StackStatus};
use doorsim_control::{StageStatus, VdtBehaviour, VdtGains, VdtInput, VisionUse};
use doorsim_msgs::draw::{Canvas, DrawFrame, Shape};
use doorsim_msgs::{Commands, Observations, Point2};
use doorsim_perception::{DoorEstimate, DoorEstimator, EstimatorInput, VdtConfig, VdtEstimator};

/// The VDT stack.
pub struct VdtStack {
    estimator: VdtEstimator,
    behaviour: VdtBehaviour,
    aim: Aim,
    estimate: Option<DoorEstimate>,
    /// Where the camera sat on the base in the latest frame, metres.
    camera_in_base: Point2,
    /// The camera's height above the floor in the latest frame, metres.
    camera_height_m: f64,
    /// What the behaviour asked vision to do with the frames of this tick.
    vision: VisionUse,
    /// The sonar door traverser fused in near the door, when the robot has a ring.
    sonar: Option<SonarFusion>,
}

impl VdtStack {
    /// The stack `config` describes, with the paper's tuning.
    pub fn new(config: &StackConfig) -> Self {
        Self {
            estimator: VdtEstimator::new(VdtConfig::default()),
            behaviour: VdtBehaviour::new(VdtGains::default(), config.timeouts),
            aim: Aim::of(config),
            estimate: None,
            camera_in_base: Point2::new(0.15, 0.0),
            camera_height_m: 0.0,
            vision: VisionUse::Track,
            sonar: config
                .has_sonar
                .then(|| SonarFusion::new(config.robot_radius_m)),
        }
    }

    /// Puts the estimator in the mode the behaviour asks for the next frames, and takes
    /// the estimate that the change makes (an initial search that ends commits its
    /// hypothesis, the near looks' end moves the door): the estimate this tick reports,
    /// the next stage's entry for triage, is then the one that stage drives on.
    fn use_vision(&mut self, vision: VisionUse, obs: &Observations) {
        self.vision = vision;
        self.estimator.near_look(matches!(
            vision,
            VisionUse::NearSettling | VisionUse::NearLook
        ));
        self.estimator.search(vision == VisionUse::Search);
        self.estimator.freeze(matches!(
            vision,
            VisionUse::Frozen | VisionUse::NearSettling
        ));
        let input = EstimatorInput {
            camera: None,
            ..estimator_input(obs)
        };
        self.estimate = self.estimator.estimate(&input).ok();
    }
}

impl RobotStack for VdtStack {
    fn name(&self) -> &'static str {
        Pipeline::Vdt.name()
    }

    fn sensors(&self) -> SensorNeeds {
        Pipeline::Vdt.needs()
    }

    fn tick(&mut self, obs: &Observations) -> Commands {
        self.estimate = self.estimator.estimate(&estimator_input(obs)).ok();
        if let Some(sonar) = &mut self.sonar {
            sonar.observe(obs.sonar.as_ref());
        }
        if let Some(frame) = &obs.camera {
            let [x, y, z] = frame.base_from_optical.translation_m;
            self.camera_in_base = Point2::new(x, y);
            self.camera_height_m = z;
        }
        let Some(estimate) = self.estimate else {
            return Commands::default();
        };
        let input = VdtInput {
            stamp_s: obs.stamp_s,
            view: self.aim.view(&obs.door, goal_in_door(obs), &estimate),
            head: obs.head,
            new_frame: obs.camera.is_some() && self.vision != VisionUse::Frozen,
            converged: self.estimator.door_found(),
            camera_in_base: self.camera_in_base,
            camera_height_m: self.camera_height_m,
            hypothesis_in_base: obs.camera.as_ref().and_then(|_| {
                let (centre_in_odom, p) = self.estimator.latest_hypothesis()?;
                Some((
                    obs.odom_from_base.inverse().transform_point(centre_in_odom),
                    p,
                ))
            }),
        };
        let mut out = self.behaviour.tick(&input);
        if let (Some(sonar), Some(side)) = (&self.sonar, self.behaviour.side())
            && out.status == StageStatus::Running
        {
            out.twist = sonar.fuse(self.behaviour.stage(), &input.view, side, out.twist);
        }
        if out.vision != self.vision {
            self.use_vision(out.vision, obs);
        }
        Commands {
            base: out.twist,
            head: out.head,
            arm: None,
        }
    }

    fn status(&self) -> StackStatus {
        StackStatus {
            stage: self.behaviour.stage(),
            status: self.behaviour.status(),
            estimate: self.estimate,
            retries: 0,
        }
    }

    fn draw(&self, canvas: &mut dyn Canvas) {
        self.estimator.draw(canvas);
        let best = self.estimator.tracked().first().map_or(0.0, |h| h.p);
        canvas.draw(
            DrawFrame::Base,
            "perception/vdt/best_p",
            Shape::Scalar(best),
        );
    }
}

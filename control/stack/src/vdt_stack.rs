//! Seed 001's vision-based door traversal as a robot stack: the VDT estimator on the
//! grey images of the pan-tilt camera and wheel odometry, and the five-state behaviour
//! that drives the base and points the head.

use crate::door_stack::{Aim, estimator_input, goal_in_door};
use crate::pipeline::{Pipeline, SensorNeeds};
use crate::sonar_fusion::SonarFusion;
use crate::stack::{RobotStack, StackConfig, StackStatus};
use doorsim_control::{StageStatus, VdtBehaviour, VdtGains, VdtInput};
use doorsim_msgs::draw::{Canvas, DrawFrame, Shape};
use doorsim_msgs::{Commands, Observations, Point2};
use doorsim_perception::{DoorEstimate, DoorEstimator, VdtConfig, VdtEstimator};

/// The VDT stack.
pub struct VdtStack {
    estimator: VdtEstimator,
    behaviour: VdtBehaviour,
    aim: Aim,
    estimate: Option<DoorEstimate>,
    /// Where the camera sat on the base in the latest frame, metres.
    camera_in_base: Point2,
    freeze_vision: bool,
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
            freeze_vision: false,
            sonar: config
                .has_sonar
                .then(|| SonarFusion::new(config.robot_radius_m)),
        }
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
        self.estimator.freeze(self.freeze_vision);
        self.estimate = self.estimator.estimate(&estimator_input(obs)).ok();
        if let Some(sonar) = &mut self.sonar {
            sonar.observe(obs.sonar.as_ref());
        }
        if let Some(frame) = &obs.camera {
            let [x, y, _] = frame.base_from_optical.translation_m;
            self.camera_in_base = Point2::new(x, y);
        }
        let Some(estimate) = self.estimate else {
            return Commands::default();
        };
        let input = VdtInput {
            stamp_s: obs.stamp_s,
            view: self.aim.view(&obs.door, goal_in_door(obs), &estimate),
            head: obs.head,
            new_frame: obs.camera.is_some() && !self.freeze_vision,
            converged: self.estimator.converged(),
            camera_in_base: self.camera_in_base,
        };
        let mut out = self.behaviour.tick(&input);
        if let Some(sonar) = &mut self.sonar
            && out.status == StageStatus::Running
        {
            out.twist = sonar.fuse(self.behaviour.stage(), &input.view, out.twist);
        }
        debug_print(self, obs, &estimate);
        self.freeze_vision = out.freeze_vision;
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

/// Temporary tuning aid: estimate against ground truth on stderr when `VDT_DEBUG` is set.
fn debug_print(stack: &VdtStack, obs: &Observations, estimate: &DoorEstimate) {
    if std::env::var_os("VDT_DEBUG").is_some() && obs.camera.is_some() {
        if let Some(t) = &obs.truth {
            let truth = obs.door.map_from_door().inverse() * t.map_from_base;
            let e = estimate.door_from_base;
            let c = Point2::new(0.5 * obs.door.width(), 0.0);
            let ce = e.inverse().transform_point(c);
            let ct = truth.inverse().transform_point(c);
            if let Some(frame) = &obs.camera {
                use doorsim_perception::vdt::model::{
                    FrameModel, isometry, isometry_planar, predict,
                };
                let model = FrameModel::new(&obs.door, 2.05);
                let d_true = isometry_planar(truth) * isometry(&frame.base_from_optical);
                let d_est = isometry_planar(e) * isometry(&frame.base_from_optical);
                let pt = predict(&model, &d_true, &frame.intrinsics, 0.0)
                    .map(|p| (p.object_u_px.round(), p.object_w_px.round()));
                let pe = predict(&model, &d_est, &frame.intrinsics, 0.0)
                    .map(|p| (p.object_u_px.round(), p.object_w_px.round()));
                let hs: Vec<_> = stack
                    .estimator
                    .report()
                    .hypotheses
                    .iter()
                    .map(|h| (h.x_px.round(), h.w_px.round(), (h.p * 10.0).round() / 10.0))
                    .collect();
                eprintln!("OBJ true={pt:?} pred={pe:?} hyps={hs:?}");
            }
            eprint!(
                "centre_in_base est=({:.3},{:.3}) true=({:.3},{:.3}) ",
                ce.x, ce.y, ct.x, ct.y
            );
            let r = stack.estimator.report();
            eprintln!(
                "t={:.2} {:?} est=({:.3},{:.3},{:.1}) true=({:.3},{:.3},{:.1}) err=({:+.3},{:+.3}) segs={} pre={} pred={} tab={} hyps={} best={:?} pan={:?}",
                obs.stamp_s,
                stack.behaviour.stage(),
                e.x,
                e.y,
                e.theta.to_degrees(),
                truth.x,
                truth.y,
                truth.theta.to_degrees(),
                e.x - truth.x,
                e.y - truth.y,
                r.extracted.len(),
                r.preselected.len(),
                r.predicted.len(),
                r.table_entries,
                r.hypotheses.len(),
                stack
                    .estimator
                    .tracked()
                    .first()
                    .map(|h| (h.p * 10.0).round() / 10.0),
                obs.head.map(|h| h.pan_rad.to_degrees().round()),
            );
        }
    }
}

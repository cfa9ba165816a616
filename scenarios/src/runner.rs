//! One trial: the sim ↔ perception ↔ control loop at fixed rates, scored.
//!
//! Per physics step (`dt_s`): the LiDAR scans when its period is due, the estimator and
//! controller run when the control period is due and set the wheel commands, physics
//! steps, odometry integrates, and the scorer checks contacts, progress and success.

use crate::record::{RecordConfig, RecordError, TickView, TrialRecorder};
use crate::scenario::{Pipeline, Scenario, Stream};
use doorsim_control::{
    DiffDriveKinematics, DoorTraversal, TraversalGains, TraversalInput, TraversalState,
    WheelRateLimiter,
};
use doorsim_msgs::image::DepthImage;
use doorsim_msgs::{LaserScan, Point2, Pose2, WheelSpeeds};
use doorsim_perception::depth_scan::virtual_scan;
use doorsim_perception::laser::{LaserEstimator, LaserEstimatorConfig};
use doorsim_perception::{
    DoorEstimator, EstimatorInput, GroundTruth, MapPriorEstimator, OracleEstimator,
};
use doorsim_sim::{Contact, Lidar, Odometry, Sim, SimError, SurfaceKind};
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// Seed 001 §4's safety distance to the frame, metres.
pub const SAFETY_DISTANCE_M: f64 = 0.06;
/// Seed 001 §4's centring tolerance at the door plane, metres.
pub const CENTERING_TOLERANCE_M: f64 = 0.05;
/// Clearance is measured while the robot centre is this close to the door plane, metres.
const PASSAGE_HALF_LENGTH_M: f64 = 1.0;
/// A robot that moves less than this in the stuck window is stuck, metres.
const STUCK_DISTANCE_M: f64 = 0.02;

/// How a trial ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    /// Through the door and in the goal region without collision.
    Success,
    /// Anything else; see the reason.
    Failure,
}

/// The collision that ended a trial.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CollisionReport {
    /// When, seconds.
    pub time_s: f64,
    /// Where on the robot, map frame, metres.
    pub point_in_map: Point2,
    /// What was hit: wall, frame, door_leaf, obstacle.
    pub surface: SurfaceKind,
    /// Index of that wall, door or obstacle in the scenario.
    pub index: u32,
}

/// One trial's result: a line of `results.jsonl`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrialResult {
    /// Scenario name.
    pub scenario: String,
    /// Pipeline name.
    pub pipeline: Pipeline,
    /// Trial index within the scenario.
    pub trial: u64,
    /// Trial seed (derived from the scenario seed and the trial index).
    pub seed: u64,
    /// Outcome.
    pub outcome: Outcome,
    /// Failure reason: `collision:<what>`, `timeout`, `stuck`, `goal_missed`, `start_in_collision`.
    pub reason: Option<String>,
    /// Simulated time at the end, seconds.
    pub time_s: f64,
    /// Length of the true path, metres.
    pub path_length_m: f64,
    /// Smallest footprint-to-frame distance while passing, metres.
    pub min_clearance_m: Option<f64>,
    /// |x − x_centre| of the robot centre where it crossed the door plane, metres.
    pub lateral_deviation_m: Option<f64>,
    /// Contacts that began during the trial (allowed leaf pushes included).
    pub contacts: u32,
    /// The ending collision, if any.
    pub collision: Option<CollisionReport>,
    /// True start pose, map.
    pub start: Pose2,
    /// Believed start pose, map.
    pub believed_start: Pose2,
    /// Initial opening angle of the task door, degrees.
    pub door_angle_deg: f64,
    /// Final controller state.
    pub controller_state: TraversalState,
    /// Wall-clock time of the trial, seconds (the only non-deterministic field).
    pub wall_time_s: f64,
}

fn estimator_for(scenario: &Scenario, pipeline: Pipeline, trial: u64) -> Box<dyn DoorEstimator> {
    match pipeline {
        Pipeline::Oracle => Box::new(OracleEstimator),
        Pipeline::DeadReckoning => Box::new(MapPriorEstimator::default()),
        Pipeline::Laser | Pipeline::Depth => Box::new(LaserEstimator::new(
            LaserEstimatorConfig::default(),
            scenario.rng(trial, Stream::Perception),
        )),
    }
}

/// A trial in progress, exposed so `snapshot` can stop it at a time.
pub struct Trial<'a> {
    scenario: &'a Scenario,
    pipeline: Pipeline,
    trial: u64,
    /// The simulation.
    pub sim: Sim,
    /// The LiDAR.
    pub lidar: Lidar,
    /// The latest scan.
    pub last_scan: Option<LaserScan>,
    odometry: Odometry,
    map_from_odom: Pose2,
    estimator: Box<dyn DoorEstimator>,
    controller: DoorTraversal,
    kinematics: DiffDriveKinematics,
    limiter: WheelRateLimiter,
    lidar_rng: rand_chacha::ChaCha8Rng,
    odometry_rng: rand_chacha::ChaCha8Rng,
    next_scan_s: f64,
    next_control_s: f64,
    goal_in_door: Point2,
    /// The task door's frame from the map, fixed for the trial.
    door_from_map: Pose2,
    /// Footprint outline points in the base frame, for the success check.
    footprint_in_base: Vec<Point2>,
    goal_side: f64,
    start: Pose2,
    believed_start: Pose2,
    door_angle_deg: f64,
    path_length_m: f64,
    min_clearance_m: Option<f64>,
    lateral_deviation_m: Option<f64>,
    contacts: u32,
    stuck_anchor: (f64, Point2),
    ended: Option<(Outcome, Option<String>, Option<CollisionReport>)>,
    /// The recording, when this trial is recorded (an observer only).
    recorder: Option<TrialRecorder>,
    /// Whether `last_scan` arrived since the last control tick.
    scan_is_new: bool,
    /// The camera, rendered only for a consumer: the recording or the depth pipeline.
    camera: Option<CameraSensor>,
    /// Where the latest scan was taken on the base: the LiDAR mount, or the depth
    /// pipeline's camera.
    base_from_scan: Pose2,
}

impl CameraSensor {
    /// The scenario's camera for trial `trial`, if it has one.
    fn new(scenario: &Scenario, trial: u64) -> Option<Self> {
        let config = scenario.camera.as_ref()?;
        let mut head = doorsim_render::PanTilt::new(config.head.clone());
        head.set_waist_rad(config.waist_rad);
        head.command(config.pan_tilt_rad[0], config.pan_tilt_rad[1]);
        Some(CameraSensor {
            config: config.clone(),
            renderer: doorsim_render::Renderer::new(doorsim_render::Backend::Auto)
                .map_err(|e| e.to_string()),
            head,
            rng: scenario.rng(trial, Stream::Camera),
            state: crate::camera::CameraState::new(config.exposure),
            door_angles_rad: None,
            next_s: 0.0,
            reported: false,
        })
    }

    /// `base_from_laser` of the virtual scan: the nominal camera body frame, flattened
    /// onto the floor plane.
    fn base_from_scan(&self) -> Pose2 {
        let base_from_camera =
            self.head.base_from_optical() * doorsim_render::camera_from_optical().inverse();
        let forward = base_from_camera.transform_vector3(glam::DVec3::X);
        let at = base_from_camera.translation;
        Pose2::new(at.x, at.y, forward.y.atan2(forward.x))
    }
}

/// A camera on its pan-tilt head, rendering at its own rate.
struct CameraSensor {
    config: crate::scenario::CameraConfig,
    renderer: Result<doorsim_render::Renderer, String>,
    head: doorsim_render::PanTilt,
    rng: rand_chacha::ChaCha8Rng,
    state: crate::camera::CameraState,
    /// Door angles the uploaded scene was built with, radians.
    door_angles_rad: Option<Vec<f64>>,
    next_s: f64,
    reported: bool,
}

impl<'a> Trial<'a> {
    /// Sets up trial `trial` of `scenario` under `pipeline`. Fails only when the sampled
    /// start overlaps the world.
    pub fn new(
        scenario: &'a Scenario,
        pipeline: Pipeline,
        trial: u64,
    ) -> Result<Self, (SimError, Pose2, Pose2)> {
        let setup = scenario.sample(trial);
        let sim = Sim::new(&setup.world, &scenario.robot, setup.start, scenario.dt_s)
            .map_err(|e| (e, setup.start, setup.believed_start))?;
        let door = &scenario.doors[scenario.task.door_index].entry;
        let door_from_map = door.map_from_door().inverse();
        let goal_in_door = door_from_map.transform_point(scenario.task.goal);
        let lidar = Lidar::new(scenario.lidar.clone(), scenario.lidar_mount);
        let door_angle_deg = setup.world.doors[scenario.task.door_index]
            .opening_angle_rad
            .to_degrees();
        Ok(Self {
            scenario,
            pipeline,
            trial,
            last_scan: None,
            odometry: Odometry::new(setup.odometry.clone(), scenario.robot.track_m),
            map_from_odom: setup.believed_start,
            estimator: estimator_for(scenario, pipeline, trial),
            controller: DoorTraversal::new(TraversalGains::default()),
            kinematics: DiffDriveKinematics {
                track_m: scenario.robot.track_m,
                max_wheel_speed_mps: scenario.robot.max_wheel_speed_mps,
                max_wheel_accel_mps2: scenario.robot.max_wheel_accel_mps2,
            },
            limiter: WheelRateLimiter::default(),
            lidar_rng: scenario.rng(trial, Stream::Lidar),
            odometry_rng: scenario.rng(trial, Stream::Odometry),
            next_scan_s: 0.0,
            next_control_s: 0.0,
            goal_side: goal_in_door.y.signum(),
            goal_in_door,
            door_from_map,
            footprint_in_base: scenario.robot.footprint.outline_in_base(),
            start: setup.start,
            believed_start: setup.believed_start,
            door_angle_deg,
            path_length_m: 0.0,
            min_clearance_m: None,
            lateral_deviation_m: None,
            contacts: 0,
            stuck_anchor: (0.0, setup.start.translation()),
            ended: None,
            recorder: None,
            scan_is_new: false,
            camera: if pipeline == Pipeline::Depth {
                CameraSensor::new(scenario, trial)
            } else {
                None
            },
            base_from_scan: lidar.base_from_laser(),
            lidar,
            sim,
        })
    }

    /// Records this trial into `recorder`: logs the static scene now, every control tick
    /// and contact from now on, and the outcome at the end of [`Self::run_recorded`].
    pub fn with_recorder(mut self, mut recorder: TrialRecorder) -> Self {
        let door = &self.scenario.doors[self.scenario.task.door_index].entry;
        let outlines: Vec<_> = self
            .sim
            .outlines_in_map()
            .into_iter()
            .filter(|(s, _)| s.kind != SurfaceKind::DoorLeaf)
            .collect();
        recorder.scene(
            &outlines,
            door,
            &self.footprint_in_base,
            (self.pipeline != Pipeline::Depth).then(|| self.lidar.base_from_laser()),
        );
        self.recorder = Some(recorder);
        if self.camera.is_none() {
            self.camera = CameraSensor::new(self.scenario, self.trial);
        }
        self
    }

    /// Renders the camera when its period is due, for the recording and, in the `depth`
    /// pipeline, as the virtual scan the estimator gets.
    fn camera_tick(&mut self, now: f64) {
        let Some(camera) = self.camera.as_mut() else {
            return;
        };
        let mut recorder = self.recorder.as_mut();
        if now + 1e-9 < camera.next_s {
            return;
        }
        camera.head.step(camera.config.period_s);
        camera.next_s += camera.config.period_s;
        let base_from_scan = camera.base_from_scan();
        let renderer = match camera.renderer.as_mut() {
            Ok(r) => r,
            Err(e) => {
                if !camera.reported
                    && let Some(recorder) = recorder
                {
                    recorder.text(now, "camera", &format!("camera not rendered: {e}"));
                }
                camera.reported = true;
                self.camera_failed();
                return;
            }
        };
        // Only the leaves move: the static scene is uploaded once, the leaves and handles
        // again when one of them has moved.
        let door_angles: Vec<f64> = (0..self.sim.door_count())
            .filter_map(|i| self.sim.door_truth(i).map(|d| d.opening_angle_rad))
            .collect();
        let moved = camera.door_angles_rad.as_ref().is_none_or(|last| {
            last.len() != door_angles.len()
                || last
                    .iter()
                    .zip(&door_angles)
                    .any(|(a, b)| (a - b).abs() > 1e-6)
        });
        if camera.door_angles_rad.is_none() {
            renderer.set_mesh(&crate::camera::static_scene_mesh(
                &self.sim,
                &self.scenario.scene,
            ));
        }
        if moved {
            renderer.set_moving_mesh(&crate::camera::moving_scene_mesh(
                &self.sim,
                &self.scenario.scene,
            ));
            camera.door_angles_rad = Some(door_angles);
        }
        let world_from_optical =
            crate::camera::world_from_base(self.sim.robot_pose()) * camera.head.base_from_optical();
        // The actual camera forms the image; the recording names the nominal one.
        match crate::camera::capture(
            renderer,
            world_from_optical,
            &camera.config.calibration,
            &self.scenario.scene.lighting,
            &camera.config.noise,
            &mut camera.state,
            &mut camera.rng,
        ) {
            Ok(image) => {
                let nominal = camera.config.calibration.nominal;
                if self.pipeline == Pipeline::Depth {
                    // Perception reads the image with the nominal intrinsics and mount.
                    let setup = crate::laser_eval::DepthScanSetup::default();
                    let depth = DepthImage {
                        stamp_s: now,
                        intrinsics: nominal,
                        depth_m: image.depth_m.clone(),
                    };
                    let rows = crate::laser_eval::horizon_rows(&nominal, setup.band_half_rows);
                    self.last_scan = Some(virtual_scan(&depth, rows, setup.range_m, now));
                    self.scan_is_new = true;
                    self.base_from_scan = base_from_scan;
                }
                if let Some(recorder) = recorder.as_mut() {
                    recorder.camera_frame(now, image, &nominal, &camera.head);
                }
            }
            Err(e) => {
                if !camera.reported
                    && let Some(recorder) = recorder.as_mut()
                {
                    recorder.text(now, "camera", &format!("camera frame failed: {e}"));
                }
                camera.reported = true;
                self.camera_failed();
            }
        }
    }

    /// A depth-pipeline trial without its camera cannot sense: it ends as a failure
    /// rather than running on the map prior under the pipeline's name.
    fn camera_failed(&mut self) {
        if self.pipeline == Pipeline::Depth {
            self.end(Outcome::Failure, Some("camera_failed"), None);
        }
    }

    /// Where the robot believes it is, `map_from_base`.
    pub fn believed_map_from_base(&self) -> Pose2 {
        self.map_from_odom * self.odometry.odom_from_base()
    }

    /// Whether the trial has ended.
    pub fn is_over(&self) -> bool {
        self.ended.is_some()
    }

    /// Advances one physics step: sense, estimate, control, step, score.
    pub fn step(&mut self) {
        if self.ended.is_some() {
            return;
        }
        let now = self.sim.time_s();
        // The depth pipeline's scans come from the camera instead.
        if now + 1e-9 >= self.next_scan_s && self.pipeline != Pipeline::Depth {
            self.last_scan = Some(self.lidar.scan(&self.sim, &mut self.lidar_rng));
            self.scan_is_new = true;
            self.next_scan_s += self.lidar.period_s();
        }
        if self.camera.is_some() {
            self.camera_tick(now);
        }
        if now + 1e-9 >= self.next_control_s {
            self.control(now);
            self.next_control_s += self.scenario.control_period_s;
        }
        let before = self.sim.robot_pose();
        let contacts: Vec<Contact> = self.sim.step().to_vec();
        let after = self.sim.robot_pose();
        self.odometry.integrate(
            self.sim.robot_twist(),
            self.sim.dt_s(),
            &mut self.odometry_rng,
        );
        self.score(before, after, &contacts);
    }

    fn control(&mut self, now: f64) {
        let task = &self.scenario.task;
        let door = &self.scenario.doors[task.door_index].entry;
        let truth = self
            .sim
            .door_truth(task.door_index)
            .map(|door| GroundTruth {
                map_from_base: self.sim.robot_pose(),
                door,
            });
        let input = EstimatorInput {
            stamp_s: now,
            door,
            believed_map_from_base: self.believed_map_from_base(),
            scan: self.last_scan.as_ref(),
            base_from_laser: self.base_from_scan,
            truth: truth.as_ref(),
        };
        let twist = match self.estimator.estimate(&input) {
            Ok(estimate) => self.controller.command(&TraversalInput {
                door_from_base: estimate.door_from_base,
                // A leaf the robot may push ends up about fully open: aim for that passage.
                passage_x_m: door.clear_passage_x(if task.allow_leaf_contact {
                    estimate.opening_angle_rad.max(std::f64::consts::FRAC_PI_2)
                } else {
                    estimate.opening_angle_rad
                }),
                goal_in_door: self.goal_in_door,
                approach_distance_m: self.approach_distance_m(
                    door,
                    estimate.opening_angle_rad,
                    estimate.door_from_base,
                ),
            }),
            Err(_) => doorsim_msgs::Twist2::default(),
        };
        let wanted = self.kinematics.saturated_wheels(twist);
        let wheels = self
            .limiter
            .limit(wanted, &self.kinematics, self.scenario.control_period_s);
        self.sim.command_wheels(wheels);
        if self.recorder.is_some() {
            self.record_tick(now, twist, wheels);
        }
        self.scan_is_new = false;
    }

    fn record_tick(&mut self, now: f64, twist: doorsim_msgs::Twist2, wheels: WheelSpeeds) {
        let door_index = self.scenario.task.door_index;
        let leaf_outline = self
            .sim
            .outlines_in_map()
            .into_iter()
            .find(|(s, _)| s.kind == SurfaceKind::DoorLeaf && s.index as usize == door_index)
            .map(|(_, o)| o)
            .unwrap_or_default();
        let view = TickView {
            time_s: now,
            map_from_base: self.sim.robot_pose(),
            believed_map_from_base: self.believed_map_from_base(),
            odometry_map_from_base: self.start * self.odometry.odom_from_base(),
            scan: self.last_scan.as_ref().filter(|_| self.scan_is_new),
            door_angle_rad: self
                .sim
                .door_truth(door_index)
                .map_or(0.0, |d| d.opening_angle_rad),
            leaf_outline: &leaf_outline,
            state: self.controller.state(),
            twist,
            wheels,
            clearance_m: self.sim.clearance_to_frame(door_index),
            base_from_scan: (self.pipeline == Pipeline::Depth).then_some(self.base_from_scan),
        };
        if let Some(recorder) = self.recorder.as_mut() {
            recorder.tick(&view);
            self.estimator.draw(recorder);
        }
    }

    /// Distance before the door plane at which the robot must be on the centre line: an
    /// open leaf on the start side must be passed first (its reach · sin θ plus the
    /// footprint and a margin).
    fn approach_distance_m(
        &self,
        door: &doorsim_msgs::DoorEntry,
        opening_angle_rad: f64,
        door_from_base: Pose2,
    ) -> f64 {
        const MARGIN_M: f64 = 0.15;
        let robot_side_canonical = door_from_base.y * door.swing_sign();
        let leaf_on_robot_side =
            robot_side_canonical > 0.0 && !self.scenario.task.allow_leaf_contact;
        if leaf_on_robot_side {
            let reach = door.geometry.leaf_reach()
                * opening_angle_rad.min(std::f64::consts::FRAC_PI_2).sin();
            reach + self.scenario.robot.footprint.bounding_radius() + MARGIN_M
        } else {
            0.0
        }
    }

    fn end(&mut self, outcome: Outcome, reason: Option<&str>, collision: Option<CollisionReport>) {
        self.ended = Some((outcome, reason.map(str::to_string), collision));
    }

    fn score(&mut self, before: Pose2, after: Pose2, contacts: &[Contact]) {
        let task = &self.scenario.task;
        let door = &self.scenario.doors[task.door_index].entry;
        let now = self.sim.time_s();
        self.path_length_m += before.translation().distance(after.translation());

        for contact in contacts {
            self.contacts += 1;
            if let Some(recorder) = self.recorder.as_mut() {
                recorder.contact(contact.time_s, contact.surface.kind, contact.point_in_map);
            }
            let allowed = task.allow_leaf_contact && contact.surface.kind == SurfaceKind::DoorLeaf;
            if !allowed {
                let kind = contact.surface.kind;
                let name = kind.name();
                self.end(
                    Outcome::Failure,
                    Some(&format!("collision:{name}")),
                    Some(CollisionReport {
                        time_s: contact.time_s,
                        point_in_map: contact.point_in_map,
                        surface: kind,
                        index: contact.surface.index,
                    }),
                );
                return;
            }
        }

        let door_from_map = self.door_from_map;
        let before_in_door = door_from_map.transform_point(before.translation());
        let after_in_door = door_from_map.transform_point(after.translation());
        if after_in_door.y.abs() < PASSAGE_HALF_LENGTH_M {
            let clearance = self.sim.clearance_to_frame(task.door_index);
            self.min_clearance_m = match (self.min_clearance_m, clearance) {
                (Some(a), Some(b)) => Some(a.min(b)),
                (a, b) => a.or(b),
            };
        }
        if self.lateral_deviation_m.is_none()
            && before_in_door.y * after_in_door.y <= 0.0
            && before_in_door.y != after_in_door.y
        {
            let t = before_in_door.y / (before_in_door.y - after_in_door.y);
            let x = before_in_door.x + t * (after_in_door.x - before_in_door.x);
            self.lateral_deviation_m = Some((x - 0.5 * door.width()).abs());
        }

        let footprint_past_plane = self.footprint_in_base.iter().all(|p| {
            door_from_map.transform_point(after.transform_point(*p)).y * self.goal_side > 0.0
        });
        let in_goal = after.translation().distance(task.goal) <= task.goal_radius_m;
        if footprint_past_plane && in_goal {
            self.end(Outcome::Success, None, None);
            return;
        }

        if now - self.stuck_anchor.0 >= task.stuck_time_s {
            let moved = after.translation().distance(self.stuck_anchor.1);
            if moved < STUCK_DISTANCE_M {
                let reason = if self.controller.state() == TraversalState::Done {
                    "goal_missed"
                } else {
                    "stuck"
                };
                self.end(Outcome::Failure, Some(reason), None);
                return;
            }
            self.stuck_anchor = (now, after.translation());
        }
        if now >= self.scenario.time_limit_s - 1e-9 {
            self.end(Outcome::Failure, Some("timeout"), None);
        }
    }

    /// Runs to the end and scores.
    pub fn run(self) -> TrialResult {
        self.run_recorded().0
    }

    /// Runs to the end, scores, and closes the recording if there is one (its final path,
    /// or why it could not be written).
    pub fn run_recorded(mut self) -> (TrialResult, Option<Result<PathBuf, RecordError>>) {
        while self.ended.is_none() {
            self.step();
        }
        let result = self.result();
        let recording = self.recorder.take().map(|r| r.finish(&result));
        (result, recording)
    }

    /// The result so far (final once [`Self::is_over`]).
    pub fn result(&self) -> TrialResult {
        let (outcome, reason, collision) =
            self.ended
                .clone()
                .unwrap_or((Outcome::Failure, Some("unfinished".into()), None));
        TrialResult {
            scenario: self.scenario.name.clone(),
            pipeline: self.pipeline,
            trial: self.trial,
            seed: self.scenario.trial_seed(self.trial),
            outcome,
            reason,
            time_s: self.sim.time_s(),
            path_length_m: self.path_length_m,
            min_clearance_m: self.min_clearance_m,
            lateral_deviation_m: self.lateral_deviation_m,
            contacts: self.contacts,
            collision,
            start: self.start,
            believed_start: self.believed_start,
            door_angle_deg: self.door_angle_deg,
            controller_state: self.controller.state(),
            wall_time_s: 0.0,
        }
    }
}

/// Runs trial `trial` of `scenario` under `pipeline` to its end.
pub fn run_trial(scenario: &Scenario, pipeline: Pipeline, trial: u64) -> TrialResult {
    run_trial_recorded(scenario, pipeline, trial, None).0
}

/// Runs trial `trial` of `scenario` under `pipeline` to its end, recording it when `record`
/// asks for it; returns the result and, for a recorded trial, the recording's path or why
/// it could not be written. The result does not depend on recording.
pub fn run_trial_recorded(
    scenario: &Scenario,
    pipeline: Pipeline,
    trial: u64,
    record: Option<&RecordConfig>,
) -> (TrialResult, Option<Result<PathBuf, RecordError>>) {
    match Trial::new(scenario, pipeline, trial) {
        Ok(t) => match record.filter(|r| r.wants(trial)) {
            Some(config) => match TrialRecorder::create(
                &config.dir,
                &scenario.name,
                pipeline,
                trial,
                scenario.trial_seed(trial),
                config.decimate,
                scenario.camera.is_some(),
            ) {
                Ok(recorder) => t.with_recorder(recorder).run_recorded(),
                Err(e) => (t.run(), Some(Err(e))),
            },
            None => t.run_recorded(),
        },
        Err((_, start, believed_start)) => (
            start_in_collision(scenario, pipeline, trial, start, believed_start),
            None,
        ),
    }
}

fn start_in_collision(
    scenario: &Scenario,
    pipeline: Pipeline,
    trial: u64,
    start: Pose2,
    believed_start: Pose2,
) -> TrialResult {
    TrialResult {
        scenario: scenario.name.clone(),
        pipeline,
        trial,
        seed: scenario.trial_seed(trial),
        outcome: Outcome::Failure,
        reason: Some("start_in_collision".into()),
        time_s: 0.0,
        path_length_m: 0.0,
        min_clearance_m: None,
        lateral_deviation_m: None,
        contacts: 0,
        collision: None,
        start,
        believed_start,
        door_angle_deg: 0.0,
        controller_state: TraversalState::Approach,
        wall_time_s: 0.0,
    }
}

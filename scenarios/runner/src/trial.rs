//! One trial: the simulated robot's sensors feed a robot stack on an integer-tick
//! schedule; its commands drive the simulated actuators; the scorer judges each step.
//!
//! Per physics step (`dt_s`), in this order: the LiDAR scans when due (if the stack
//! reads it), the sonar ring fires its next group when due (if the robot has one and the
//! stack reads it), the camera renders when due (if the stack or an observer wants it), the
//! stack ticks when the control period is due (observations in, commands out, applied to
//! base and head), physics steps, odometry integrates, and the scorer checks contacts,
//! progress and success.

use crate::faults::FaultInjector;
use crate::observer::{ObserverError, SceneView, TickView, TrialObserver};
use crate::result::{EstimateError, FailureReason, Outcome, StageTime, TrialResult};
use crate::schedule::{Every, steps_until};
use crate::score::{Scorer, Verdict};
use crate::sensors::{DiffDriveBase, SimArm, SimBase, SimLidar, SimOdometry, SimSonarRing};
use doorsim_camera::{Deliver, LiveCamera, SimCamera};
use doorsim_control::{DiffDriveKinematics, StageName, StageStatus, WheelRateLimiter};
use doorsim_msgs::hal::{
    Arm, BaseDrive, Camera, LaserScanner, Localiser, PanTiltHead, SonarRing, WheelOdometer,
};
use doorsim_msgs::{
    CameraFrame, Commands, GroundTruth, LaserScan, Observations, Pose2, SonarReading,
};
use doorsim_scenario::{InputError, Scenario, Stream};
use doorsim_sim::{Contact, Lidar, Odometry, Sim, SimSonar, SurfaceKind};
use doorsim_stack::{Pipeline, Rate, RobotStack, SensorNeeds, StackConfig};
use rand_chacha::ChaCha8Rng;
use std::path::PathBuf;

/// The periodic tasks of a trial, on integer physics steps.
struct Clocks {
    step: u64,
    lidar: Every,
    sonar: Option<Every>,
    camera: Option<Every>,
    control: Every,
    limit_steps: u64,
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
    lidar_rng: ChaCha8Rng,
    /// The sonar ring and its noise stream, when the robot has one and the stack reads it.
    sonar: Option<(SimSonar, ChaCha8Rng)>,
    odometry: Odometry,
    odometry_rng: ChaCha8Rng,
    map_from_odom: Pose2,
    camera: Option<LiveCamera>,
    base: DiffDriveBase,
    stack: Box<dyn RobotStack>,
    /// A control tick waiting for an outside controller's answer: its time and
    /// observations ([`Trial::next_observations`]).
    paused: Option<(f64, Observations)>,
    /// The observations of the latest answered tick ([`Trial::last_answered`]).
    answered: Option<Observations>,
    stack_config: StackConfig,
    needs: SensorNeeds,
    clocks: Clocks,
    /// Sensor data that arrived since the last control tick.
    pending_scan: Option<LaserScan>,
    pending_frame: Option<CameraFrame>,
    pending_sonar: Option<SonarReading>,
    scorer: Scorer,
    /// Stages the stack went through, with when each was entered, seconds, and how far
    /// its door estimate was off then.
    stages: Vec<(StageName, f64, Option<EstimateError>)>,
    start: Pose2,
    believed_start: Pose2,
    door_angle_deg: f64,
    observers: Vec<Box<dyn TrialObserver>>,
    camera_reported: bool,
    faults: FaultInjector,
    ended: Option<Verdict>,
    /// Stage retries the stack reported at its latest tick.
    retries: u32,
}

/// The stack configuration trial `trial` of `scenario` runs `pipeline` with.
pub fn stack_config(scenario: &Scenario, pipeline: Pipeline, trial: u64) -> StackConfig {
    StackConfig {
        pipeline,
        perception_seed: scenario.stream_seed(trial, Stream::Perception),
        allow_leaf_contact: scenario.task.allow_leaf_contact,
        robot_radius_m: scenario.robot.footprint.bounding_radius(),
        has_arm: scenario.arm.is_some(),
        arm: scenario.arm.clone(),
        has_sonar: scenario.sonar.is_some(),
        gains: doorsim_control::TraversalGains::default(),
        timeouts: scenario.task.stage_timeouts_s,
    }
}

impl<'a> Trial<'a> {
    /// Sets up trial `trial` of `scenario` under `pipeline`. Fails (bad input, never the
    /// stack's fault) only when the start distribution leaves the robot no room.
    pub fn new(scenario: &'a Scenario, pipeline: Pipeline, trial: u64) -> Result<Self, InputError> {
        let setup = scenario.sample(trial)?;
        let mut sim = Sim::new(&setup.world, &scenario.robot, setup.start, scenario.dt_s)
            .map_err(|e| InputError::field(&scenario.origin, "robot", e.to_string()))?;
        if let Some(arm) = &scenario.arm {
            sim.attach_arm(arm.clone());
        }
        let faults = FaultInjector::new(
            setup.faults.clone(),
            scenario.rng(trial, Stream::FaultEvents),
            &mut sim,
        );
        let door = &scenario.doors[scenario.task.door_index].entry;
        let lidar = Lidar::new(scenario.lidar.clone(), scenario.lidar_mount);
        let stack_config = stack_config(scenario, pipeline, trial);
        let stack = pipeline.build(&stack_config);
        let needs = stack.sensors();
        let dt = scenario.dt_s;
        let mut trial = Self {
            clocks: Clocks {
                step: 0,
                lidar: Every::new(
                    needs
                        .lidar
                        .map_or(lidar.period_s(), |r| r.period_s(lidar.period_s())),
                    dt,
                ),
                sonar: None,
                camera: None,
                control: Every::new(scenario.control_period_s, dt),
                limit_steps: steps_until(scenario.time_limit_s / dt),
            },
            scenario,
            pipeline,
            trial,
            lidar_rng: scenario.rng(trial, Stream::Lidar),
            sonar: None,
            odometry: Odometry::new(setup.odometry.clone(), scenario.robot.track_m),
            odometry_rng: scenario.rng(trial, Stream::Odometry),
            map_from_odom: setup.believed_start,
            camera: None,
            base: DiffDriveBase {
                kinematics: DiffDriveKinematics {
                    track_m: scenario.robot.track_m,
                    max_wheel_speed_mps: scenario.robot.max_wheel_speed_mps,
                    max_wheel_accel_mps2: scenario.robot.max_wheel_accel_mps2,
                },
                limiter: WheelRateLimiter::default(),
                period_s: scenario.control_period_s,
                wheels: Default::default(),
            },
            stack,
            paused: None,
            answered: None,
            stack_config,
            needs,
            pending_scan: None,
            pending_frame: None,
            pending_sonar: None,
            scorer: Scorer::new(
                &scenario.task,
                door,
                scenario.robot.footprint.outline_in_base(),
                setup.start,
            ),
            stages: vec![(StageName::Detect, 0.0, None)],
            start: setup.start,
            believed_start: setup.believed_start,
            door_angle_deg: setup.world.doors[scenario.task.door_index]
                .opening_angle_rad
                .to_degrees(),
            observers: Vec::new(),
            camera_reported: false,
            faults,
            ended: None,
            retries: 0,
            lidar,
            sim,
        };
        if let Some(cam) = needs.camera {
            let deliver = Deliver {
                grey: cam.grey,
                depth: cam.depth,
            };
            trial.open_camera(deliver, cam.rate);
        }
        if let Some(rate) = needs.sonar {
            trial.open_sonar(rate)?;
        }
        Ok(trial)
    }

    /// Fits the scenario's sonar ring, if the robot has one, firing a group every group
    /// period (or the slower period `rate` asks for) from its own noise stream.
    fn open_sonar(&mut self, rate: Rate) -> Result<(), InputError> {
        let Some(config) = self.scenario.sonar.as_ref() else {
            return Ok(());
        };
        let sonar = SimSonar::new(config.spec.clone(), config.model.clone())
            .map_err(|e| InputError::field(&self.scenario.origin, "sonar", e.to_string()))?;
        let period_s = rate.period_s(sonar.period_s());
        self.clocks.sonar = Some(Every::new(period_s, self.scenario.dt_s));
        self.sonar = Some((sonar, self.scenario.rng(self.trial, Stream::Sonar)));
        Ok(())
    }

    fn open_camera(&mut self, deliver: Deliver, rate: Rate) {
        let Some(config) = self.scenario.camera.as_ref() else {
            return;
        };
        let rng = self.scenario.rng(self.trial, Stream::Camera);
        let period_s = rate.period_s(config.period_s);
        self.camera = Some(LiveCamera::new(config, rng, deliver, period_s));
        self.clocks.camera = Some(Every::new(period_s, self.scenario.dt_s));
    }

    /// Which trial this is: its scenario, pipeline, index and seed.
    pub fn identity(&self) -> (&'a Scenario, Pipeline, u64, u64) {
        let s = self.scenario;
        (s, self.pipeline, self.trial, s.trial_seed(self.trial))
    }

    /// The stack configuration this trial runs (what an observation log's header holds).
    pub fn stack_config(&self) -> &StackConfig {
        &self.stack_config
    }

    /// Adds an observer: hands it the static scene now, every tick, contact and camera
    /// frame from now on, and the result at the end.
    pub fn observe(mut self, mut observer: Box<dyn TrialObserver>) -> Self {
        let door = &self.scenario.doors[self.scenario.task.door_index].entry;
        let outlines: Vec<_> = self
            .sim
            .outlines_in_map()
            .into_iter()
            .filter(|(s, _)| s.kind != SurfaceKind::DoorLeaf)
            .collect();
        let footprint = self.scenario.robot.footprint.outline_in_base();
        let static_mesh = doorsim_camera::static_scene_mesh(&self.sim, &self.scenario.scene);
        observer.scene(&SceneView {
            static_mesh: &static_mesh,
            outlines: &outlines,
            door,
            footprint_in_base: &footprint,
            base_from_laser: self.needs.lidar.map(|_| self.lidar.base_from_laser()),
            goal_in_map: self.scenario.task.goal,
            goal_radius_m: self.scenario.task.goal_radius_m,
        });
        if observer.wants_camera() && self.camera.is_none() {
            self.open_camera(Deliver::default(), Rate::Native);
        }
        self.observers.push(observer);
        self
    }

    /// The door the task passes, as the door database has it.
    fn task_door(&self) -> &doorsim_msgs::DoorEntry {
        &self.scenario.doors[self.scenario.task.door_index].entry
    }

    /// The error of an estimated `door_from_base` against the true one now.
    fn estimate_error(&self, door_from_base: Pose2) -> EstimateError {
        let door = self.task_door();
        let truth = door.map_from_door().inverse() * self.sim.robot_pose();
        let centre = doorsim_msgs::Point2::new(0.5 * door.width(), 0.0);
        EstimateError::of(door_from_base, truth, centre)
    }

    /// The stage the stack reported at its latest tick.
    fn stage(&self) -> StageName {
        self.stages
            .last()
            .map_or(StageName::Detect, |(stage, _, _)| *stage)
    }

    /// Where the robot believes it is, `map_from_base`.
    pub fn believed_map_from_base(&self) -> Pose2 {
        self.map_from_odom * self.odometry.odom_from_base()
    }

    /// Whether the trial has ended.
    pub fn is_over(&self) -> bool {
        self.ended.is_some()
    }

    /// Advances one physics step: sense, tick the stack, act, step, score.
    pub fn step(&mut self) {
        if self.ended.is_some() {
            return;
        }
        let now = self.sim.time_s();
        if self.sense(now) {
            self.control(now);
        }
        self.advance(now);
    }

    /// For a controller outside the workspace (the Python binding): runs until the stack
    /// is next due and returns what it would observe then; the trial waits there, with the
    /// pipeline's own stack not ticked, until [`Self::answer`]. The sensing is the
    /// pipeline's, so the trial is the one `doorsim run` gives for the same commands.
    /// `None` once the trial is over.
    pub fn next_observations(&mut self) -> Option<&Observations> {
        while self.paused.is_none() && self.ended.is_none() {
            let now = self.sim.time_s();
            if self.sense(now) {
                self.paused = Some((now, self.begin_control(now)));
            } else {
                self.advance(now);
            }
        }
        self.paused.as_ref().map(|(_, observations)| observations)
    }

    /// Answers the observations [`Self::next_observations`] returned with `commands`, in
    /// place of the stack, and finishes that physics step (nothing without them).
    pub fn answer(&mut self, commands: &Commands) {
        let Some((now, observations)) = self.paused.take() else {
            return;
        };
        self.end_control(now, &observations, commands);
        self.advance(now);
        self.answered = Some(observations);
    }

    /// The observations answered last ([`Self::answer`]): what an outside controller saw
    /// at the trial's last tick once it is over.
    pub fn last_answered(&self) -> Option<&Observations> {
        self.answered.as_ref()
    }

    /// Senses what is due at this step; whether the stack is due to be ticked.
    fn sense(&mut self, now: f64) -> bool {
        let step = self.clocks.step;
        if self.needs.lidar.is_some() && self.clocks.lidar.due(step) {
            self.sense_lidar();
        }
        if self.clocks.sonar.as_mut().is_some_and(|c| c.due(step)) {
            self.sense_sonar();
        }
        if self.clocks.camera.as_mut().is_some_and(|c| c.due(step)) {
            self.sense_camera(now);
        }
        self.ended.is_none() && self.clocks.control.due(step)
    }

    /// The rest of a physics step after the control tick: faults, physics, odometry,
    /// scoring.
    fn advance(&mut self, now: f64) {
        self.faults.move_person(now, &mut self.sim);
        if let Some(ground) = self.faults.ground_wheels(now, self.base.wheels) {
            self.sim.command_wheels(ground);
        }
        let before = self.sim.robot_pose();
        let contacts: Vec<Contact> = self.sim.step().to_vec();
        let after = self.sim.robot_pose();
        self.clocks.step += 1;
        let encoder_twist = self.faults.encoder_twist(
            now,
            self.sim.robot_twist(),
            self.sim.wheel_speeds(),
            &self.base.kinematics,
        );
        self.odometry
            .integrate(encoder_twist, self.sim.dt_s(), &mut self.odometry_rng);
        self.score((before, after), &contacts);
    }

    fn sense_lidar(&mut self) {
        let mut lidar = SimLidar {
            lidar: &mut self.lidar,
            sim: &self.sim,
            rng: &mut self.lidar_rng,
        };
        // The simulated LiDAR always returns a scan; faults may lose it on the way.
        if let Ok(scan) = lidar.scan() {
            self.pending_scan = self.faults.scan(self.sim.time_s(), scan);
        }
    }

    fn sense_sonar(&mut self) {
        let Some((sonar, rng)) = self.sonar.as_mut() else {
            return;
        };
        let mut ring = SimSonarRing {
            sonar,
            sim: &self.sim,
            rng,
        };
        // The simulated ring always answers.
        if let Ok(reading) = ring.read() {
            self.pending_sonar = Some(reading);
        }
    }

    fn sense_camera(&mut self, now: f64) {
        let Some(live) = self.camera.as_mut() else {
            return;
        };
        let mut camera = SimCamera {
            camera: live,
            sim: &self.sim,
            scene: &self.scenario.scene,
        };
        match camera.capture(now) {
            Ok(frame) => {
                let nominal = frame.intrinsics;
                for o in &mut self.observers {
                    o.camera_frame(now, live.last_image(), &nominal, live.head());
                }
                if self.needs.camera.is_some() {
                    self.pending_frame = Some(frame);
                }
            }
            Err(e) => self.camera_failed(now, &e.to_string()),
        }
    }

    /// A stack that reads the camera cannot go on without it: the trial ends as a failure
    /// rather than running blind under the pipeline's name.
    fn camera_failed(&mut self, now: f64, message: &str) {
        if !self.camera_reported {
            for o in &mut self.observers {
                o.text(now, "camera", &format!("camera not rendered: {message}"));
            }
            self.camera_reported = true;
        }
        if self.needs.camera.is_some() {
            self.ended = Some(Verdict::Failure(FailureReason::CameraFailed, None));
        }
    }

    fn observations(&mut self, now: f64) -> Observations {
        let task = &self.scenario.task;
        let odometry = SimOdometry {
            odometry: &self.odometry,
            map_from_odom: self.map_from_odom,
        };
        Observations {
            stamp_s: now,
            odom_from_base: odometry.odom_from_base(),
            map_from_odom: odometry.map_from_odom(),
            scan: self.pending_scan.take(),
            base_from_laser: self.lidar.base_from_laser(),
            camera: self.pending_frame.take(),
            sonar: self.pending_sonar.take(),
            head: self.camera.as_ref().map(|c| c.state()),
            arm: SimArm { sim: &mut self.sim }.measured(),
            door: self.scenario.doors[task.door_index].entry.clone(),
            goal_in_map: task.goal,
            truth: self
                .sim
                .door_truth(task.door_index)
                .map(|door| GroundTruth {
                    map_from_base: self.sim.robot_pose(),
                    door,
                }),
        }
    }

    fn control(&mut self, now: f64) {
        let observations = self.begin_control(now);
        let commands = self.stack.tick(&observations);
        self.end_control(now, &observations, &commands);
    }

    /// A control tick's first half: the localisation update, then what the stack sees.
    fn begin_control(&mut self, now: f64) -> Observations {
        self.map_from_odom =
            self.faults
                .localisation(now, self.map_from_odom, self.odometry.odom_from_base());
        self.observations(now)
    }

    /// A control tick's second half: act on `commands`, track the stack's stage, notify.
    fn end_control(&mut self, now: f64, observations: &Observations, commands: &Commands) {
        self.act(commands);
        let status = self.stack.status();
        // A retried stage is entered anew, even when it retries itself.
        let retried = status.retries != self.retries;
        self.retries = status.retries;
        if self.stage() != status.stage || retried {
            let error = status
                .estimate
                .map(|e| self.estimate_error(e.door_from_base));
            self.stages.push((status.stage, now, error));
        }
        if let StageStatus::Failed(failure) = status.status {
            self.ended = Some(Verdict::Failure(FailureReason::Stage(failure), None));
        }
        if !self.observers.is_empty() {
            self.notify_tick(now, observations, commands, status.stage);
        }
    }

    fn act(&mut self, commands: &Commands) {
        let mut base = SimBase {
            driver: &mut self.base,
            sim: &mut self.sim,
        };
        base.command(commands.base);
        if let Some(arm) = &commands.arm {
            SimArm { sim: &mut self.sim }.command(arm);
        }
        if let (Some(head), Some(camera)) = (&commands.head, self.camera.as_mut()) {
            camera.command(head);
        }
    }

    fn notify_tick(
        &mut self,
        now: f64,
        observations: &Observations,
        commands: &Commands,
        stage: StageName,
    ) {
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
            observations,
            commands,
            stage,
            door_angle_rad: self
                .sim
                .door_truth(door_index)
                .map_or(0.0, |d| d.opening_angle_rad),
            leaf_outline: &leaf_outline,
            wheels: self.base.wheels,
            clearance_m: self.sim.clearance_to_frame(door_index),
        };
        for o in &mut self.observers {
            o.tick(&view, self.stack.as_ref());
        }
    }

    fn score(&mut self, poses: (Pose2, Pose2), contacts: &[Contact]) {
        for c in contacts {
            for o in &mut self.observers {
                o.contact(c.time_s, c.surface.kind, c.point_in_map);
            }
        }
        if self.ended.is_some() {
            return;
        }
        let done = self.stage() == StageName::Done;
        if let Some(verdict) = self.scorer.step(&self.sim, poses, contacts, done) {
            self.ended = Some(verdict);
        } else if self.clocks.step >= self.clocks.limit_steps {
            self.ended = Some(Verdict::Failure(FailureReason::Timeout, None));
        }
    }

    /// Runs to the end and scores.
    pub fn run(self) -> TrialResult {
        self.run_observed().0
    }

    /// Runs to the end, scores, and closes every observer (the file each wrote, or why it
    /// could not).
    pub fn run_observed(mut self) -> (TrialResult, Vec<Result<PathBuf, ObserverError>>) {
        while self.ended.is_none() {
            self.step();
        }
        let result = self.result();
        let closed = std::mem::take(&mut self.observers)
            .into_iter()
            .map(|o| o.finish(&result))
            .collect();
        (result, closed)
    }

    fn stage_times(&self) -> Vec<StageTime> {
        let end_s = self.sim.time_s();
        self.stages
            .iter()
            .enumerate()
            .map(|(i, (stage, entered_s, estimate_error))| {
                let until = self.stages.get(i + 1).map_or(end_s, |(_, t, _)| *t);
                StageTime {
                    stage: stage.as_str().to_string(),
                    entered_s: *entered_s,
                    duration_s: until - entered_s,
                    estimate_error: *estimate_error,
                }
            })
            .collect()
    }

    /// The result so far (final once [`Self::is_over`]).
    pub fn result(&self) -> TrialResult {
        let (outcome, reason, collision) = match self.ended.clone() {
            Some(Verdict::Success) => (Outcome::Success, None, None),
            Some(Verdict::Failure(reason, collision)) => {
                (Outcome::Failure, Some(reason), collision)
            }
            None => (Outcome::Failure, Some(FailureReason::Unfinished), None),
        };
        TrialResult {
            scenario: self.scenario.name.clone(),
            pipeline: self.pipeline,
            trial: self.trial,
            seed: self.scenario.trial_seed(self.trial),
            outcome,
            reason,
            time_s: self.sim.time_s(),
            path_length_m: self.scorer.path_length_m,
            passed_door: self.scorer.passed_door,
            min_clearance_m: self.scorer.min_clearance_m,
            lateral_deviation_m: self.scorer.lateral_deviation_m,
            contacts: self.scorer.contacts,
            collision,
            start: self.start,
            believed_start: self.believed_start,
            door_angle_deg: self.door_angle_deg,
            stage: self.stage().as_str().to_string(),
            stage_times: self.stage_times(),
            door_width_m: Some(self.task_door().width()),
            start_distance_m: Some(self.start.translation().distance(self.task_door().center())),
            retries: self.retries,
            faults: self.faults.events().to_vec(),
            wall_time_s: 0.0,
        }
    }
}

/// Builds the observers of one trial (a recorder, an observation log) once it is set up.
pub type ObserverFactory<'f> =
    dyn Fn(&Trial<'_>) -> Vec<Result<Box<dyn TrialObserver>, ObserverError>> + Sync + 'f;

/// Runs trial `trial` of `scenario` under `pipeline` to its end.
pub fn run_trial(
    scenario: &Scenario,
    pipeline: Pipeline,
    trial: u64,
) -> Result<TrialResult, InputError> {
    Ok(run_trial_observed(scenario, pipeline, trial, &|_| Vec::new())?.0)
}

/// A finished trial's result and, per observer, its file or why it could not be written.
pub type ObservedTrial = (TrialResult, Vec<Result<PathBuf, ObserverError>>);

/// Runs trial `trial` of `scenario` under `pipeline` to its end with the observers
/// `observers` makes for it. The result does not depend on the observers. Fails only as
/// [`Trial::new`] does.
pub fn run_trial_observed(
    scenario: &Scenario,
    pipeline: Pipeline,
    trial: u64,
    observers: &ObserverFactory<'_>,
) -> Result<ObservedTrial, InputError> {
    let mut t = Trial::new(scenario, pipeline, trial)?;
    let mut failed = Vec::new();
    for o in observers(&t) {
        match o {
            Ok(o) => t = t.observe(o),
            Err(e) => failed.push(Err(e)),
        }
    }
    let (result, mut closed) = t.run_observed();
    closed.extend(failed);
    Ok((result, closed))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::observer::SceneView;
    use doorsim_scenario::presets::Presets;
    use std::sync::{Arc, Mutex};

    const PERSON: &str = include_str!("../../suites/faults/faults_person_in_doorway.toml");

    /// The sonar reading of every tick.
    type Seen = Arc<Mutex<Vec<Option<SonarReading>>>>;

    struct SonarWatch(Seen);

    impl TrialObserver for SonarWatch {
        fn scene(&mut self, _scene: &SceneView<'_>) {}
        fn tick(&mut self, view: &TickView<'_>, _stack: &dyn RobotStack) {
            self.0.lock().unwrap().push(view.observations.sonar.clone());
        }
        fn finish(self: Box<Self>, _result: &TrialResult) -> Result<PathBuf, ObserverError> {
            Ok(PathBuf::new())
        }
    }

    fn scenario(extra: &str) -> Scenario {
        let presets = Presets::builtin().unwrap();
        Scenario::from_text("t.toml", "t", &format!("{PERSON}\n{extra}"), &presets).unwrap()
    }

    /// Runs `steps` physics steps of trial 0 under the oracle, made to read the sonar when
    /// `read_sonar`; returns what each tick saw and the result so far.
    fn run(
        scenario: &Scenario,
        read_sonar: bool,
        steps: usize,
    ) -> (Vec<Option<SonarReading>>, TrialResult) {
        let seen = Seen::default();
        let mut t = Trial::new(scenario, Pipeline::Oracle, 0).unwrap();
        if read_sonar {
            t.needs.sonar = Some(Rate::Native);
            t.open_sonar(Rate::Native).unwrap();
        }
        let mut t = t.observe(Box::new(SonarWatch(seen.clone())));
        for _ in 0..steps {
            t.step();
        }
        let result = t.result();
        let seen = seen.lock().unwrap().clone();
        (seen, result)
    }

    #[test]
    fn a_robot_with_a_sonar_ring_gets_a_reading_each_tick_fired_at_the_group_period() {
        let s = scenario("");
        let spec = &s.sonar.as_ref().unwrap().spec;
        assert!(s.control_period_s > spec.group_period_s);
        let (seen, _) = run(&s, true, 100);
        assert!(seen.len() >= 9, "{} ticks", seen.len());
        assert!(seen.iter().all(Option::is_some), "a tick without a reading");
        let last = seen.last().cloned().flatten().unwrap();
        // Each group last fired on a multiple of the group period; the four groups one
        // period apart, the newest at the reading's stamp.
        let mut stamps: Vec<f64> = last.stamps_s.iter().map(|s| s.unwrap()).collect();
        stamps.sort_by(f64::total_cmp);
        stamps.dedup();
        assert_eq!(stamps.len(), spec.firing_groups.len(), "{stamps:?}");
        for pair in stamps.windows(2) {
            assert!(
                (pair[1] - pair[0] - spec.group_period_s).abs() < 1e-9,
                "{stamps:?}"
            );
        }
        assert_eq!(stamps.last().copied(), Some(last.stamp_s));
        for s in &stamps {
            let k = s / spec.group_period_s;
            assert!(
                (k - k.round()).abs() < 1e-6,
                "fired off the schedule at {s}"
            );
        }
    }

    #[test]
    fn a_robot_without_a_ring_or_a_stack_not_reading_it_gets_no_readings() {
        let off = scenario("[sonar]\nenabled = false");
        assert!(off.sonar.is_none());
        let (seen, _) = run(&off, true, 50);
        assert!(!seen.is_empty() && seen.iter().all(Option::is_none));
        let (seen, _) = run(&scenario(""), false, 50);
        assert!(!seen.is_empty() && seen.iter().all(Option::is_none));
    }

    #[test]
    fn firing_the_ring_leaves_every_other_stream_alone() {
        let (_, with) = run(&scenario(""), true, 300);
        let (_, without) = run(&scenario("[sonar]\nenabled = false"), false, 300);
        assert_eq!(with, without);
    }

    /// The Python binding drives trials through `next_observations` and `answer`: with the
    /// pipeline's own stack answering, that is the trial `run` gives.
    #[test]
    fn a_trial_driven_from_outside_with_its_stacks_answers_is_the_same_trial() {
        let s = scenario("");
        let live = Trial::new(&s, Pipeline::Oracle, 0).unwrap().run();
        let mut driven = Trial::new(&s, Pipeline::Oracle, 0).unwrap();
        let mut stack = Pipeline::Oracle.build(driven.stack_config());
        let mut ticks = 0;
        while let Some(observations) = driven.next_observations().cloned() {
            // Asking again before answering is the same tick.
            assert_eq!(driven.next_observations(), Some(&observations));
            let commands = stack.tick(&observations);
            driven.answer(&commands);
            ticks += 1;
        }
        assert!(ticks > 20, "{ticks} ticks");
        let result = driven.result();
        assert_eq!(result.outcome, live.outcome);
        assert_eq!(result.reason, live.reason);
        assert_eq!(result.time_s, live.time_s);
        assert_eq!(result.path_length_m, live.path_length_m);
        assert_eq!(result.min_clearance_m, live.min_clearance_m);
    }
}

//! A validated scenario, and the per-trial sampling of its distributions.

use crate::dist::{Dist, OneOf};
use crate::error::{InputError, parse_toml};
use crate::faults::{FaultPlan, Faults, faults_from_file};
use crate::presets::Presets;
use crate::schema::{LocalisationFile, OdometryFile, ScenarioFile};
use crate::sections::{door, error_models, header, obstacles, robot_and_lidar, sonar, task, walls};
use doorsim_msgs::{DoorEntry, DoorState, Point2, Pose2};
use doorsim_sim::{
    DoorDynamics, DoorSpec, LayoutError, LidarSpec, MountSpec, ObstacleSpec, OdometrySpec,
    RobotSpec, Sim, SimError, WallSpec, WorldSpec,
};
pub use doorsim_stack::Pipeline;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// More trials than this in one scenario is taken for a typo.
pub const MAX_TRIALS: u64 = 1_000_000;

/// A door before its state is drawn.
#[derive(Debug, Clone)]
pub struct DoorTemplate {
    /// Placement and geometry: the door-database entry.
    pub entry: DoorEntry,
    /// Hinge dynamics.
    pub dynamics: DoorDynamics,
    /// Initial state(s).
    pub state: OneOf<DoorState>,
    /// Opening angle override, degrees.
    pub angle_deg: Option<Dist>,
}

/// The task of every trial.
#[derive(Debug, Clone)]
pub struct Task {
    /// Index of the door to pass.
    pub door_index: usize,
    /// Goal in the map, metres.
    pub goal: Point2,
    /// Goal radius, metres.
    pub goal_radius_m: f64,
    /// Whether leaf contact is allowed (pushing).
    pub allow_leaf_contact: bool,
    /// Stuck detection window, seconds.
    pub stuck_time_s: f64,
    /// Per-stage timeouts of the traversal, seconds.
    pub stage_timeouts_s: doorsim_control::StageTimeouts,
}

/// A validated, runnable scenario.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// Name, unique within a run.
    pub name: String,
    /// What validates but cannot work as it seems to ask (printed, never fatal).
    pub warnings: Vec<InputError>,
    /// Description.
    pub description: String,
    /// Where it came from (a path, or `builtin:…`).
    pub origin: String,
    /// Number of trials.
    pub trials: u64,
    /// Base seed.
    pub seed: u64,
    /// Pipelines to run.
    pub pipelines: Vec<Pipeline>,
    /// Time limit of a trial, seconds.
    pub time_limit_s: f64,
    /// The success rate below which the scenario fails in JUnit (CI), in [0, 1].
    pub min_success_rate: Option<f64>,
    /// Physics step, seconds.
    pub dt_s: f64,
    /// Controller period, seconds.
    pub control_period_s: f64,
    /// Walls, rooms expanded.
    pub walls: Vec<WallSpec>,
    /// Doors.
    pub doors: Vec<DoorTemplate>,
    /// Obstacles.
    pub obstacles: Vec<ObstacleSpec>,
    /// Robot preset name.
    pub robot_name: String,
    /// Robot body.
    pub robot: RobotSpec,
    /// Start pose distribution: x (m), y (m), yaw (deg).
    pub start: [Dist; 3],
    /// LiDAR.
    pub lidar: LidarSpec,
    /// LiDAR mount.
    pub lidar_mount: MountSpec,
    /// The sonar ring, if the robot has one (and the scenario leaves it on).
    pub sonar: Option<SonarConfig>,
    /// The arm, if the robot has one (and the scenario leaves it on).
    pub arm: Option<doorsim_msgs::ArmSpec>,
    /// Believed-pose error model.
    pub localisation: LocalisationFile,
    /// Odometry error model.
    pub odometry: OdometryFile,
    /// The task.
    pub task: Task,
    /// The camera, if the scenario has one.
    pub camera: Option<CameraConfig>,
    /// What cameras see: materials, lights, windows, stairs.
    pub scene: crate::scene::SceneConfig,
    /// Injected faults.
    pub faults: Faults,
}

pub use doorsim_camera::{CameraConfig, Exposure};

/// A robot's sonar ring in a scenario (seed 001 §4).
#[derive(Debug, Clone, PartialEq)]
pub struct SonarConfig {
    /// The ring: mounts on the base (metres, radians), beams, ranges (metres), firing
    /// groups and group period (seconds).
    pub spec: doorsim_msgs::SonarSpec,
    /// How the simulated ring departs from the spec (range noise in metres, rays per beam).
    pub model: doorsim_sim::SonarModel,
}

/// One trial's sampled world and errors.
#[derive(Debug, Clone)]
pub struct TrialSetup {
    /// The world, door states drawn.
    pub world: WorldSpec,
    /// True start pose, `map_from_base`.
    pub start: Pose2,
    /// Believed start pose, `map_from_base` as localisation reports it.
    pub believed_start: Pose2,
    /// Odometry error of this trial.
    pub odometry: OdometrySpec,
    /// Faults of this trial.
    pub faults: FaultPlan,
}

/// Independent random streams of a trial, so adding draws to one leaves the others alone.
#[derive(Debug, Clone, Copy)]
pub enum Stream {
    /// Door states and angles.
    World = 1,
    /// Start pose.
    Start = 2,
    /// Localisation error.
    Localisation = 3,
    /// Odometry errors and noise.
    Odometry = 4,
    /// LiDAR noise.
    Lidar = 5,
    /// Randomised perception (RANSAC).
    Perception = 6,
    /// Camera noise.
    Camera = 7,
    /// The faults of a trial: when and how large.
    FaultPlan = 8,
    /// Run-time fault draws: which scans drop, where sectors fall.
    FaultEvents = 9,
    /// Sonar range noise.
    Sonar = 10,
}

/// Draws of a trial's start before its distribution is declared to leave no room.
pub const START_DRAWS: u32 = 100;
/// Trials whose starts validation draws.
const START_CHECK_TRIALS: u64 = 16;

fn splitmix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

fn fnv1a(text: &str) -> u64 {
    text.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01B3)
    })
}

/// Default opening angle distribution of a state, degrees (seed 000 §4's four states).
fn default_angle_deg(state: DoorState) -> Dist {
    match state {
        DoorState::Closed => Dist::Fixed(0.0),
        DoorState::Unlatched => Dist::Uniform {
            uniform: [2.0, 8.0],
        },
        DoorState::PartlyOpen => Dist::Uniform {
            uniform: [20.0, 60.0],
        },
        DoorState::FullyOpen => Dist::Uniform {
            uniform: [85.0, 95.0],
        },
    }
}

impl Scenario {
    /// Parses and validates scenario text. `origin` names the file in errors; `stem` is the
    /// default name.
    pub fn from_text(
        origin: &str,
        stem: &str,
        text: &str,
        presets: &Presets,
    ) -> Result<Self, InputError> {
        let file: ScenarioFile = parse_toml(origin, text)?;
        Self::from_file(origin, stem, file, presets)
    }

    /// Validates a parsed scenario file.
    pub fn from_file(
        origin: &str,
        stem: &str,
        file: ScenarioFile,
        presets: &Presets,
    ) -> Result<Self, InputError> {
        let o = origin;
        let (name, pipelines) = header(o, stem, &file)?;
        let walls = walls(o, &file)?;
        let doors = (0..file.doors.len())
            .map(|i| door(o, i, &file, presets))
            .collect::<Result<Vec<_>, _>>()?;
        let mut obstacles = obstacles(o, &file)?;
        let (scene, stairs_footprints) = crate::scene::scene_from_file(o, &file, presets)?;
        obstacles.extend(stairs_footprints);
        let (robot_preset, lidar) = robot_and_lidar(o, &file, presets)?;
        let sonar = sonar(o, &file, robot_preset, presets)?;
        let arm = crate::sections::arm(o, &file, robot_preset, presets)?;
        error_models(o, &file)?;
        let task = task(o, &file, &doors)?;
        crate::world_checks::check_world(o, &file, &doors, &walls)?;
        let faults = faults_from_file(o, &file.faults)?;
        crate::world_checks::check_person(
            o,
            &file,
            &walls,
            &faults,
            &doors[task.door_index].entry,
        )?;
        let warnings = crate::world_checks::warnings(o, &file, &doors[task.door_index]);
        let scenario = Scenario {
            warnings,
            name,
            description: file.description.clone(),
            origin: origin.to_string(),
            trials: file.trials,
            seed: file.seed,
            pipelines,
            time_limit_s: file.time_limit_s,
            min_success_rate: file.min_success_rate,
            dt_s: file.dt_s,
            control_period_s: 1.0 / file.control_rate_hz,
            walls,
            doors,
            obstacles,
            robot_name: file.robot.preset.clone(),
            robot: robot_preset.body.clone(),
            start: [
                file.robot.x_m.clone(),
                file.robot.y_m.clone(),
                file.robot.yaw_deg.clone(),
            ],
            lidar,
            lidar_mount: robot_preset.lidar_mount,
            sonar,
            arm,
            localisation: file.localisation.clone(),
            odometry: file.odometry.clone(),
            task,
            camera: file
                .camera
                .as_ref()
                .map(|c| crate::camera::camera_from_file(o, c))
                .transpose()?,
            scene,
            faults,
        };
        for pipeline in &scenario.pipelines {
            scenario
                .check_sensors(*pipeline)
                .map_err(|m| InputError::field(o, "pipelines", m))?;
        }
        scenario.check_start_poses()?;
        Ok(scenario)
    }

    /// Whether `pipeline` can run here: the sensors it reads exist (a camera that must be
    /// level, as for the depth pipeline's virtual scan of the horizon rows, has no tilt).
    pub fn check_sensors(&self, pipeline: Pipeline) -> Result<(), String> {
        let Some(needs) = pipeline.needs().camera else {
            return Ok(());
        };
        let name = pipeline.name();
        match &self.camera {
            None => Err(format!("the {name} pipeline needs a [camera] section")),
            Some(c) if needs.level && c.pan_tilt_rad[1] != 0.0 => Err(format!(
                "the {name} pipeline needs a level camera (camera.tilt_deg = 0, got {})",
                c.pan_tilt_rad[1].to_degrees()
            )),
            Some(_) => Ok(()),
        }
    }

    /// Draws the starts of the first trials as runs will (redrawing colliding ones) and
    /// refuses a start distribution that leaves the robot no room, or a door not in a wall.
    fn check_start_poses(&self) -> Result<(), InputError> {
        for trial in 0..self.trials.min(START_CHECK_TRIALS) {
            self.sample(trial)?;
        }
        Ok(())
    }

    /// Draws trial `trial`'s true start pose from its own stream, redrawing one whose
    /// footprint overlaps anything in `world` (up to [`START_DRAWS`] draws), so a start
    /// distribution that clips a pillar is never charged to the stack.
    fn draw_start(&self, trial: u64, world: &WorldSpec) -> Result<Pose2, InputError> {
        let mut rng = self.rng(trial, Stream::Start);
        let mut last_hit = None;
        for _ in 0..START_DRAWS {
            let start = Pose2::new(
                self.start[0].sample(&mut rng),
                self.start[1].sample(&mut rng),
                self.start[2].sample(&mut rng).to_radians(),
            );
            match Sim::new(world, &self.robot, start, self.dt_s) {
                Ok(_) => return Ok(start),
                Err(SimError::StartInCollision { surface, .. }) => {
                    last_hit = Some((start, surface))
                }
                Err(SimError::Layout(e)) => return Err(self.layout_error(&e)),
            }
        }
        let (p, surface) = last_hit.map_or((Pose2::default(), String::new()), |(p, s)| {
            (
                p,
                format!("a {} (index {})", s.kind.name().replace('_', " "), s.index),
            )
        });
        Err(InputError::field(
            &self.origin,
            "robot",
            format!(
                "the start distribution (robot.x_m, robot.y_m, robot.yaw_deg) put the robot inside something in all {START_DRAWS} draws of trial {trial} (the last inside {surface} at ({:.3} m, {:.3} m, {:.1}°)): move it clear of walls, frames and obstacles",
                p.x,
                p.y,
                p.theta.to_degrees()
            ),
        ))
    }

    fn layout_error(&self, e: &LayoutError) -> InputError {
        let LayoutError::DoorNotInWall { id } = e;
        let index = self
            .doors
            .iter()
            .position(|d| &d.entry.id == id)
            .unwrap_or(0);
        InputError::field(&self.origin, &format!("doors[{index}]"), e.to_string())
    }

    fn world_with(
        &self,
        mut state_angle_deg: impl FnMut(&DoorTemplate) -> (DoorState, f64),
    ) -> WorldSpec {
        WorldSpec {
            walls: self.walls.clone(),
            doors: self
                .doors
                .iter()
                .map(|d| {
                    let (state, angle_deg) = state_angle_deg(d);
                    let max = d.dynamics.max_opening_deg;
                    DoorSpec {
                        entry: d.entry.clone(),
                        dynamics: d.dynamics.clone(),
                        opening_angle_rad: angle_deg.clamp(0.0, max).to_radians(),
                        latched: state == DoorState::Closed,
                    }
                })
                .collect(),
            obstacles: self.obstacles.clone(),
        }
    }

    /// The random stream `stream` of trial `trial` (a pure function of scenario name, seed,
    /// trial and stream).
    pub fn rng(&self, trial: u64, stream: Stream) -> ChaCha8Rng {
        ChaCha8Rng::seed_from_u64(self.stream_seed(trial, stream))
    }

    /// The seed of stream `stream` of trial `trial` (what [`Self::rng`] seeds with), for a
    /// component that builds its own generator, such as a robot stack.
    pub fn stream_seed(&self, trial: u64, stream: Stream) -> u64 {
        let key = splitmix64(self.seed ^ splitmix64(fnv1a(&self.name)))
            ^ splitmix64(trial.wrapping_mul(0x1000_0000_01B3) ^ (stream as u64));
        splitmix64(key)
    }

    /// Seed reported for a trial, enough with the scenario to replay it.
    pub fn trial_seed(&self, trial: u64) -> u64 {
        splitmix64(self.seed ^ splitmix64(fnv1a(&self.name)) ^ trial)
    }

    /// Draws trial `trial`'s world, start and errors. Fails (bad input) only when the start
    /// distribution leaves no room for the robot.
    pub fn sample(&self, trial: u64) -> Result<TrialSetup, InputError> {
        let mut world_rng = self.rng(trial, Stream::World);
        let world = self.world_with(|d| {
            let state = d.state.sample(&mut world_rng).unwrap_or(DoorState::Closed);
            let angle = d
                .angle_deg
                .clone()
                .unwrap_or_else(|| default_angle_deg(state));
            (state, angle.sample(&mut world_rng))
        });
        let start = self.draw_start(trial, &world)?;
        let mut loc_rng = self.rng(trial, Stream::Localisation);
        let loc = &self.localisation;
        let door = &self.doors[self.task.door_index].entry;
        let along_door = loc.door_distance_fraction.sample(&mut loc_rng)
            * start.translation().distance(door.center());
        let offset = door.axis().scale(along_door);
        let believed_start = Pose2::new(
            start.x + loc.x_m.sample(&mut loc_rng) + offset.x,
            start.y + loc.y_m.sample(&mut loc_rng) + offset.y,
            doorsim_msgs::normalize_angle(
                start.theta + loc.yaw_deg.sample(&mut loc_rng).to_radians(),
            ),
        );
        let mut odo_rng = self.rng(trial, Stream::Odometry);
        let odometry = OdometrySpec {
            left_scale_error: self.odometry.scale_error.sample(&mut odo_rng),
            right_scale_error: self.odometry.scale_error.sample(&mut odo_rng),
            noise_fraction: self.odometry.noise_fraction,
        };
        let faults = self
            .faults
            .plan(&mut self.rng(trial, Stream::FaultPlan), door, start);
        Ok(TrialSetup {
            world,
            start,
            believed_start,
            odometry,
            faults,
        })
    }
}

//! A validated scenario, and the per-trial sampling of its distributions.

use crate::dist::{Dist, OneOf};
use crate::error::{InputError, parse_toml};
use crate::presets::{Presets, names};
use crate::schema::{LocalisationFile, ObstacleKind, OdometryFile, ScenarioFile};
use doorsim_msgs::{DoorEntry, DoorState, Point2, Pose2};
use doorsim_sim::{
    DoorDynamics, DoorSpec, LayoutError, LidarSpec, MountSpec, ObstacleShape, ObstacleSpec,
    OdometrySpec, RobotSpec, Sim, SimError, WallSpec, WorldSpec,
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
}

pub use doorsim_camera::{CameraConfig, Exposure};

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
}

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

fn positive(origin: &str, path: &str, value: f64) -> Result<(), InputError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(InputError::field(
            origin,
            path,
            format!("must be a finite positive number, got {value}"),
        ))
    }
}

fn non_negative(origin: &str, path: &str, value: f64) -> Result<(), InputError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(InputError::field(
            origin,
            path,
            format!("must be a finite number ≥ 0, got {value}"),
        ))
    }
}

fn finite_point(origin: &str, path: &str, p: Point2) -> Result<(), InputError> {
    if p.is_finite() {
        Ok(())
    } else {
        Err(InputError::field(
            origin,
            path,
            format!("coordinates must be finite, got [{}, {}]", p.x, p.y),
        ))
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
        let name = file.name.clone().unwrap_or_else(|| stem.to_string());
        if name.trim().is_empty() {
            return Err(InputError::field(o, "name", "must not be empty"));
        }
        if file.trials == 0 || file.trials > MAX_TRIALS {
            return Err(InputError::field(
                o,
                "trials",
                format!("must be between 1 and {MAX_TRIALS}, got {}", file.trials),
            ));
        }
        positive(o, "time_limit_s", file.time_limit_s)?;
        positive(o, "dt_s", file.dt_s)?;
        if file.dt_s > 0.05 {
            return Err(InputError::field(
                o,
                "dt_s",
                format!(
                    "{} s is too coarse for contact physics (at most 0.05 s)",
                    file.dt_s
                ),
            ));
        }
        if file.time_limit_s / file.dt_s > 1e8 {
            return Err(InputError::field(
                o,
                "time_limit_s",
                "more than 10⁸ physics steps per trial",
            ));
        }
        positive(o, "control_rate_hz", file.control_rate_hz)?;
        let pipelines = match &file.pipelines {
            None => vec![Pipeline::Oracle],
            Some(list) if list.is_empty() => {
                return Err(InputError::field(
                    o,
                    "pipelines",
                    "must name at least one pipeline",
                ));
            }
            Some(list) => list
                .iter()
                .enumerate()
                .map(|(i, n)| {
                    Pipeline::parse(n)
                        .map_err(|m| InputError::field(o, &format!("pipelines[{i}]"), m))
                })
                .collect::<Result<Vec<_>, _>>()?,
        };

        let mut walls = Vec::new();
        for (i, room) in file.rooms.iter().enumerate() {
            let path = format!("rooms[{i}]");
            finite_point(o, &format!("{path}.min"), room.min)?;
            finite_point(o, &format!("{path}.max"), room.max)?;
            positive(
                o,
                &format!("{path}.wall_thickness_m"),
                room.wall_thickness_m,
            )?;
            if room.min.x >= room.max.x || room.min.y >= room.max.y {
                return Err(InputError::field(
                    o,
                    &path,
                    "min must be below and left of max",
                ));
            }
            walls.push(WallSpec {
                points: vec![
                    room.min,
                    Point2::new(room.max.x, room.min.y),
                    room.max,
                    Point2::new(room.min.x, room.max.y),
                ],
                thickness_m: room.wall_thickness_m,
                closed: true,
            });
        }
        for (i, wall) in file.walls.iter().enumerate() {
            let path = format!("walls[{i}]");
            if wall.points.len() < 2 {
                return Err(InputError::field(
                    o,
                    &format!("{path}.points"),
                    "a wall needs at least two points",
                ));
            }
            for (k, p) in wall.points.iter().enumerate() {
                finite_point(o, &format!("{path}.points[{k}]"), *p)?;
            }
            positive(o, &format!("{path}.thickness_m"), wall.thickness_m)?;
            walls.push(WallSpec {
                points: wall.points.clone(),
                thickness_m: wall.thickness_m,
                closed: wall.closed,
            });
        }

        let mut doors = Vec::new();
        for (i, door) in file.doors.iter().enumerate() {
            let path = format!("doors[{i}]");
            if file.doors[..i].iter().any(|d| d.id == door.id) {
                return Err(InputError::field(
                    o,
                    &format!("{path}.id"),
                    format!("door id '{}' is used twice", door.id),
                ));
            }
            let preset = match &door.preset {
                Some(p) => Some(presets.door(p).ok_or_else(|| {
                    InputError::field(
                        o,
                        &format!("{path}.preset"),
                        format!(
                            "unknown door preset '{p}' (known: {})",
                            names(&presets.doors)
                        ),
                    )
                })?),
                None => None,
            };
            let geometry = door
                .geometry
                .clone()
                .or_else(|| preset.map(|p| p.geometry.clone()))
                .ok_or_else(|| InputError::field(o, &path, "needs a preset or a geometry table"))?;
            let dynamics = door
                .dynamics
                .clone()
                .or_else(|| preset.map(|p| p.dynamics.clone()))
                .ok_or_else(|| InputError::field(o, &path, "needs a preset or a dynamics table"))?;
            finite_point(o, &format!("{path}.hinge"), door.hinge)?;
            finite_point(o, &format!("{path}.lock"), door.lock)?;
            let entry = DoorEntry {
                id: door.id.clone(),
                hinge: door.hinge,
                lock: door.lock,
                direction: door.direction,
                geometry,
            };
            if entry.width() < 0.2 {
                return Err(InputError::field(
                    o,
                    &format!("{path}.lock"),
                    format!("hinge and lock are only {:.3} m apart", entry.width()),
                ));
            }
            entry
                .geometry
                .validate(entry.width())
                .map_err(|e| InputError::field(o, &format!("{path}.geometry"), e.to_string()))?;
            positive(
                o,
                &format!("{path}.dynamics.leaf_mass_kg"),
                dynamics.leaf_mass_kg,
            )?;
            non_negative(
                o,
                &format!("{path}.dynamics.hinge_damping_nms_per_rad"),
                dynamics.hinge_damping_nms_per_rad,
            )?;
            non_negative(
                o,
                &format!("{path}.dynamics.hinge_friction_nm"),
                dynamics.hinge_friction_nm,
            )?;
            non_negative(
                o,
                &format!("{path}.dynamics.closer_stiffness_nm_per_rad"),
                dynamics.closer_stiffness_nm_per_rad,
            )?;
            if !(dynamics.max_opening_deg > 0.0 && dynamics.max_opening_deg < 180.0) {
                return Err(InputError::field(
                    o,
                    &format!("{path}.dynamics.max_opening_deg"),
                    format!("must be in (0, 180), got {}", dynamics.max_opening_deg),
                ));
            }
            if door.state.values().is_empty() {
                return Err(InputError::field(
                    o,
                    &format!("{path}.state"),
                    "empty distribution: choice has no values",
                ));
            }
            if let Some(angle) = &door.angle_deg {
                let angle_path = format!("{path}.angle_deg");
                angle.validate(o, &angle_path)?;
                if angle
                    .support_points()
                    .iter()
                    .any(|a| *a < 0.0 || *a > dynamics.max_opening_deg)
                {
                    return Err(InputError::field(
                        o,
                        &angle_path,
                        format!(
                            "angles must lie in [0, max_opening_deg = {}]",
                            dynamics.max_opening_deg
                        ),
                    ));
                }
            }
            doors.push(DoorTemplate {
                entry,
                dynamics,
                state: door.state.clone(),
                angle_deg: door.angle_deg.clone(),
            });
        }

        let mut obstacles = Vec::new();
        for (i, ob) in file.obstacles.iter().enumerate() {
            let path = format!("obstacles[{i}]");
            finite_point(o, &format!("{path}.center"), ob.center)?;
            let shape = match ob.kind {
                ObstacleKind::Box => {
                    let size = ob.size_m.ok_or_else(|| {
                        InputError::field(o, &path, "a box needs size_m = [x, y]")
                    })?;
                    positive(o, &format!("{path}.size_m[0]"), size[0])?;
                    positive(o, &format!("{path}.size_m[1]"), size[1])?;
                    ObstacleShape::Box { size_m: size }
                }
                ObstacleKind::Cylinder => {
                    let r = ob
                        .radius_m
                        .ok_or_else(|| InputError::field(o, &path, "a cylinder needs radius_m"))?;
                    positive(o, &format!("{path}.radius_m"), r)?;
                    ObstacleShape::Cylinder { radius_m: r }
                }
            };
            if !ob.yaw_deg.is_finite() {
                return Err(InputError::field(
                    o,
                    &format!("{path}.yaw_deg"),
                    "must be finite",
                ));
            }
            obstacles.push(ObstacleSpec {
                map_from_obstacle: Pose2::from_parts(ob.center, ob.yaw_deg.to_radians()),
                shape,
            });
        }

        let (scene, stairs_footprints) = crate::scene::scene_from_file(o, &file, presets)?;
        obstacles.extend(stairs_footprints);

        let robot_preset = presets.robot(&file.robot.preset).ok_or_else(|| {
            InputError::field(
                o,
                "robot.preset",
                format!(
                    "unknown robot preset '{}' (known: {})",
                    file.robot.preset,
                    names(&presets.robots)
                ),
            )
        })?;
        file.robot.x_m.validate(o, "robot.x_m")?;
        file.robot.y_m.validate(o, "robot.y_m")?;
        file.robot.yaw_deg.validate(o, "robot.yaw_deg")?;
        let lidar_name = file
            .lidar
            .preset
            .clone()
            .unwrap_or_else(|| robot_preset.lidar.clone());
        let mut lidar = presets
            .lidar(&lidar_name)
            .ok_or_else(|| {
                InputError::field(
                    o,
                    "lidar.preset",
                    format!(
                        "unknown lidar preset '{lidar_name}' (known: {})",
                        names(&presets.lidars)
                    ),
                )
            })?
            .spec
            .clone();
        if let Some(noise) = file.lidar.noise_std_m {
            non_negative(o, "lidar.noise_std_m", noise)?;
            lidar.noise_std_m = noise;
        }
        if let Some(k) = file.lidar.average_scans {
            if k == 0 || k > 1000 {
                return Err(InputError::field(
                    o,
                    "lidar.average_scans",
                    format!("must be between 1 and 1000, got {k}"),
                ));
            }
            lidar.average_scans = k;
        }

        let loc = &file.localisation;
        loc.x_m.validate(o, "localisation.x_m")?;
        loc.y_m.validate(o, "localisation.y_m")?;
        loc.yaw_deg.validate(o, "localisation.yaw_deg")?;
        loc.door_distance_fraction
            .validate(o, "localisation.door_distance_fraction")?;
        file.odometry
            .scale_error
            .validate(o, "odometry.scale_error")?;
        non_negative(o, "odometry.noise_fraction", file.odometry.noise_fraction)?;

        let task = &file.task;
        let door_index = doors
            .iter()
            .position(|d| d.entry.id == task.door)
            .ok_or_else(|| {
                InputError::field(o, "task.door", format!("no door with id '{}'", task.door))
            })?;
        finite_point(o, "task.goal", task.goal)?;
        positive(o, "task.goal_radius_m", task.goal_radius_m)?;
        positive(o, "task.stuck_time_s", task.stuck_time_s)?;
        for stage in doorsim_control::StageName::ALL {
            if let Some(limit) = task.stage_timeouts_s.of(stage) {
                positive(o, &format!("task.stage_timeouts_s.{stage}"), limit)?;
            }
        }

        let scenario = Scenario {
            name,
            description: file.description.clone(),
            origin: origin.to_string(),
            trials: file.trials,
            seed: file.seed,
            pipelines,
            time_limit_s: file.time_limit_s,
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
            localisation: file.localisation.clone(),
            odometry: file.odometry.clone(),
            task: Task {
                door_index,
                goal: task.goal,
                goal_radius_m: task.goal_radius_m,
                allow_leaf_contact: task.allow_leaf_contact,
                stuck_time_s: task.stuck_time_s,
                stage_timeouts_s: task.stage_timeouts_s,
            },
            camera: file
                .camera
                .as_ref()
                .map(|c| crate::camera::camera_from_file(o, c))
                .transpose()?,
            scene,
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

    /// Builds the world at the corners of the start distribution and refuses starts in walls.
    fn check_start_poses(&self) -> Result<(), InputError> {
        let world = self.world_with(|door| {
            let state = door
                .state
                .values()
                .first()
                .copied()
                .unwrap_or(DoorState::Closed);
            let angle = door
                .angle_deg
                .clone()
                .unwrap_or_else(|| default_angle_deg(state));
            let support = angle.support_points();
            (state, support[support.len() / 2])
        });
        for x in self.start[0].support_points() {
            for y in self.start[1].support_points() {
                for yaw in self.start[2].support_points() {
                    let start = Pose2::new(x, y, yaw.to_radians());
                    match Sim::new(&world, &self.robot, start, self.dt_s) {
                        Ok(_) => {}
                        Err(SimError::Layout(e)) => {
                            let LayoutError::DoorNotInWall { id } = &e;
                            let index = self
                                .doors
                                .iter()
                                .position(|d| &d.entry.id == id)
                                .unwrap_or(0);
                            return Err(InputError::field(
                                &self.origin,
                                &format!("doors[{index}]"),
                                e.to_string(),
                            ));
                        }
                        Err(SimError::StartInCollision { surface, .. }) => {
                            return Err(InputError::field(
                                &self.origin,
                                "robot",
                                format!(
                                    "start pose ({x:.3} m, {y:.3} m, {yaw:.1}°) puts the robot inside a {} (index {}): move the start distribution",
                                    surface.kind.name().replace('_', " "),
                                    surface.index
                                ),
                            ));
                        }
                    }
                }
            }
        }
        Ok(())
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

    /// Draws trial `trial`'s world, start and errors.
    pub fn sample(&self, trial: u64) -> TrialSetup {
        let mut world_rng = self.rng(trial, Stream::World);
        let world = self.world_with(|d| {
            let state = d.state.sample(&mut world_rng).unwrap_or(DoorState::Closed);
            let angle = d
                .angle_deg
                .clone()
                .unwrap_or_else(|| default_angle_deg(state));
            (state, angle.sample(&mut world_rng))
        });
        let mut start_rng = self.rng(trial, Stream::Start);
        let start = Pose2::new(
            self.start[0].sample(&mut start_rng),
            self.start[1].sample(&mut start_rng),
            self.start[2].sample(&mut start_rng).to_radians(),
        );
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
        TrialSetup {
            world,
            start,
            believed_start,
            odometry,
        }
    }
}

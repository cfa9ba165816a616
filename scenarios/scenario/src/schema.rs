//! The scenario file format (TOML), as written by users. Every table rejects unknown keys.
//! [`crate::scenario::Scenario::from_file`] validates it into a runnable scenario.

use crate::dist::{Dist, OneOf};
use doorsim_msgs::{DoorGeometry, DoorState, OpeningDirection, Point2};
use doorsim_sim::DoorDynamics;
use serde::Deserialize;

/// A whole scenario file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioFile {
    /// Scenario name; defaults to the file stem.
    pub name: Option<String>,
    /// What the scenario shows.
    #[serde(default)]
    pub description: String,
    /// Number of trials.
    pub trials: u64,
    /// Base seed of the trials.
    pub seed: u64,
    /// Pipelines to run, by name; default `["oracle"]`.
    pub pipelines: Option<Vec<String>>,
    /// Simulated time after which a trial times out, seconds.
    pub time_limit_s: f64,
    /// The success rate below which the scenario fails in JUnit (CI), in [0, 1].
    pub min_success_rate: Option<f64>,
    /// Physics time step, seconds.
    #[serde(default = "default_dt")]
    pub dt_s: f64,
    /// Controller rate, hertz.
    #[serde(default = "default_control_rate")]
    pub control_rate_hz: f64,
    /// Rectangular rooms: four walls each.
    #[serde(default)]
    pub rooms: Vec<RoomFile>,
    /// Free-form walls.
    #[serde(default)]
    pub walls: Vec<WallFile>,
    /// Doors, cut into the walls they sit in.
    #[serde(default)]
    pub doors: Vec<DoorFile>,
    /// Static obstacles.
    #[serde(default)]
    pub obstacles: Vec<ObstacleFile>,
    /// The robot and its start-pose distribution.
    pub robot: RobotFile,
    /// LiDAR overrides.
    #[serde(default)]
    pub lidar: LidarFile,
    /// Sonar-ring overrides: another ring, or none.
    #[serde(default)]
    pub sonar: SonarFile,
    /// Error of the robot's believed start pose.
    #[serde(default)]
    pub localisation: LocalisationFile,
    /// Wheel-odometry error.
    #[serde(default)]
    pub odometry: OdometryFile,
    /// What the robot must do.
    pub task: TaskFile,
    /// A camera on a pan-tilt head (rendered for recordings).
    #[serde(default)]
    pub camera: Option<CameraFile>,
    /// What the camera sees beyond the 2D world: materials, lights.
    #[serde(default)]
    pub scene: SceneFile,
    /// Windows in wall faces (emissive panes casting daylight).
    #[serde(default)]
    pub windows: Vec<doorsim_render::Window>,
    /// Flights of stairs: an obstacle footprint to the 2D world, steps to the camera.
    #[serde(default)]
    pub stairs: Vec<StairsFile>,
    /// Injected faults.
    #[serde(default)]
    pub faults: crate::faults::FaultsFile,
}

/// Materials and lights of the rendered scene.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    /// Materials preset (`doorsim list`).
    #[serde(default = "default_scene_preset")]
    pub materials: String,
    /// Per-surface overrides of the preset.
    #[serde(default)]
    pub material: MaterialOverrides,
    /// Lighting preset (`doorsim list`).
    #[serde(default = "default_scene_preset")]
    pub lighting: String,
    /// Ambient strength override.
    pub ambient: Option<f32>,
    /// Directional light strength override.
    pub directional: Option<f32>,
    /// Lamps, besides the lights windows cast.
    #[serde(default)]
    pub lights: Vec<doorsim_render::PointLight>,
}

impl Default for SceneFile {
    fn default() -> Self {
        Self {
            materials: default_scene_preset(),
            material: MaterialOverrides::default(),
            lighting: default_scene_preset(),
            ambient: None,
            directional: None,
            lights: Vec::new(),
        }
    }
}

fn default_scene_preset() -> String {
    "office".into()
}

/// Materials replacing the preset's, per kind of surface.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaterialOverrides {
    /// Walls.
    pub wall: Option<doorsim_render::Material>,
    /// Door frames and heads.
    pub frame: Option<doorsim_render::Material>,
    /// Door leaves.
    pub leaf: Option<doorsim_render::Material>,
    /// Handles.
    pub handle: Option<doorsim_render::Material>,
    /// Obstacles.
    pub obstacle: Option<doorsim_render::Material>,
    /// Floor.
    pub floor: Option<doorsim_render::Material>,
    /// Ceiling.
    pub ceiling: Option<doorsim_render::Material>,
    /// Stairs.
    pub stairs: Option<doorsim_render::Material>,
    /// Window panes.
    pub window: Option<doorsim_render::Material>,
}

/// A straight flight of stairs going up.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StairsFile {
    /// Middle of the first riser's foot, map frame, metres.
    pub start: Point2,
    /// Direction of ascent, degrees (map frame, counter-clockwise from +x).
    #[serde(default)]
    pub heading_deg: f64,
    /// Width, metres.
    #[serde(default = "default_stairs_width")]
    pub width_m: f64,
    /// Number of steps.
    pub steps: u32,
    /// Rise per step, metres (seed 003: about 0.2).
    #[serde(default = "default_stairs_rise")]
    pub rise_m: f64,
    /// Run per step, metres (seed 003: about 0.3).
    #[serde(default = "default_stairs_run")]
    pub run_m: f64,
}

fn default_stairs_width() -> f64 {
    1.2
}

fn default_stairs_rise() -> f64 {
    0.2
}

fn default_stairs_run() -> f64 {
    0.3
}

/// A fixed exposure gain or `"auto"`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ExposureFile {
    /// A fixed gain.
    Gain(f32),
    /// Automatic exposure aiming at a mean grey level of 0.45.
    Auto,
}

impl<'de> Deserialize<'de> for ExposureFile {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct Visitor;
        impl serde::de::Visitor<'_> for Visitor {
            type Value = ExposureFile;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a gain (a number, 1 = nominal) or \"auto\"")
            }
            fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<ExposureFile, E> {
                Ok(ExposureFile::Gain(v as f32))
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<ExposureFile, E> {
                Ok(ExposureFile::Gain(v as f32))
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<ExposureFile, E> {
                Ok(ExposureFile::Gain(v as f32))
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<ExposureFile, E> {
                match v {
                    "auto" => Ok(ExposureFile::Auto),
                    other => Err(E::invalid_value(serde::de::Unexpected::Str(other), &self)),
                }
            }
        }
        deserializer.deserialize_any(Visitor)
    }
}

impl Default for ExposureFile {
    fn default() -> Self {
        Self::Gain(1.0)
    }
}

/// A camera on a Playbot-like pan-tilt head.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraFile {
    /// Intrinsics preset: kinect_v1, bumblebee or lens_6mm.
    pub preset: String,
    /// Frame rate, hertz.
    #[serde(default = "default_camera_rate")]
    pub rate_hz: f64,
    /// Pan angle, degrees (left positive).
    #[serde(default)]
    pub pan_deg: f64,
    /// Tilt angle, degrees (down positive).
    #[serde(default)]
    pub tilt_deg: f64,
    /// Noise model: none or kinect_v1.
    #[serde(default = "default_camera_noise")]
    pub noise: String,
    /// Radial distortion of the actual lens, second order (perception is told none).
    #[serde(default)]
    pub k1: f64,
    /// Radial distortion, fourth order.
    #[serde(default)]
    pub k2: f64,
    /// Calibration error of the focal lengths, as a fraction (0.02: 2 % long).
    #[serde(default)]
    pub focal_error: f64,
    /// Calibration error of the principal point, pixels.
    #[serde(default)]
    pub principal_error_px: [f64; 2],
    /// Exposure: a gain (1 = nominal) or `"auto"`.
    #[serde(default)]
    pub exposure: ExposureFile,
    /// Pan-tilt head preset: `playbot` (on the base), `playbot_waist` (on the arm's
    /// waist, seed 002) or `turtlebot_kinect` (fixed, 0.45 m up, seed 003).
    #[serde(default = "default_head")]
    pub head: String,
    /// Waist angle of the arm, degrees (left positive), for heads on a waist.
    #[serde(default)]
    pub waist_deg: f64,
    /// Where the camera body actually sits from its nominal mount, metres (x forward,
    /// y left, z up in the nominal camera frame); perception is told zero.
    #[serde(default)]
    pub mount_error_m: [f64; 3],
    /// Roll, pitch, yaw of the actual camera body against the nominal one, degrees.
    #[serde(default)]
    pub mount_error_deg: [f64; 3],
    /// A rectified stereo pair (seed 002's Bumblebee: 0.12): the right camera this far
    /// along the left's optical +x, metres; absent: one camera.
    #[serde(default)]
    pub stereo_baseline_m: Option<f64>,
    /// Whether the camera gives a colour (RGB) image beside the grey one (seed 002 §4.1
    /// compares the handle's HSV saturation).
    #[serde(default)]
    pub colour: bool,
}

fn default_head() -> String {
    "playbot".into()
}

fn default_camera_rate() -> f64 {
    10.0
}

fn default_camera_noise() -> String {
    "none".into()
}

fn default_dt() -> f64 {
    0.01
}

fn default_control_rate() -> f64 {
    20.0
}

/// A rectangular room, wall centre lines on its boundary.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RoomFile {
    /// Lower-left corner, metres.
    pub min: Point2,
    /// Upper-right corner, metres.
    pub max: Point2,
    /// Wall thickness, metres.
    #[serde(default = "default_wall_thickness")]
    pub wall_thickness_m: f64,
}

fn default_wall_thickness() -> f64 {
    0.12
}

/// A polyline wall.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WallFile {
    /// Centre-line vertices, metres.
    pub points: Vec<Point2>,
    /// Thickness, metres.
    #[serde(default = "default_wall_thickness")]
    pub thickness_m: f64,
    /// Whether the last vertex joins the first.
    #[serde(default)]
    pub closed: bool,
}

/// A door.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DoorFile {
    /// Door name, unique.
    pub id: String,
    /// Door preset name (`doorsim list`); `geometry` and `dynamics` override it.
    pub preset: Option<String>,
    /// Inline geometry (seed 000 §2).
    pub geometry: Option<DoorGeometry>,
    /// Inline dynamics.
    pub dynamics: Option<DoorDynamics>,
    /// Hinge pivot in the map, metres.
    pub hinge: Point2,
    /// Lock point in the map, metres.
    pub lock: Point2,
    /// DIN 107 opening direction.
    pub direction: OpeningDirection,
    /// Initial state (seed 000 §4), or a choice of states.
    pub state: OneOf<DoorState>,
    /// Opening angle, degrees; defaults per state.
    pub angle_deg: Option<Dist>,
}

/// An obstacle.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObstacleFile {
    /// "box" or "cylinder".
    pub kind: ObstacleKind,
    /// Centre in the map, metres.
    pub center: Point2,
    /// Box side lengths, metres.
    pub size_m: Option<[f64; 2]>,
    /// Cylinder radius, metres.
    pub radius_m: Option<f64>,
    /// Box yaw, degrees.
    #[serde(default)]
    pub yaw_deg: f64,
    /// Height for cameras, metres (a person about 1.7); default 0.9.
    pub height_m: Option<f64>,
}

/// Obstacle shape kinds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ObstacleKind {
    /// An oriented box.
    Box,
    /// An upright cylinder.
    Cylinder,
}

/// The robot.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotFile {
    /// Robot preset name.
    pub preset: String,
    /// Start x in the map, metres.
    pub x_m: Dist,
    /// Start y in the map, metres.
    pub y_m: Dist,
    /// Start yaw in the map, degrees.
    pub yaw_deg: Dist,
    /// Arm preset (`assets/arms/`) in place of the robot preset's, or `"none"` for no
    /// arm; absent: the robot preset's.
    #[serde(default)]
    pub arm: Option<String>,
}

/// LiDAR overrides of the robot's preset.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LidarFile {
    /// Another LiDAR preset.
    pub preset: Option<String>,
    /// Range noise, metres.
    pub noise_std_m: Option<f64>,
    /// Scans averaged per message.
    pub average_scans: Option<u32>,
}

/// Sonar-ring overrides of the robot's preset (seed 001 §4).
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SonarFile {
    /// `false` takes the robot's ring off; `true` requires one (the robot's or `preset`).
    pub enabled: Option<bool>,
    /// Another sonar-ring preset (`assets/sonars/`).
    pub preset: Option<String>,
    /// Range noise, metres.
    pub noise_std_m: Option<f64>,
}

/// Error of the believed start pose, added in the map frame.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LocalisationFile {
    /// x error, metres.
    #[serde(default)]
    pub x_m: Dist,
    /// y error, metres.
    #[serde(default)]
    pub y_m: Dist,
    /// Yaw error, degrees.
    #[serde(default)]
    pub yaw_deg: Dist,
    /// Extra error along the door plane as a fraction of the start's distance to the door
    /// centre (seed 001 §4: up to 25 %).
    #[serde(default)]
    pub door_distance_fraction: Dist,
}

/// Wheel-odometry error.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OdometryFile {
    /// Per-wheel scale error, drawn once per wheel and trial (0.01 = 1 %).
    #[serde(default)]
    pub scale_error: Dist,
    /// White noise on each wheel's travel, fraction of it.
    #[serde(default)]
    pub noise_fraction: f64,
}

/// The traversal task.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TaskFile {
    /// The door to pass.
    pub door: String,
    /// Goal position on the far side, map, metres.
    pub goal: Point2,
    /// Goal region radius, metres.
    #[serde(default = "default_goal_radius")]
    pub goal_radius_m: f64,
    /// Whether touching the leaf (pushing it) is allowed rather than a collision.
    #[serde(default)]
    pub allow_leaf_contact: bool,
    /// A robot that moves less than 2 cm in this long is stuck, seconds.
    #[serde(default = "default_stuck_time")]
    pub stuck_time_s: f64,
    /// Longest time each traversal stage may run, seconds (`[task.stage_timeouts_s]`,
    /// keys `detect`, `align`, `unlatch`, `push`, `pass`, `clear`; unset: no limit).
    #[serde(default)]
    pub stage_timeouts_s: doorsim_control::StageTimeouts,
}

fn default_goal_radius() -> f64 {
    0.3
}

fn default_stuck_time() -> f64 {
    5.0
}

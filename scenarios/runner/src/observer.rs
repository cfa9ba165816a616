//! What watches a trial without changing it: recorders and observation logs.

use crate::result::TrialResult;
use doorsim_control::StageName;
use doorsim_msgs::{Commands, DoorEntry, Observations, Point2, Pose2, WheelSpeeds};
use doorsim_render::{Frame, Intrinsics, PanTilt};
use doorsim_sim::{Surface, SurfaceKind};
use doorsim_stack::RobotStack;
use std::path::PathBuf;

/// The static scene, handed over once before the first tick.
#[derive(Debug, Clone, Copy)]
pub struct SceneView<'a> {
    /// Outlines of walls, frames and obstacles in the map, metres.
    pub outlines: &'a [(Surface, Vec<Point2>)],
    /// The door-database entry of the task door.
    pub door: &'a DoorEntry,
    /// The footprint outline in the base frame, metres.
    pub footprint_in_base: &'a [Point2],
    /// The LiDAR mount, when the trial's stack reads the LiDAR.
    pub base_from_laser: Option<Pose2>,
    /// The renderer's static scene (walls, frames with heads, obstacles, stairs, windows)
    /// as a triangle mesh in the map, metres (z up): what the camera sees.
    pub static_mesh: &'a doorsim_render::Mesh,
    /// The goal in the map, metres.
    pub goal_in_map: Point2,
    /// The goal region's radius, metres.
    pub goal_radius_m: f64,
}

/// Everything an observer reads at one control tick.
#[derive(Debug, Clone, Copy)]
pub struct TickView<'a> {
    /// Simulated time, seconds.
    pub time_s: f64,
    /// True `map_from_base`.
    pub map_from_base: Pose2,
    /// Believed `map_from_base` (localisation + odometry).
    pub believed_map_from_base: Pose2,
    /// Pure odometry from the true start, `map_from_base`.
    pub odometry_map_from_base: Pose2,
    /// What the stack saw this tick.
    pub observations: &'a Observations,
    /// What it answered.
    pub commands: &'a Commands,
    /// Its stage after this tick.
    pub stage: StageName,
    /// True opening angle of the task door, radians.
    pub door_angle_rad: f64,
    /// Outline of the task door's leaf in the map.
    pub leaf_outline: &'a [Point2],
    /// Wheel speeds the base driver set.
    pub wheels: WheelSpeeds,
    /// Footprint-to-frame clearance, metres.
    pub clearance_m: Option<f64>,
}

/// Why an observer could not keep its record.
pub type ObserverError = Box<dyn std::error::Error + Send + Sync>;

/// Watches a trial; nothing flows back into it.
pub trait TrialObserver {
    /// The static scene, once, before the first tick.
    fn scene(&mut self, scene: &SceneView<'_>);
    /// One control tick; `stack` may draw its overlays.
    fn tick(&mut self, view: &TickView<'_>, stack: &dyn RobotStack);
    /// A camera frame as sensed, with the nominal intrinsics and the head it was taken on.
    fn camera_frame(
        &mut self,
        _time_s: f64,
        _image: &Frame,
        _nominal: &Intrinsics,
        _head: &PanTilt,
    ) {
    }
    /// A contact that began.
    fn contact(&mut self, _time_s: f64, _surface: SurfaceKind, _point_in_map: Point2) {}
    /// A warning line.
    fn text(&mut self, _time_s: f64, _path: &str, _text: &str) {}
    /// Whether it wants camera frames (they are rendered for it if nothing else needs them).
    fn wants_camera(&self) -> bool {
        false
    }
    /// The trial ended: write the outcome and close; returns the file written.
    fn finish(self: Box<Self>, result: &TrialResult) -> Result<PathBuf, ObserverError>;
}

//! `doorsim snapshot`: one labelled scan and the ground truth at a chosen instant.

use crate::trial::Trial;
use doorsim_msgs::{DoorKeypoints, DoorState, LaserScan, Pose2};
use doorsim_scenario::{Pipeline, Scenario};
use rand::SeedableRng;
use serde::Serialize;

/// Ground truth of one door at the snapshot instant.
#[derive(Debug, Clone, Serialize)]
pub struct DoorSnapshot {
    /// Door id.
    pub id: String,
    /// Opening angle, radians.
    pub opening_angle_rad: f64,
    /// Opening angle, degrees.
    pub opening_angle_deg: f64,
    /// State.
    pub state: DoorState,
    /// Whether latched.
    pub latched: bool,
    /// Keypoints in the map, metres.
    pub keypoints_in_map: DoorKeypoints,
    /// Keypoints in the laser frame, metres.
    pub keypoints_in_laser: DoorKeypoints,
}

/// `truth.json`.
#[derive(Debug, Clone, Serialize)]
pub struct TruthSnapshot {
    /// Scenario.
    pub scenario: String,
    /// Trial index.
    pub trial: u64,
    /// Simulated time, seconds.
    pub time_s: f64,
    /// True robot pose.
    pub map_from_base: Pose2,
    /// True laser pose.
    pub map_from_laser: Pose2,
    /// The LiDAR mount.
    pub base_from_laser: Pose2,
    /// Believed robot pose (localisation + odometry).
    pub believed_map_from_base: Pose2,
    /// Every door.
    pub doors: Vec<DoorSnapshot>,
    /// The camera, when one was rendered.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub camera: Option<doorsim_camera::CameraTruth>,
}

/// A rendered camera frame and its ground truth.
pub type CameraShot = (doorsim_render::Frame, doorsim_camera::CameraTruth);

/// Why a snapshot could not be taken.
#[derive(Debug, thiserror::Error)]
pub enum SnapshotError {
    /// The trial cannot be set up: its start distribution leaves the robot no room.
    #[error(transparent)]
    Start(doorsim_scenario::InputError),
    /// The camera could not render.
    #[error(transparent)]
    Render(doorsim_render::RenderError),
}

/// Runs trial `trial` under `pipeline` until `time_s` (or its end), takes a fresh scan and,
/// when asked, renders the camera.
pub fn take(
    scenario: &Scenario,
    pipeline: Pipeline,
    trial: u64,
    time_s: f64,
    camera: Option<&doorsim_camera::CameraRequest>,
) -> Result<(LaserScan, TruthSnapshot, Option<CameraShot>), SnapshotError> {
    let mut t = Trial::new(scenario, pipeline, trial).map_err(SnapshotError::Start)?;
    while t.sim.time_s() + 1e-9 < time_s && !t.is_over() {
        t.step();
    }
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(scenario.trial_seed(trial));
    let scan = t.lidar.scan(&t.sim, &mut rng);
    let map_from_base = t.sim.robot_pose();
    let base_from_laser = t.lidar.base_from_laser();
    let map_from_laser = map_from_base * base_from_laser;
    let laser_from_map = map_from_laser.inverse();
    let doors = (0..t.sim.door_count())
        .filter_map(|i| t.sim.door_truth(i))
        .map(|d| DoorSnapshot {
            opening_angle_deg: d.opening_angle_rad.to_degrees(),
            keypoints_in_laser: d.keypoints_in_map.transformed(&laser_from_map),
            id: d.id,
            opening_angle_rad: d.opening_angle_rad,
            state: d.state,
            latched: d.latched,
            keypoints_in_map: d.keypoints_in_map,
        })
        .collect();
    let truth = TruthSnapshot {
        scenario: scenario.name.clone(),
        trial,
        time_s: t.sim.time_s(),
        map_from_base,
        map_from_laser,
        base_from_laser,
        believed_map_from_base: t.believed_map_from_base(),
        doors,
        camera: None,
    };
    let shot = camera
        .map(|request| {
            doorsim_camera::shoot(&t.sim, &scenario.scene, request, &mut rng)
                .map_err(SnapshotError::Render)
        })
        .transpose()?;
    Ok((scan, truth, shot))
}

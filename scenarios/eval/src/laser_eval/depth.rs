//! Seed 000 §6: the heuristic detector on a virtual laser scan taken from a depth camera's
//! image instead of the LiDAR. The paper's SCITOS G5 carries a SICK S300 (0.5°) that cannot
//! resolve flush doors with 4 mm gaps; a scan from its depth camera (under 0.1°) could, with
//! no retraining. Each sample of the LaserDoors-like set is scanned both ways from the same
//! pose: by a 0.5° LiDAR, and by a level depth camera (an Azure-Kinect-like 120° view by
//! default, with the Kinect noise model) whose row band at the horizon becomes the scan.

use super::evaluate::{GroupStats, SampleResult, evaluate_sample};
use super::generate::{LaserSample, SampleError, detector_rng, generate_with_sim};
use super::suite::{DoorClass, EvalSuite};
use doorsim_camera::SceneConfig;
use doorsim_msgs::DoorState;
use doorsim_msgs::image::DepthImage;
use doorsim_perception::depth_scan::virtual_scan;
use doorsim_perception::laser::{HeuristicDoorDetector, LaserDoorParams};
use doorsim_render::{Backend, CameraNoise, Frame, Intrinsics, Renderer, camera_from_optical};
use glam::{DAffine3, DVec3};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// The LiDAR of §6's SCITOS G5 (SICK S300), degrees.
pub const S300_RESOLUTION_DEG: f64 = 0.5;

/// How the depth camera is mounted and read.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DepthScanSetup {
    /// Intrinsics of the depth camera.
    pub intrinsics: Intrinsics,
    /// Height of the (level) camera above the floor, metres.
    pub camera_height_m: f64,
    /// Rows either side of the principal row taken into the scan.
    pub band_half_rows: u32,
    /// Returns kept, metres (a Kinect's working range).
    pub range_m: [f64; 2],
    /// Sensor noise.
    pub noise: CameraNoise,
}

impl Default for DepthScanSetup {
    fn default() -> Self {
        Self {
            intrinsics: Intrinsics::AZURE_KINECT_WFOV,
            camera_height_m: 0.8,
            band_half_rows: 1,
            range_m: [0.5, 4.5],
            noise: CameraNoise::KINECT_V1,
        }
    }
}

/// One sample, scanned by both sensors.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PairedResult {
    /// The 0.5° LiDAR.
    pub lidar: SampleResult,
    /// The depth camera's virtual scan.
    pub depth: SampleResult,
}

/// Why the comparison could not run.
#[derive(Debug, thiserror::Error)]
pub enum DepthEvalError {
    /// A sample could not be drawn.
    #[error(transparent)]
    Sample(#[from] SampleError),
    /// No renderer for the depth camera.
    #[error("depth camera: {0}")]
    Render(String),
}

/// Scans every sample of `suite` (its LiDAR resolution replaced by the S300's) with the
/// LiDAR and with the depth camera of `setup` on `backend`, and runs the detector on both,
/// on the current rayon pool, in index order.
pub fn evaluate_depth(
    suite: &EvalSuite,
    params: &LaserDoorParams,
    setup: &DepthScanSetup,
    backend: Backend,
    progress: impl Fn() + Sync,
) -> Result<Vec<PairedResult>, DepthEvalError> {
    let mut suite = suite.clone();
    suite.settings.resolutions_deg = vec![S300_RESOLUTION_DEG];
    let scene = SceneConfig::default();
    // Few, long jobs: each job's first sample opens a graphics device.
    let per_job = suite
        .settings
        .samples
        .div_ceil(4 * rayon::current_num_threads())
        .max(1);
    (0..suite.settings.samples)
        .into_par_iter()
        .with_min_len(per_job)
        .map_init(
            || {
                (
                    HeuristicDoorDetector::new(params.clone()),
                    Renderer::new(backend).map_err(|e| e.to_string()),
                    Frame::default(),
                )
            },
            |(detector, renderer, frame), index| {
                let renderer = renderer
                    .as_mut()
                    .map_err(|e| DepthEvalError::Render(e.clone()))?;
                let (sample, sim) = generate_with_sim(&suite, index)?;
                let lidar = evaluate_sample(&sample, detector, suite.settings.seed);
                renderer
                    .set_mesh(&doorsim_camera::scene_mesh(&sim, &scene))
                    .map_err(|e| DepthEvalError::Render(e.to_string()))?;
                let scan_sample =
                    depth_sample(&sample, setup, renderer, frame, suite.settings.seed)
                        .map_err(|e| DepthEvalError::Render(e.to_string()))?;
                let depth = evaluate_sample(&scan_sample, detector, suite.settings.seed);
                progress();
                Ok(PairedResult { lidar, depth })
            },
        )
        .collect()
}

/// `sample` with its scan replaced by the depth camera's virtual scan from the same pose.
fn depth_sample(
    sample: &LaserSample,
    setup: &DepthScanSetup,
    renderer: &mut Renderer,
    frame: &mut Frame,
    seed: u64,
) -> Result<LaserSample, doorsim_render::RenderError> {
    let k = setup.intrinsics;
    let laser = sample.map_from_laser;
    // The camera body frame is the laser frame raised to the camera height.
    let world_from_optical =
        DAffine3::from_translation(DVec3::new(laser.x, laser.y, setup.camera_height_m))
            * DAffine3::from_rotation_z(laser.theta)
            * camera_from_optical();
    renderer.render_into(
        world_from_optical,
        &k,
        &doorsim_render::Lighting::default(),
        1.0,
        frame,
    )?;
    let mut rng = detector_rng(seed ^ 0xDE97_CA3E, sample.index);
    setup.noise.apply(frame, &k, &mut rng);
    let image = DepthImage {
        stamp_s: sample.scan.stamp_s,
        intrinsics: k,
        depth_m: std::mem::take(&mut frame.depth_m),
    };
    let rows = horizon_rows(&k, setup.band_half_rows);
    let scan = virtual_scan(&image, rows, setup.range_m, sample.scan.stamp_s);
    frame.depth_m = image.depth_m;
    Ok(LaserSample {
        resolution_deg: scan.angle_increment.to_degrees(),
        noise_std_m: 0.0,
        averaged_scans: 1,
        scan,
        ..sample.clone()
    })
}

pub use doorsim_perception::depth_scan::horizon_rows;

/// One row of the comparison.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DepthRow {
    /// Door family, or `all`.
    pub class: String,
    /// `closed` or `all` states.
    pub states: String,
    /// The 0.5° LiDAR.
    pub lidar: GroupStats,
    /// The depth camera's virtual scan.
    pub depth: GroupStats,
}

/// The comparison per door family and for closed doors (seed 000 §6's case: flush doors
/// in the closed state).
pub fn depth_report(results: &[PairedResult]) -> Vec<DepthRow> {
    let classes = [
        ("all", None),
        ("public", Some(DoorClass::Public)),
        ("private", Some(DoorClass::Private)),
        ("flush", Some(DoorClass::Flush)),
    ];
    let mut rows = Vec::new();
    for (name, class) in classes {
        for (states, closed_only) in [("all", false), ("closed", true)] {
            let keep = |r: &&PairedResult| {
                class.is_none_or(|c| r.lidar.class == c)
                    && (!closed_only || r.lidar.state == DoorState::Closed)
            };
            rows.push(DepthRow {
                class: name.into(),
                states: states.into(),
                lidar: GroupStats::of(results.iter().filter(keep).map(|r| &r.lidar)),
                depth: GroupStats::of(results.iter().filter(keep).map(|r| &r.depth)),
            });
        }
    }
    rows
}

/// The comparison as a Markdown table.
pub fn depth_markdown(rows: &[DepthRow], setup: &DepthScanSetup) -> String {
    let cell = |g: &GroupStats| {
        let found = if g.samples > 0 {
            100.0 * g.found as f64 / g.samples as f64
        } else {
            0.0
        };
        match g.mean_m {
            Some(m) => format!("{found:.0} % · {:.2} cm", 100.0 * m),
            None => format!("{found:.0} % · –"),
        }
    };
    let mut out = format!(
        "Seed 000 §6: a {S300_RESOLUTION_DEG}° LiDAR against a virtual scan from a level \
         {}×{} depth camera {:.2} m up (rows ±{} about the horizon, {:.1}–{:.1} m, Kinect-like \
         noise). Cells: found · mean keypoint error of the detections.\n\n\
         | doors | states | samples | LiDAR 0.5° | depth virtual scan |\n|---|---|---|---|---|\n",
        setup.intrinsics.width,
        setup.intrinsics.height,
        setup.camera_height_m,
        setup.band_half_rows,
        setup.range_m[0],
        setup.range_m[1],
    );
    for r in rows {
        out.push_str(&format!(
            "| {} | {} | {} | {} | {} |\n",
            r.class,
            r.states,
            r.lidar.samples,
            cell(&r.lidar),
            cell(&r.depth)
        ));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::laser_eval::RecordingPosition;

    #[test]
    fn a_noise_free_virtual_scan_from_the_middle_finds_closed_and_unlatched_doors_within_two_centimetres()
     {
        let suite = EvalSuite::from_text(
            "exact.toml",
            "[eval]\nnoise_std_m = [0.0, 0.0]\naverage_scans = [1]\norigin_offset_m = 0.0\n\
             origin_yaw_deg = 0.0\nprior_offset_m = 0.0\nprior_yaw_deg = 0.0\n",
        )
        .unwrap();
        let setup = DepthScanSetup {
            noise: CameraNoise::NONE,
            ..Default::default()
        };
        let mut renderer = Renderer::new(Backend::Auto).unwrap();
        let mut detector = HeuristicDoorDetector::new(suite.detector.clone());
        let mut frame = Frame::default();
        // Samples 8n..12n are the middle position, both sides, closed and unlatched. An
        // opened leaf's free end swings out of the camera's 62° view from 1 m away.
        for (class_door, index) in crate::laser_eval::middle_samples(&suite, 8..12) {
            let (sample, sim) = generate_with_sim(&suite, index).unwrap();
            assert_eq!(sample.position, RecordingPosition::Middle);
            renderer
                .set_mesh(&doorsim_camera::scene_mesh(&sim, &SceneConfig::default()))
                .unwrap();
            let scan = depth_sample(&sample, &setup, &mut renderer, &mut frame, 0).unwrap();
            let result = evaluate_sample(&scan, &mut detector, 0);
            let error = result.error_m.unwrap_or(f64::INFINITY);
            assert!(
                error < 0.02,
                "{class_door} {:?} {:?}: error {error} m, {:?}",
                sample.side,
                sample.state,
                result.not_found
            );
        }
    }
}

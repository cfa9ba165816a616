//! Seed 002's phase-I door search timed on rendered views: the bench room's door seen
//! from 3 m before it and 0.5 m aside through the Bumblebee-like camera on the Playbot
//! head, five views at (−20…20° pan, 20° up) as §5 takes them; corners, Canny lines and
//! the multiscale search of §3.3–3.4 on both cores (rayon), as the stack runs them.

use doorsim_camera::{CameraState, Exposure, capture};
use doorsim_msgs::image::GreyImage;
use doorsim_msgs::{CameraFrame, DoorEntry, Point2, Pose2};
use doorsim_perception::playbot::{
    FeatureConfig, FrameFace, FrameModel, PhaseSearch, SearchStats, View, face_seen, search,
};
use doorsim_render::{
    Backend, Calibration, CameraNoise, Intrinsics, PanTilt, PanTiltSpec, RadialDistortion, Renderer,
};
use doorsim_sim::Sim;
use rand::SeedableRng;
use std::time::Instant;

/// What the bench measured over its repeats.
pub struct PlaybotBench {
    /// Seconds per phase-I localisation (features of the five views and the search).
    pub search_s: Vec<f64>,
    /// The search's statistics (the same every repeat).
    pub stats: SearchStats,
    /// Distance of the found door centre from the truth, metres (NaN: none found).
    pub error_m: f64,
}

/// The phase-I bench, repeated `repeats` times; `None` without a renderer.
pub fn run(sim: &Sim, door: &DoorEntry, repeats: usize) -> Option<PlaybotBench> {
    let map_from_base = viewpoint(door);
    let frames = render_views(sim, map_from_base)?;
    let face = face_seen(door, map_from_base);
    let model = FrameModel::for_door(door, face, 2.05, 0.05);
    let phase = PhaseSearch::phase_one();
    let region = phase.first_region(&model);
    let features = FeatureConfig::default();
    let mut search_s = Vec::with_capacity(repeats);
    let mut last = None;
    for _ in 0..repeats {
        let started = Instant::now();
        let views: Vec<View> = frames
            .iter()
            .filter_map(|f| View::from_frame(f, &features))
            .collect();
        let result = search(&views, &model, &region, &phase.params);
        search_s.push(started.elapsed().as_secs_f64());
        last = Some(result);
    }
    let (found, stats) = last?;
    let truth = truth_in_base(door, map_from_base);
    let error_m = found.map_or(f64::NAN, |h| {
        let [x, y, _] = h.centre_in_base_m;
        truth.distance(Point2::new(x, y))
    });
    Some(PlaybotBench {
        search_s,
        stats,
        error_m,
    })
}

/// 3 m before the door centre on the side the leaf does not swing to, 0.5 m aside,
/// facing the wall.
fn viewpoint(door: &DoorEntry) -> Pose2 {
    let outward = door.swing_normal().scale(-1.0);
    let at = door.to_map(Point2::new(0.5 * door.width() + 0.5, 0.0)) + outward.scale(3.0);
    Pose2::from_parts(at, outward.scale(-1.0).angle())
}

/// The door centre (the mean of the model's corners) in the base frame.
fn truth_in_base(door: &DoorEntry, map_from_base: Pose2) -> Point2 {
    let centre = door.to_map(FrameFace::Outside.centre_in_door(door));
    map_from_base.inverse().transform_point(centre)
}

/// Phase I's five grey frames from `map_from_base`, with the Kinect-like grey noise.
fn render_views(sim: &Sim, map_from_base: Pose2) -> Option<Vec<CameraFrame>> {
    let mut renderer = Renderer::new(Backend::Auto).ok()?;
    let scene = doorsim_camera::SceneConfig::default();
    renderer
        .set_mesh(&doorsim_camera::static_scene_mesh(sim, &scene))
        .ok()?;
    renderer
        .set_moving_mesh(&doorsim_camera::moving_scene_mesh(sim, &scene))
        .ok()?;
    let k = Intrinsics::BUMBLEBEE;
    let calibration = Calibration::perturbed(k, 0.0, [0.0; 2], RadialDistortion::default());
    let mut state = CameraState::new(Exposure::Auto);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
    let world_from_base = doorsim_camera::world_from_base(map_from_base);
    let mut head = PanTilt::new(PanTiltSpec::playbot_waist());
    let mut frames = Vec::new();
    for [pan_deg, up_deg] in doorsim_control::PlaybotGains::default().first_views_deg {
        head.command(pan_deg.to_radians(), -up_deg.to_radians());
        for _ in 0..200 {
            head.step(0.01);
        }
        // A few frames per view so the automatic exposure settles.
        let mut grey = None;
        for _ in 0..5 {
            let frame = capture(
                &mut renderer,
                world_from_base * head.base_from_optical(),
                &calibration,
                &scene.lighting,
                &CameraNoise::KINECT_V1,
                &mut state,
                &mut rng,
            )
            .ok()?;
            grey = Some(frame.grey.clone());
        }
        frames.push(CameraFrame {
            stamp_s: 0.0,
            intrinsics: k,
            base_from_optical: doorsim_camera::pose3(head.base_from_optical()),
            grey: Some(GreyImage {
                stamp_s: 0.0,
                intrinsics: k,
                grey: grey?,
            }),
            depth: None,
            right: None,
            colour: None,
        });
    }
    Some(frames)
}

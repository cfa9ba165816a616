//! Seed 002's door search of each phase timed on rendered views of the bench room's door
//! through the Bumblebee-like camera on the Playbot head, as §5 takes them: phase I from
//! 3 m before the door and 0.5 m aside, five views at (−20…20° pan, 20° up), searched in
//! the first region; phases II and III from 2.5 m and 2 m (the 2 m visibility horizon,
//! §3.5), three tilts (26°, 10°, −6° up) at the pan that centres the door, searched about
//! a previous phase's door 10 cm and 5° off. Corners, Canny lines and the multiscale search
//! of §3.3–3.4 on both cores (rayon), as the stack runs them.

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

/// Phase `phase`'s (1, 2 or 3) bench, repeated `repeats` times; `None` without a
/// renderer.
pub fn run(sim: &Sim, door: &DoorEntry, phase: u32, repeats: usize) -> Option<PlaybotBench> {
    let map_from_base = viewpoint(door, phase);
    let truth = truth_in_base(door, map_from_base);
    let frames = render_views(sim, map_from_base, &views_deg(phase, truth))?;
    let face = face_seen(door, map_from_base);
    let model = FrameModel::for_door(door, face, 2.05, 0.05);
    let settings = PhaseSearch::of_phase(phase);
    let region = if phase == 1 {
        settings.first_region(&model)
    } else {
        settings.region_about(previous_estimate(&model, truth), PREVIOUS_YAW_ERROR_RAD)
    };
    let features = FeatureConfig::default();
    let mut search_s = Vec::with_capacity(repeats);
    let mut last = None;
    for _ in 0..repeats {
        let started = Instant::now();
        let views: Vec<View> = frames
            .iter()
            .filter_map(|f| View::from_frame(f, &features))
            .collect();
        let result = search(&views, &model, &region, &settings.params);
        search_s.push(started.elapsed().as_secs_f64());
        last = Some(result);
    }
    let (found, stats) = last?;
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

/// A previous phase's door error for the later phases' regions: along and across the
/// door (the base frame's y and x here), metres, …
const PREVIOUS_ERROR_M: [f64; 2] = [0.1, 0.1];
/// … and in yaw, radians.
const PREVIOUS_YAW_ERROR_RAD: f64 = 0.0873;

/// Before the door centre on the side the leaf does not swing to, facing the wall: phase
/// I 3 m out and 0.5 m aside, phase II 2.5 m out and 0.25 m aside, phase III at the 2 m
/// horizon on the door's normal.
fn viewpoint(door: &DoorEntry, phase: u32) -> Pose2 {
    let (out_m, aside_m) = match phase {
        1 => (3.0, 0.5),
        2 => (2.5, 0.25),
        _ => (2.0, 0.0),
    };
    let outward = door.swing_normal().scale(-1.0);
    let at = door.to_map(Point2::new(0.5 * door.width() + aside_m, 0.0)) + outward.scale(out_m);
    Pose2::from_parts(at, outward.scale(-1.0).angle())
}

/// The phase's views as (pan left, tilt up), degrees: phase I's five (§5), or the later
/// phases' three tilts at the pan of the door centre `truth` (base frame).
fn views_deg(phase: u32, truth: Point2) -> Vec<[f64; 2]> {
    let gains = doorsim_control::PlaybotGains::default();
    if phase == 1 {
        return gains.first_views_deg.to_vec();
    }
    let pan_deg = truth.angle().to_degrees();
    gains
        .later_tilts_up_deg
        .iter()
        .map(|&up| [pan_deg, up])
        .collect()
}

/// The door centre a previous phase left: the model centre's height over `truth` (base
/// frame) moved by [`PREVIOUS_ERROR_M`], metres.
fn previous_estimate(model: &FrameModel, truth: Point2) -> [f64; 3] {
    let [along, across] = PREVIOUS_ERROR_M;
    [truth.x + across, truth.y + along, model.centre().z]
}

/// The door centre (the mean of the model's corners) in the base frame.
fn truth_in_base(door: &DoorEntry, map_from_base: Pose2) -> Point2 {
    let centre = door.to_map(FrameFace::Outside.centre_in_door(door));
    map_from_base.inverse().transform_point(centre)
}

/// The grey frames of `views` (pan left, tilt up, degrees) from `map_from_base`, with the
/// Kinect-like grey noise.
fn render_views(sim: &Sim, map_from_base: Pose2, views: &[[f64; 2]]) -> Option<Vec<CameraFrame>> {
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
    for &[pan_deg, up_deg] in views {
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

//! Seed 002 §4.1's handle training set, rendered: the lever handle with its key plate seen
//! by the Bumblebee-like camera from 0.45–1.1 m before the leaf, under varied rotation
//! (camera roll ±12°, views off-axis by up to ±35°), illumination (ambient, directional
//! strength and direction, exposure) and contrast (leaf and handle albedo), with the grey
//! noise of the camera model. Each frame gives one positive crop (and its mirror image,
//! for levers pointing either way) and a negative image with the handle masked; the
//! cascade trains on those ([`doorsim_perception::cascade::train`]) as the paper trains
//! Viola-Jones on 1,500 instances synthesised from one template. The frames are rendered
//! in the scenario's material colours too; the handles' saturation histograms make the
//! template that removes false positives ([`SaturationTemplate`]).

use doorsim_camera::{CameraState, Exposure, SceneConfig, capture, scene_mesh};
use doorsim_msgs::image::GreyImage;
use doorsim_msgs::{CameraFrame, DoorEntry, Point2, StereoRight};
use doorsim_perception::GreyView;
use doorsim_perception::cascade::{
    Cascade, DetectParams, IntegralImage, NegativeImage, PixelBox, StageReport, TrainReport,
    detect, train,
};
use doorsim_perception::playbot::{
    ColourCheck, HandleConfig, KEYSLOT_BELOW_M, KEYSLOT_PROUD_M, SaturationHistogram,
    SaturationTemplate, StereoMatch, TEMPLATE_ALONG_M, TEMPLATE_HEIGHT_M, box_in_image,
    localise_handle, template_corners,
};
use doorsim_render::{Backend, Calibration, CameraNoise, Intrinsics, RadialDistortion, Renderer};
use doorsim_scenario::Scenario;
use doorsim_sim::Sim;
use glam::{DAffine3, DMat3, DVec3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

pub use doorsim_perception::cascade::TrainParams;

/// The cascade's base window, pixels (width, height): the template's 17 × 23 cm.
pub const HANDLE_WINDOW: [u32; 2] = [18, 24];

/// A rendered frame and where the handle template is in it.
#[derive(Debug, Clone, PartialEq)]
pub struct LabelledFrame {
    /// Columns.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// Grey levels, row-major.
    pub grey: Vec<u8>,
    /// The template's bounding box, pixels.
    pub handle: PixelBox,
    /// The camera, `world_from_optical` (map frame, z up).
    pub world_from_optical: DAffine3,
    /// The keyslot's centre (on its key plate), map frame, metres.
    pub keyslot_m: DVec3,
    /// Unit vector along the face towards the hinge, map frame.
    pub toward_hinge: DVec3,
    /// The right image of the Bumblebee-like pair ([`STEREO_BASELINE_M`] to the right).
    pub right_grey: Vec<u8>,
    /// The (left) colour image, RGB interleaved, its noise from a stream of its own.
    pub rgb: Vec<u8>,
}

/// The Bumblebee2's baseline, metres.
pub const STEREO_BASELINE_M: f64 = 0.12;

/// Why the set could not be rendered.
#[derive(Debug, thiserror::Error)]
pub enum HandleDataError {
    /// The scenario's trial could not be set up.
    #[error("{0}")]
    Scenario(String),
    /// No renderer.
    #[error("rendering the handle set: {0}")]
    Render(String),
}

/// `count` labelled frames of `scenario`'s door (its trials' doors, one per five frames) in
/// its materials' colours, drawn from `seed`; `progress` is called per frame.
pub fn render_frames(
    scenario: &Scenario,
    count: usize,
    seed: u64,
    progress: impl Fn(),
) -> Result<Vec<LabelledFrame>, HandleDataError> {
    let mut renderer =
        Renderer::new(Backend::Auto).map_err(|e| HandleDataError::Render(e.to_string()))?;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let k = Intrinsics::BUMBLEBEE;
    let calibration = Calibration::perturbed(k, 0.0, [0.0; 2], RadialDistortion::default());
    let mut frames = Vec::with_capacity(count);
    let mut scene_index = 0u64;
    while frames.len() < count {
        let setup = scenario
            .sample(seed.wrapping_mul(1_000_003).wrapping_add(scene_index))
            .map_err(|e| HandleDataError::Scenario(e.to_string()))?;
        scene_index += 1;
        let sim = Sim::new(&setup.world, &scenario.robot, setup.start, scenario.dt_s)
            .map_err(|e| HandleDataError::Scenario(e.to_string()))?;
        let Some(door) = sim.door_entry(scenario.task.door_index).cloned() else {
            return Err(HandleDataError::Scenario(
                "the task's door is missing".into(),
            ));
        };
        let scene = varied_scene(&scenario.scene, &mut rng);
        renderer
            .set_mesh(&scene_mesh(&sim, &scene))
            .map_err(|e| HandleDataError::Render(e.to_string()))?;
        for _ in 0..5 {
            if frames.len() >= count {
                break;
            }
            let world_from_optical = varied_view(&door, &mut rng);
            let Some(handle) = template_box(&door, world_from_optical, &k) else {
                continue;
            };
            let mut state = CameraState::new(Exposure::Fixed(rng.random_range(0.75..1.35)));
            state.colour_rng = Some(ChaCha8Rng::seed_from_u64(
                seed ^ (0xC010_0000_0000 + frames.len() as u64),
            ));
            let frame = capture(
                &mut renderer,
                world_from_optical,
                &calibration,
                &scene.lighting,
                &CameraNoise::KINECT_V1,
                &mut state,
                &mut rng,
            )
            .map_err(|e| HandleDataError::Render(e.to_string()))?;
            let (grey, rgb) = (frame.grey.clone(), frame.rgb.clone());
            let right_grey = render_right(
                &mut renderer,
                world_from_optical,
                &calibration,
                &scene,
                seed,
                frames.len(),
            )?;
            let keyslot_m = on_outside_face(&door, 0.0, KEYSLOT_PROUD_M, -KEYSLOT_BELOW_M);
            frames.push(LabelledFrame {
                width: k.width as usize,
                height: k.height as usize,
                grey,
                handle,
                world_from_optical,
                keyslot_m,
                toward_hinge: (on_outside_face(&door, 1.0, KEYSLOT_PROUD_M, -KEYSLOT_BELOW_M)
                    - keyslot_m)
                    .normalize_or_zero(),
                right_grey,
                rgb,
            });
            progress();
        }
    }
    Ok(frames)
}

/// The right image of the pair whose left camera is at `world_from_optical`, its noise
/// from a stream of its own (the left images, and so the training set, do not depend on
/// it).
fn render_right(
    renderer: &mut Renderer,
    world_from_optical: DAffine3,
    calibration: &Calibration,
    scene: &SceneConfig,
    seed: u64,
    index: usize,
) -> Result<Vec<u8>, HandleDataError> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ (0x5157_0000_0000 + index as u64));
    let mut state = CameraState::new(Exposure::Fixed(rng.random_range(0.75..1.35)));
    let world_from_right =
        world_from_optical * DAffine3::from_translation(DVec3::X * STEREO_BASELINE_M);
    capture(
        renderer,
        world_from_right,
        calibration,
        &scene.lighting,
        &CameraNoise::KINECT_V1,
        &mut state,
        &mut rng,
    )
    .map(|f| f.grey.clone())
    .map_err(|e| HandleDataError::Render(e.to_string()))
}

/// Materials and light drawn for one scene: the materials of `base` (their colours), with
/// leaf albedo 0.3–0.9, handle 0.15–0.6 (the contrast between them from strong to
/// reversed), ambient 0.15–0.6, the sun 0.2–0.9 from any azimuth, 20–70° high.
fn varied_scene(base: &SceneConfig, rng: &mut impl Rng) -> SceneConfig {
    let mut scene = SceneConfig {
        materials: base.materials,
        ..SceneConfig::default()
    };
    scene.materials.leaf.albedo = rng.random_range(0.3..0.9);
    scene.materials.handle.albedo = rng.random_range(0.15..0.6);
    scene.materials.frame.albedo = rng.random_range(0.3..0.8);
    scene.lighting.ambient = rng.random_range(0.15..0.6);
    scene.lighting.directional = rng.random_range(0.2..0.9);
    let azimuth: f32 = rng.random_range(0.0..std::f32::consts::TAU);
    let down: f32 = rng.random_range(20f32..70.0).to_radians();
    scene.lighting.direction = [
        azimuth.cos() * down.cos(),
        azimuth.sin() * down.cos(),
        -down.sin(),
    ];
    scene
}

/// Leaf-plane coordinates of the outside face (the side the robot pushes from) to the
/// map, z up: `along` from the handle's pivot towards the hinge, `out` off the face,
/// `up` above the lever's axis, metres.
fn on_outside_face(door: &DoorEntry, along: f64, out: f64, up: f64) -> DVec3 {
    let g = &door.geometry;
    let pivot = g.leaf_reach() - g.handle_offset;
    let p = door.to_map(Point2::new(pivot - along, -g.leaf_thickness - out));
    DVec3::new(p.x, p.y, g.handle_height + up)
}

/// A camera 0.45–1.1 m before the outside face, up to 0.35 m either way along it and
/// 0.05–0.55 m above the lever, aimed at the template's centre within ±4 cm, rolled
/// within ±12°.
fn varied_view(door: &DoorEntry, rng: &mut impl Rng) -> DAffine3 {
    let eye = on_outside_face(
        door,
        rng.random_range(-0.35..0.35),
        rng.random_range(0.45..1.1),
        rng.random_range(0.05..0.55),
    );
    let centre_along = 0.5 * (TEMPLATE_ALONG_M[0] + TEMPLATE_ALONG_M[1]);
    let centre_up = 0.5 * (TEMPLATE_HEIGHT_M[0] + TEMPLATE_HEIGHT_M[1]);
    let target = on_outside_face(
        door,
        centre_along + rng.random_range(-0.04..0.04),
        0.0,
        centre_up + rng.random_range(-0.04..0.04),
    );
    look_at(eye, target, rng.random_range(-12f64..12.0).to_radians())
}

/// `world_from_optical` of a camera at `eye` looking at `target` (z up), rolled by `roll`
/// about its optical axis.
pub fn look_at(eye: DVec3, target: DVec3, roll_rad: f64) -> DAffine3 {
    let forward = (target - eye).normalize_or_zero();
    let right = forward.cross(DVec3::Z).normalize_or_zero();
    let down = forward.cross(right);
    let rolled = DMat3::from_axis_angle(forward, roll_rad);
    DAffine3 {
        matrix3: rolled * DMat3::from_cols(right, down, forward),
        translation: eye,
    }
}

/// The template's bounding box in the image, or `None` when part of it is outside the
/// image or behind the camera.
fn template_box(
    door: &DoorEntry,
    world_from_optical: DAffine3,
    k: &Intrinsics,
) -> Option<PixelBox> {
    let optical_from_world = world_from_optical.inverse();
    let corners = template_corners().map(|[along, out, up]| {
        optical_from_world
            .transform_point3(on_outside_face(door, along, out, up))
            .to_array()
    });
    box_in_image(corners, k)
}

/// The handle crops of `frames` scaled to the window, each also mirrored left to right:
/// the template's box widened or heightened about its centre to the window's aspect.
pub fn positives(frames: &[LabelledFrame], window: [u32; 2]) -> Vec<Vec<u8>> {
    let mut out = Vec::with_capacity(2 * frames.len());
    for f in frames {
        let Some(image) =
            image::GrayImage::from_raw(f.width as u32, f.height as u32, f.grey.clone())
        else {
            continue;
        };
        let b = to_aspect(f.handle, window);
        let (u, v) = (b.u.max(0.0) as u32, b.v.max(0.0) as u32);
        let w = (b.width.round() as u32)
            .min(image.width().saturating_sub(u))
            .max(1);
        let h = (b.height.round() as u32)
            .min(image.height().saturating_sub(v))
            .max(1);
        let crop = image::imageops::crop_imm(&image, u, v, w, h).to_image();
        let patch = image::imageops::resize(
            &crop,
            window[0],
            window[1],
            image::imageops::FilterType::Triangle,
        );
        out.push(image::imageops::flip_horizontal(&patch).into_raw());
        out.push(patch.into_raw());
    }
    out
}

/// `b` grown about its centre to the aspect of `window`.
fn to_aspect(b: PixelBox, window: [u32; 2]) -> PixelBox {
    let aspect = f64::from(window[0]) / f64::from(window[1]);
    let (w, h) = if b.width / b.height > aspect {
        (b.width, b.width / aspect)
    } else {
        (b.height * aspect, b.height)
    };
    let [cu, cv] = b.centre();
    PixelBox {
        u: cu - 0.5 * w,
        v: cv - 0.5 * h,
        width: w,
        height: h,
    }
}

/// The frames as negative images, their handles masked.
pub fn negatives(frames: &[LabelledFrame]) -> Vec<NegativeImage> {
    frames
        .iter()
        .map(|f| NegativeImage {
            width: f.width,
            height: f.height,
            grey: f.grey.clone(),
            exclude: vec![f.handle],
        })
        .collect()
}

/// How a cascade does on held-out frames.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct HandleEval {
    /// Frames evaluated.
    pub frames: usize,
    /// Frames whose best detection in the region about the handle is on it (centre within
    /// a quarter of the box's width, size within 35 %).
    pub found: usize,
    /// Detections elsewhere in those regions, per frame.
    pub false_per_region: f64,
    /// Detections anywhere off the handle in the whole frame, per frame.
    pub false_per_frame: f64,
    /// Mean distance of the found boxes' centres from the truth, pixels.
    pub centre_error_px: f64,
}

/// The region the stack searches: the true box grown threefold about its centre (an
/// estimate's few centimetres at under a metre).
pub fn search_region(b: PixelBox) -> PixelBox {
    let [cu, cv] = b.centre();
    PixelBox {
        u: cu - 1.5 * b.width,
        v: cv - 1.5 * b.height,
        width: 3.0 * b.width,
        height: 3.0 * b.height,
    }
}

/// Whether detection box `d` is the handle of box `truth` (compared at the window's aspect).
pub fn on_handle(d: &PixelBox, truth: &PixelBox) -> bool {
    let t = to_aspect(*truth, HANDLE_WINDOW);
    let [du, dv] = d.centre();
    let [tu, tv] = t.centre();
    (du - tu).hypot(dv - tv) < 0.25 * t.width && (d.width / t.width - 1.0).abs() < 0.35
}

/// The saturation template of the handles in `frames` (their boxes at the window's
/// aspect, as detections cover them).
pub fn saturation_template(frames: &[LabelledFrame]) -> Option<SaturationTemplate> {
    let histograms: Vec<SaturationHistogram> = frames
        .iter()
        .filter_map(|f| {
            SaturationHistogram::of_box(&f.rgb, f.width, &to_aspect(f.handle, HANDLE_WINDOW))
        })
        .collect();
    SaturationTemplate::from_handles(&histograms)
}

/// The colour check of frame `f` against `template`, if any.
fn colour_check<'a>(
    f: &'a LabelledFrame,
    template: Option<&'a SaturationTemplate>,
) -> Option<ColourCheck<'a>> {
    template.map(|template| ColourCheck {
        rgb: &f.rgb,
        template,
    })
}

/// `cascade` on `frames`: in each frame's search region and over the whole frame; with a
/// `template`, detections failing its colour check are dropped first.
pub fn evaluate(
    cascade: &Cascade,
    frames: &[LabelledFrame],
    params: &DetectParams,
    template: Option<&SaturationTemplate>,
) -> HandleEval {
    let (mut found, mut false_region, mut false_frame, mut error) = (0, 0usize, 0usize, 0.0);
    for f in frames {
        let ii = IntegralImage::new(f.width, f.height, &f.grey);
        let passes = |d: &doorsim_perception::cascade::Detection| {
            template.is_none_or(|t| t.accepts(&f.rgb, f.width, &d.bbox))
        };
        let mut region = detect(cascade, &ii, Some(search_region(f.handle)), params);
        region.retain(passes);
        if let Some(best) = region.first().filter(|d| on_handle(&d.bbox, &f.handle)) {
            found += 1;
            let [a, b] = [
                best.bbox.centre(),
                to_aspect(f.handle, HANDLE_WINDOW).centre(),
            ];
            error += (a[0] - b[0]).hypot(a[1] - b[1]);
        }
        false_region += region
            .iter()
            .filter(|d| !on_handle(&d.bbox, &f.handle))
            .count();
        let mut whole = detect(cascade, &ii, None, params);
        whole.retain(passes);
        false_frame += whole
            .iter()
            .filter(|d| d.bbox.overlap(&f.handle) < 0.3)
            .count();
    }
    let n = frames.len().max(1) as f64;
    HandleEval {
        frames: frames.len(),
        found,
        false_per_region: false_region as f64 / n,
        false_per_frame: false_frame as f64 / n,
        centre_error_px: if found > 0 {
            error / found as f64
        } else {
            f64::NAN
        },
    }
}

/// How well the handle localiser places the keyslot on held-out frames.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct KeyslotEval {
    /// Frames evaluated.
    pub frames: usize,
    /// Frames with a keyslot found.
    pub found: usize,
    /// Median distance along the face between where the keyslot's ray meets the true face
    /// and the true keyslot, metres.
    pub median_along_error_m: f64,
    /// The 90th percentile of that error, metres.
    pub p90_along_error_m: f64,
    /// Frames whose keyslot matched in the right image.
    pub stereo_found: usize,
    /// Median error of the keyslot's stereo depth, metres.
    pub median_depth_error_m: f64,
    /// The 90th percentile of that error, metres.
    pub p90_depth_error_m: f64,
}

/// The localiser (cascade, medial line, keyslot, stereo depth) on `frames`, each searched
/// in its region about the true box (as the stack's estimate predicts it): the keyslot's
/// ray met with the true face against the true keyslot, along the face; and the stereo
/// depth against the keyslot's true depth. With a `template`, as the stack does with a
/// colour camera.
pub fn evaluate_keyslot(
    cascade: &Cascade,
    frames: &[LabelledFrame],
    template: Option<&SaturationTemplate>,
) -> KeyslotEval {
    let config = HandleConfig::default();
    let (mut along, mut depth) = (Vec::new(), Vec::new());
    for f in frames {
        let Some((a, d)) = keyslot_errors(cascade, f, colour_check(f, template), &config) else {
            continue;
        };
        along.push(a);
        depth.extend(d);
    }
    let (along_median, along_p90) = percentiles(&mut along);
    let (depth_median, depth_p90) = percentiles(&mut depth);
    KeyslotEval {
        frames: frames.len(),
        found: along.len(),
        median_along_error_m: along_median,
        p90_along_error_m: along_p90,
        stereo_found: depth.len(),
        median_depth_error_m: depth_median,
        p90_depth_error_m: depth_p90,
    }
}

/// One frame's along-face error and, if the keyslot matched in the right image, its
/// depth error, metres.
fn keyslot_errors(
    cascade: &Cascade,
    f: &LabelledFrame,
    colour: Option<ColourCheck<'_>>,
    config: &HandleConfig,
) -> Option<(f64, Option<f64>)> {
    let k = Intrinsics::BUMBLEBEE;
    let frame = CameraFrame {
        stamp_s: 0.0,
        intrinsics: k,
        base_from_optical: doorsim_camera::pose3(f.world_from_optical),
        grey: Some(GreyImage {
            stamp_s: 0.0,
            intrinsics: k,
            grey: f.grey.clone(),
        }),
        depth: None,
        right: Some(StereoRight {
            baseline_m: STEREO_BASELINE_M,
            grey: GreyImage {
                stamp_s: 0.0,
                intrinsics: k,
                grey: f.right_grey.clone(),
            },
        }),
        colour: None,
    };
    let view = GreyView {
        width: f.width,
        height: f.height,
        grey: &f.grey,
    };
    let fix = localise_handle(
        cascade,
        view,
        colour,
        search_region(f.handle),
        f.handle.width,
        config,
    )?
    .with_stereo_depth(&frame, &StereoMatch::default());
    fix.keyslot_px?;
    let (o, d) = fix.keyslot_ray_in_base(&frame);
    let (o, d) = (DVec3::from_array(o), DVec3::from_array(d));
    // The face: through the keyslot, normal across the face (horizontal).
    let normal = f.toward_hinge.cross(DVec3::Z);
    let t = (f.keyslot_m - o).dot(normal) / d.dot(normal);
    let along = (o + t * d - f.keyslot_m).dot(f.toward_hinge).abs();
    let true_depth = f
        .world_from_optical
        .inverse()
        .transform_point3(f.keyslot_m)
        .z;
    Some((along, fix.keyslot_depth_m.map(|z| (z - true_depth).abs())))
}

/// The median and 90th percentile of `values` (sorted in place); NaN when empty.
fn percentiles(values: &mut [f64]) -> (f64, f64) {
    values.sort_by(f64::total_cmp);
    let at = |q: f64| {
        values
            .get(((values.len() as f64 - 1.0) * q).round() as usize)
            .copied()
            .unwrap_or(f64::NAN)
    };
    (at(0.5), at(0.9))
}

/// What training reports beside the model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HandleTrainingReport {
    /// The scenario whose doors were rendered.
    pub scenario: String,
    /// Seed of the views and of training.
    pub seed: u64,
    /// The cascade's base window, pixels.
    pub window_px: [u32; 2],
    /// Positive crops (each frame's and its mirror image).
    pub positives: usize,
    /// Negative images (the training frames, handles masked).
    pub negative_images: usize,
    /// Weak classifiers over all stages.
    pub stumps: usize,
    /// Per-stage hit and false-alarm rates.
    pub training: TrainReport,
    /// The sliding window the held-out frames were searched with.
    pub detect: DetectParams,
    /// The held-out score of the cascade alone (grey).
    pub held_out: HandleEval,
    /// The held-out score with the saturation check (colour).
    pub held_out_colour: HandleEval,
    /// The saturation template's threshold and the handles it was made from.
    pub saturation_min_intersection: f64,
    /// The keyslot's placement on the held-out frames, without and with the colour check.
    pub keyslot: KeyslotEval,
    /// … with the colour check.
    pub keyslot_colour: KeyslotEval,
}

/// The scales a handle is searched at: the template's 17 cm from 0.45 m to 1.1 m is 4 to
/// 10 times the window.
pub fn handle_detect_params() -> DetectParams {
    DetectParams {
        scales: [3.0, 12.0],
        ..DetectParams::default()
    }
}

/// What `doorsim train handle` makes: the cascade and the saturation template.
#[derive(Debug, Clone, PartialEq)]
pub struct HandleModels {
    /// The boosted cascade.
    pub cascade: Cascade,
    /// The handles' saturation template.
    pub saturation: SaturationTemplate,
}

/// Trains the handle cascade and makes the saturation template on `frames` (on the
/// current rayon pool) and scores them on `held_out`; `on_stage` hears each stage as it
/// is added.
pub fn train_and_score(
    scenario: &str,
    frames: &[LabelledFrame],
    held_out: &[LabelledFrame],
    params: &TrainParams,
    on_stage: impl Fn(&StageReport),
) -> Result<(HandleModels, HandleTrainingReport), HandleDataError> {
    let saturation = saturation_template(frames)
        .ok_or_else(|| HandleDataError::Scenario("no training handle has colour pixels".into()))?;
    let positives = positives(frames, HANDLE_WINDOW);
    let negatives = negatives(frames);
    let (cascade, training) = train(
        "lever handle with key plate (seed 002 §4.1)",
        HANDLE_WINDOW,
        &positives,
        &negatives,
        params,
        on_stage,
    )
    .map_err(|e| HandleDataError::Scenario(e.to_string()))?;
    let detect = handle_detect_params();
    let keyslot = evaluate_keyslot(&cascade, held_out, None);
    let keyslot_colour = evaluate_keyslot(&cascade, held_out, Some(&saturation));
    let held_out_colour = evaluate(&cascade, held_out, &detect, Some(&saturation));
    let held_out = evaluate(&cascade, held_out, &detect, None);
    let report = HandleTrainingReport {
        scenario: scenario.to_owned(),
        seed: params.seed,
        window_px: HANDLE_WINDOW,
        positives: positives.len(),
        negative_images: negatives.len(),
        stumps: cascade.stump_count(),
        training,
        detect,
        held_out,
        held_out_colour,
        saturation_min_intersection: saturation.min_intersection,
        keyslot,
        keyslot_colour,
    };
    Ok((
        HandleModels {
            cascade,
            saturation,
        },
        report,
    ))
}

//! `doorsim bench`: the speed targets, measured (never asserted in tests).

use doorsim_msgs::WheelSpeeds;
use doorsim_runner::run_trial;
use doorsim_scenario::presets::Presets;
use doorsim_scenario::{InputError, Pipeline, Scenario};
use doorsim_sim::{Lidar, Sim};
use rand::SeedableRng;
use serde::Serialize;
use std::time::Instant;

/// Repeats of every measurement: each figure is the median of this many samples.
pub const REPEATS: usize = 7;

/// A speed target.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Target {
    /// The figure must not exceed this.
    AtMost(f64),
    /// The figure must reach this.
    AtLeast(f64),
}

/// One figure over repeated samples: median, min, max, against its target.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Figure {
    /// What is measured, with its unit.
    pub what: String,
    /// Unit of the numbers.
    pub unit: &'static str,
    /// Median over the samples.
    pub median: f64,
    /// Smallest sample.
    pub min: f64,
    /// Largest sample.
    pub max: f64,
    /// The samples, in the order taken.
    pub samples: Vec<f64>,
    /// The target, if any.
    pub target: Option<Target>,
    /// Whether the median meets the target (true without one; false when not measured).
    pub met: bool,
}

impl Figure {
    fn of(
        what: impl Into<String>,
        unit: &'static str,
        samples: Vec<f64>,
        target: Option<Target>,
    ) -> Self {
        let mut sorted: Vec<f64> = samples.iter().copied().filter(|v| v.is_finite()).collect();
        sorted.sort_by(f64::total_cmp);
        let median = crate::stats::median_of_sorted(&sorted).unwrap_or(f64::NAN);
        let met = match target {
            _ if median.is_nan() => false,
            None => true,
            Some(Target::AtMost(t)) => median <= t,
            Some(Target::AtLeast(t)) => median >= t,
        };
        Self {
            what: what.into(),
            unit,
            median,
            min: sorted.first().copied().unwrap_or(f64::NAN),
            max: sorted.last().copied().unwrap_or(f64::NAN),
            samples,
            target,
            met,
        }
    }
}

/// Measured figures and their targets.
#[derive(Debug, Clone, Serialize)]
pub struct BenchReport {
    /// Scenario used.
    pub scenario: String,
    /// The figures, each over [`REPEATS`] samples.
    pub figures: Vec<Figure>,
    /// Samples of the LaserDoors mix the detector was timed on per repeat.
    pub detector_samples: usize,
    /// Triangles in the rendered room.
    pub render_triangles: usize,
    /// The adapter, or why there is none.
    pub render_adapter: String,
}

impl BenchReport {
    /// The figures that miss their targets.
    pub fn missed(&self) -> Vec<&Figure> {
        self.figures.iter().filter(|f| !f.met).collect()
    }
}

/// `f` timed `REPEATS` times: seconds per call of each repeat.
fn repeat(mut f: impl FnMut() -> f64) -> Vec<f64> {
    (0..REPEATS).map(|_| f()).collect()
}

/// Runs the benchmarks on `scenario` (a LiDAR-only one-door room), each figure the median
/// of [`REPEATS`] samples. Fails (bad input) when its start distribution leaves the robot
/// no room.
pub fn run(scenario: &Scenario, iterations: u32) -> Result<BenchReport, InputError> {
    let setup = scenario.sample(0)?;
    let build = || Sim::new(&setup.world, &scenario.robot, setup.start, scenario.dt_s);
    let sim = build().map_err(|e| InputError::field(&scenario.origin, "robot", e.to_string()))?;
    let mut lidar = Lidar::new(scenario.lidar.clone(), scenario.lidar_mount);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    let mut checksum = 0.0f64;
    let n = f64::from(iterations.max(1));
    let beams = scenario.lidar.beam_count();
    let lidar_us = repeat(|| {
        let started = Instant::now();
        for _ in 0..iterations {
            let scan = lidar.scan(&sim, &mut rng);
            checksum += f64::from(scan.ranges[scan.ranges.len() / 2]);
        }
        started.elapsed().as_secs_f64() * 1e6 / n
    });
    let physics_us = repeat(|| {
        // A fresh world each repeat, so every sample steps the same motion.
        let Ok(mut sim) = build() else {
            return f64::NAN;
        };
        sim.command_wheels(WheelSpeeds {
            left_mps: 0.2,
            right_mps: 0.25,
        });
        let started = Instant::now();
        for _ in 0..iterations {
            sim.step();
        }
        checksum += sim.robot_pose().x;
        started.elapsed().as_secs_f64() * 1e6 / n
    });
    let trials = 10u64;
    let mut trial_error = None;
    let realtime = repeat(|| {
        let started = Instant::now();
        let sim_time: Result<f64, _> = (0..trials)
            .map(|t| run_trial(scenario, Pipeline::Oracle, t).map(|r| r.time_s))
            .sum();
        match sim_time {
            Ok(t) => t / started.elapsed().as_secs_f64(),
            Err(e) => {
                trial_error.get_or_insert(e);
                f64::NAN
            }
        }
    });
    if let Some(e) = trial_error {
        return Err(e);
    }
    let detector = detector_bench();
    let (render, render_triangles, render_adapter) = match build() {
        // The camera looks from the start pose.
        Ok(fresh) => render_bench(&fresh, 200),
        Err(e) => (nans(), 0, e.to_string()),
    };
    let vdt = match build() {
        Ok(fresh) => vdt_bench(&fresh, &scenario.doors[scenario.task.door_index].entry, 40),
        Err(_) => nans(),
    };
    let playbot = [1, 2, 3].map(|phase| {
        build().ok().and_then(|fresh| {
            crate::playbot_bench::run(
                &fresh,
                &scenario.doors[scenario.task.door_index].entry,
                phase,
                REPEATS,
            )
        })
    });
    std::hint::black_box(checksum);
    let [render_moving, render_static, render_points, render_lens] = render;
    let [vdt_fps, lsd_fps, corners_fps] = vdt;
    let mut figures = vec![
        Figure::of(
            format!("LiDAR, {beams}-beam scan with noise"),
            "µs",
            lidar_us,
            Some(Target::AtMost(30.0)),
        ),
        Figure::of(
            "physics step, one-door room",
            "µs",
            physics_us,
            Some(Target::AtMost(10.0)),
        ),
        Figure::of(
            format!("whole LiDAR-only trial (oracle, {trials} trials), per core"),
            "× real time",
            realtime,
            Some(Target::AtLeast(500.0)),
        ),
    ];
    figures.extend(detector.figures);
    figures.extend([
        Figure::of(
            "camera 640×480 grey + depth read back, a leaf moving",
            "frames/s",
            render_moving,
            Some(Target::AtLeast(400.0)),
        ),
        Figure::of(
            "the same, no leaf moving",
            "frames/s",
            render_static,
            Some(Target::AtLeast(400.0)),
        ),
        Figure::of(
            "the same with three point lights",
            "frames/s",
            render_points,
            None,
        ),
        Figure::of(
            "the same, no lights, through seed 001's lens (k1 = −0.07) with Kinect-v1 noise: a VDT trial's camera path",
            "frames/s",
            render_lens,
            None,
        ),
        Figure::of(
            "seed 001 VDT on a 640×480 grey frame, one core, rendering excluded",
            "frames/s",
            vdt_fps,
            Some(Target::AtLeast(50.0)),
        ),
        Figure::of(
            "its line-segment extraction alone (LSD and the band-summed upright edges)",
            "frames/s",
            lsd_fps,
            None,
        ),
        Figure::of(
            "seed 002 corners (Good Features to Track, block 3, 500 corners) on the same frames",
            "frames/s",
            corners_fps,
            None,
        ),
    ]);
    let [phase_one, phase_two, phase_three] = playbot;
    figures.extend(playbot_figures(phase_one));
    figures.extend(later_phase_figures(2, phase_two));
    figures.extend(later_phase_figures(3, phase_three));
    figures.push(Figure::of(
        "seed 003 RGB-D recogniser on a 640×480 Kinect-v1 depth frame, one core, rendering excluded",
        "frames/s",
        rgbd_bench(8),
        Some(Target::AtLeast(30.0)),
    ));
    Ok(BenchReport {
        scenario: scenario.name.clone(),
        figures,
        detector_samples: detector.samples,
        render_triangles,
        render_adapter,
    })
}

/// Seed 002's phase-I figures: the search time, its corners and hypotheses, and how far
/// its door centre is from the truth (NaN, so not met, without a renderer).
fn playbot_figures(bench: Option<crate::playbot_bench::PlaybotBench>) -> Vec<Figure> {
    let nan = || vec![f64::NAN];
    let (time, corners, top, error) = match bench {
        Some(b) => (
            b.search_s,
            vec![b.stats.corners as f64],
            vec![b.stats.hypotheses_per_scale.first().copied().unwrap_or(0) as f64],
            vec![b.error_m * 100.0],
        ),
        None => (nan(), nan(), nan(), nan()),
    };
    vec![
        Figure::of(
            "seed 002 phase-I door localisation: five 640×480 views' corners and Canny lines, the 5-scale search (2 cores; paper ≈ 20 s on 4)",
            "s",
            time,
            Some(Target::AtMost(0.5)),
        ),
        Figure::of(
            "its corners over the five views (paper ≈ 8,000 ± 1,000)",
            "corners",
            corners,
            None,
        ),
        Figure::of(
            "its hypotheses at the coarsest scale, |H^4|",
            "hypotheses",
            top,
            None,
        ),
        Figure::of(
            "its door centre's distance from the truth (3 m out, 0.5 m aside)",
            "cm",
            error,
            Some(Target::AtMost(5.0)),
        ),
    ]
}

/// Seed 002's later-phase figures: the search time of phase `phase` (2 or 3) and its
/// corners (NaN, so not met, without a renderer).
fn later_phase_figures(
    phase: u32,
    bench: Option<crate::playbot_bench::PlaybotBench>,
) -> Vec<Figure> {
    let (time, corners, error) = match bench {
        Some(b) => (
            b.search_s,
            vec![b.stats.corners as f64],
            vec![b.error_m * 100.0],
        ),
        None => (vec![f64::NAN], vec![f64::NAN], vec![f64::NAN]),
    };
    let (name, out) = if phase == 2 {
        ("II", "2.5 m")
    } else {
        ("III", "2 m")
    };
    vec![
        Figure::of(
            format!(
                "seed 002 phase-{name} door localisation: three views from {out}, the search about a door 10 cm and 5° off (2 cores; paper ≈ 5 s on 4)"
            ),
            "s",
            time,
            Some(Target::AtMost(5.0)),
        ),
        Figure::of(
            "its corners over the three views (paper ≈ 4,000)",
            "corners",
            corners,
            None,
        ),
        Figure::of(
            format!("its door centre's distance from the truth ({out} out)"),
            "cm",
            error,
            Some(Target::AtMost(5.0)),
        ),
    ]
}

/// Captures `frames` Kinect-like frames of the bench room with
/// [`doorsim_render::furnish_office`]'s furniture from a slowly panning head, through the
/// trial's own camera path ([`doorsim_camera::capture`]: render, lens, noise, exposure;
/// here an ideal lens, no noise, a fixed gain), as the runner does: with the leaves and handles rebuilt from the sim and uploaded every frame
/// (a leaf moving); with nothing uploaded (no leaf moving); and the latter with three
/// point lights (a lamp per room and a window's); and with nothing uploaded, no lights,
/// through a distorting lens with the Kinect-v1 noise model, as a VDT trial's camera.
/// Returns those four frame rates, the triangles and the adapter.
fn render_bench(sim: &Sim, frames: u32) -> ([Vec<f64>; 4], usize, String) {
    use doorsim_camera::{CameraState, Exposure, capture};
    use doorsim_render::{
        Backend, Calibration, CameraNoise, Intrinsics, PanTilt, PanTiltSpec, PointLight,
        RadialDistortion, Renderer,
    };
    let mut renderer = match Renderer::new(Backend::Auto) {
        Ok(r) => r,
        Err(e) => return (nans(), 0, e.to_string()),
    };
    let mut scene = doorsim_camera::SceneConfig::default();
    let world_from_base = doorsim_camera::world_from_base(sim.robot_pose());
    let fixed = |scene: &doorsim_camera::SceneConfig| {
        let mut mesh = doorsim_camera::static_scene_mesh(sim, scene);
        doorsim_render::furnish_office(&mut mesh, &scene.materials);
        mesh
    };
    let triangles =
        fixed(&scene).triangles() + doorsim_camera::moving_scene_mesh(sim, &scene).triangles();
    let mut fps: [Vec<f64>; 4] = Default::default();
    let ideal = Calibration::perturbed(
        Intrinsics::KINECT_V1,
        0.0,
        [0.0; 2],
        RadialDistortion::default(),
    );
    let lens = Calibration {
        distortion: RadialDistortion { k1: -0.07, k2: 0.0 },
        ..ideal
    };
    let mut state = CameraState::new(Exposure::Fixed(1.0));
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
    for (case, fps) in fps.iter_mut().enumerate() {
        let leaf_moving = case == 0;
        scene.lighting.points = if case == 2 {
            [[-1.5, -1.5, 2.3], [1.0, 1.5, 2.3], [2.0, -0.8, 1.5]]
                .map(|position_m| PointLight {
                    position_m,
                    intensity: 1.0,
                })
                .to_vec()
        } else {
            Vec::new()
        };
        let (calibration, noise) = if case == 3 {
            (&lens, &CameraNoise::KINECT_V1)
        } else {
            (&ideal, &CameraNoise::NONE)
        };
        let uploaded = renderer.set_mesh(&fixed(&scene)).and_then(|()| {
            renderer.set_moving_mesh(&doorsim_camera::moving_scene_mesh(sim, &scene))
        });
        if let Err(e) = uploaded {
            return (nans(), 0, e.to_string());
        }
        let mut head = PanTilt::new(PanTiltSpec::playbot_like());
        // The first frames compile the shaders (llvmpipe JIT): untimed.
        let warm_up = 10;
        for repeat in 0..=REPEATS {
            let count = if repeat == 0 { warm_up } else { frames };
            let started = Instant::now();
            for f in 0..count {
                if leaf_moving
                    && let Err(e) =
                        renderer.set_moving_mesh(&doorsim_camera::moving_scene_mesh(sim, &scene))
                {
                    return (nans(), 0, e.to_string());
                }
                head.command(0.3 * (f64::from(f) * 0.05).sin(), 0.1);
                head.step(0.02);
                let frame = capture(
                    &mut renderer,
                    world_from_base * head.base_from_optical(),
                    calibration,
                    &scene.lighting,
                    noise,
                    &mut state,
                    &mut rng,
                );
                match frame {
                    Ok(frame) => {
                        std::hint::black_box(frame);
                    }
                    Err(e) => return (nans(), triangles, e.to_string()),
                }
            }
            if repeat > 0 {
                fps.push(f64::from(frames) / started.elapsed().as_secs_f64());
            }
        }
    }
    (fps, triangles, renderer.adapter_name().to_string())
}

/// Renders `frames` grey frames of seed 001's 6 mm camera walking towards the door of
/// the bench room (untimed), then times the VDT estimator (segments, prediction,
/// indexing, verification, fusion), LSD alone and Good Features to Track on them, on
/// the calling thread. Returns the three frame rates.
fn vdt_bench(sim: &Sim, door: &doorsim_msgs::DoorEntry, frames: u32) -> [Vec<f64>; 3] {
    use doorsim_camera::{CameraState, Exposure, capture};
    use doorsim_msgs::Pose2;
    use doorsim_msgs::image::GreyImage;
    use doorsim_render::{
        Backend, Calibration, CameraNoise, Intrinsics, PanTilt, PanTiltSpec, RadialDistortion,
        Renderer,
    };
    let Ok(mut renderer) = Renderer::new(Backend::Auto) else {
        return nans();
    };
    let scene = doorsim_camera::SceneConfig::default();
    let uploaded = renderer
        .set_mesh(&doorsim_camera::static_scene_mesh(sim, &scene))
        .and_then(|()| renderer.set_moving_mesh(&doorsim_camera::moving_scene_mesh(sim, &scene)));
    if uploaded.is_err() {
        return nans();
    }
    let k = Intrinsics::LENS_6MM;
    let calibration = Calibration::perturbed(k, 0.0, [0.0; 2], RadialDistortion::default());
    let mut state = CameraState::new(Exposure::Fixed(1.0));
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
    let head = PanTilt::new(PanTiltSpec::playbot_like());
    let start = sim.robot_pose();
    let mut taken = Vec::new();
    for f in 0..frames {
        // Walk 1 cm per frame along the start heading.
        let along = 0.01 * f64::from(f);
        let map_from_base = Pose2::new(
            start.x + along * start.theta.cos(),
            start.y + along * start.theta.sin(),
            start.theta,
        );
        let world_from_base = doorsim_camera::world_from_base(map_from_base);
        let Ok(frame) = capture(
            &mut renderer,
            world_from_base * head.base_from_optical(),
            &calibration,
            &scene.lighting,
            &CameraNoise::KINECT_V1,
            &mut state,
            &mut rng,
        ) else {
            return nans();
        };
        let grey = GreyImage {
            stamp_s: f64::from(f) * 0.2,
            intrinsics: k,
            grey: frame.grey.clone(),
        };
        taken.push((map_from_base, grey));
    }
    let base_from_optical = doorsim_camera::pose3(head.base_from_optical());
    // One core: LSD's row loops run on rayon, so time them in a one-thread pool.
    let Ok(pool) = rayon::ThreadPoolBuilder::new().num_threads(1).build() else {
        return nans();
    };
    pool.install(|| time_vdt(&taken, door, k, base_from_optical))
}

/// [`REPEATS`] passes of the VDT estimator, of LSD alone and of Good Features to Track
/// over `taken` frames, frames/s.
fn time_vdt(
    taken: &[(doorsim_msgs::Pose2, doorsim_msgs::image::GreyImage)],
    door: &doorsim_msgs::DoorEntry,
    k: doorsim_msgs::image::Intrinsics,
    base_from_optical: doorsim_msgs::Pose3,
) -> [Vec<f64>; 3] {
    use doorsim_msgs::{CameraFrame, Pose2};
    use doorsim_perception::{DoorEstimator, EstimatorInput, VdtConfig, VdtEstimator};
    let mut vdt = Vec::new();
    let mut lsd = Vec::new();
    let mut corners = Vec::new();
    for _ in 0..REPEATS {
        let mut estimator = VdtEstimator::new(VdtConfig::default());
        let started = Instant::now();
        for (map_from_base, grey) in taken {
            let frame = CameraFrame {
                stamp_s: grey.stamp_s,
                intrinsics: k,
                base_from_optical,
                grey: Some(grey.clone()),
                depth: None,
                right: None,
                colour: None,
            };
            let input = EstimatorInput {
                stamp_s: grey.stamp_s,
                door,
                believed_map_from_base: *map_from_base,
                odom_from_base: *map_from_base,
                map_from_odom: Pose2::IDENTITY,
                scan: None,
                base_from_laser: Pose2::IDENTITY,
                camera: Some(&frame),
                truth: None,
            };
            std::hint::black_box(estimator.estimate(&input).ok());
        }
        vdt.push(taken.len() as f64 / started.elapsed().as_secs_f64());
        let started = Instant::now();
        for (_, grey) in taken {
            std::hint::black_box(doorsim_perception::vdt::segments::extract(grey));
        }
        lsd.push(taken.len() as f64 / started.elapsed().as_secs_f64());
        let started = Instant::now();
        for (_, grey) in taken {
            let view = doorsim_perception::GreyView {
                width: k.width as usize,
                height: k.height as usize,
                grey: &grey.grey,
            };
            let cfg = doorsim_perception::CornerConfig::default();
            std::hint::black_box(doorsim_perception::good_features_to_track(view, &cfg));
        }
        corners.push(taken.len() as f64 / started.elapsed().as_secs_f64());
    }
    [vdt, lsd, corners]
}

/// The seed 003 recogniser's rate over `per_class` rendered frames of each class at 0°
/// (NaN without a renderer), one sample per repeat.
fn rgbd_bench(per_class: usize) -> Vec<f64> {
    use crate::rgbd::{Landmark, RgbdConfig, render_frame, sensor_mount};
    use doorsim_perception::rgbd::recognise_depth;
    let Ok(mut renderer) = doorsim_render::Renderer::new(doorsim_render::Backend::Auto) else {
        return vec![f64::NAN];
    };
    let mut frame = doorsim_render::Frame::default();
    let mut depths = Vec::new();
    for class in Landmark::ALL {
        for i in 0..per_class {
            match render_frame(3, (class, 0, i), &mut renderer, &mut frame) {
                Ok(r) => depths.push(r.depth),
                Err(_) => return vec![f64::NAN],
            }
        }
    }
    let (config, mount) = (RgbdConfig::default(), sensor_mount());
    repeat(|| {
        let started = Instant::now();
        for d in &depths {
            std::hint::black_box(recognise_depth(d, &mount, &config));
        }
        depths.len() as f64 / started.elapsed().as_secs_f64()
    })
}

/// `N` figures of one NaN sample each: not measured (no renderer, no scene).
fn nans<const N: usize>() -> [Vec<f64>; N] {
    std::array::from_fn(|_| vec![f64::NAN])
}

/// The detector's figures and how many samples each repeat timed.
struct DetectorBench {
    figures: Vec<Figure>,
    samples: usize,
}

/// Times the seed 000 detectors on the whole mix `doorsim eval laser` evaluates (the
/// built-in LaserDoors-like suite: every resolution, door class, side, position and state,
/// each sample with its evaluation RNG), [`REPEATS`] times: per repeat the mean, the 99th
/// percentile and the largest per-scan time. The 1D-CNN (the committed model) is timed
/// on the first [`CNN_BENCH_SAMPLES`] samples of the mix.
fn detector_bench() -> DetectorBench {
    use crate::laser_eval::{EvalSuite, generate};
    use doorsim_perception::laser::HeuristicDoorDetector;
    let none = || DetectorBench {
        figures: Vec::new(),
        samples: 0,
    };
    let Ok(suite) = EvalSuite::builtin() else {
        return none();
    };
    let samples: Vec<_> = (0..suite.settings.samples)
        .filter_map(|i| generate(&suite, i).ok())
        .collect();
    if samples.is_empty() {
        return none();
    }
    let seed = suite.settings.seed;
    let mut heuristic = HeuristicDoorDetector::new(suite.detector.clone());
    let [mean, p99, max] = time_detector(&samples, seed, &mut heuristic);
    let n = samples.len();
    let mut figures = vec![
        Figure::of(
            format!("seed 000 laser door detector, mean over the {n}-sample eval mix"),
            "µs",
            mean,
            Some(Target::AtMost(100.0)),
        ),
        Figure::of(
            "the same, 99th percentile scan",
            "µs",
            p99,
            Some(Target::AtMost(1000.0)),
        ),
        Figure::of("the same, slowest scan", "µs", max, None),
    ];
    let mut cnn = doorsim_learned::CnnDoorDetector::committed();
    let m = CNN_BENCH_SAMPLES.min(n);
    let [mean, _, max] = time_detector(&samples[..m], seed, &mut cnn);
    figures.push(Figure::of(
        format!("seed 000 §5.3 1D-CNN detector (features + network), mean over {m} samples"),
        "µs",
        mean,
        Some(Target::AtMost(200.0)),
    ));
    figures.push(Figure::of("the same, slowest scan", "µs", max, None));
    let mut pointnet = doorsim_learned::PointNetDoorDetector::committed();
    let [mean, _, max] = time_detector(&samples[..m], seed, &mut pointnet);
    figures.push(Figure::of(
        format!("seed 000 §5.2 DoorPointNet detector (points + network), mean over {m} samples"),
        "µs",
        mean,
        Some(Target::AtMost(200.0)),
    ));
    figures.push(Figure::of("the same, slowest scan", "µs", max, None));
    DetectorBench {
        figures,
        samples: n,
    }
}

/// Samples of the eval mix each learned detector is timed on per repeat.
const CNN_BENCH_SAMPLES: usize = 1000;

/// Per repeat: mean, 99th percentile and largest time of `detector` per scan, µs.
fn time_detector(
    samples: &[crate::laser_eval::LaserSample],
    seed: u64,
    detector: &mut impl doorsim_perception::laser::DoorKeypointDetector,
) -> [Vec<f64>; 3] {
    let (mut mean, mut p99, mut max) = (Vec::new(), Vec::new(), Vec::new());
    for _ in 0..REPEATS {
        let mut times: Vec<f64> = samples
            .iter()
            .map(|s| {
                let mut rng = crate::laser_eval::detector_rng(seed, s.index);
                let started = Instant::now();
                let found = detector.detect_door(&s.scan, &s.prior, s.map_from_laser, &mut rng);
                let us = started.elapsed().as_secs_f64() * 1e6;
                std::hint::black_box(found.is_ok());
                us
            })
            .collect();
        mean.push(times.iter().sum::<f64>() / times.len() as f64);
        times.sort_by(f64::total_cmp);
        p99.push(times[(times.len() * 99 / 100).min(times.len() - 1)]);
        max.push(times[times.len() - 1]);
    }
    [mean, p99, max]
}

/// The default bench scenario: the smoke suite's wide open door.
pub fn default_scenario(presets: &Presets) -> Result<Scenario, doorsim_scenario::InputError> {
    doorsim_scenario::suite::load_inputs(&["smoke".to_string()], presets)?
        .into_iter()
        .find(|s| s.name == "wide_door_open")
        .ok_or_else(|| {
            doorsim_scenario::InputError::new("builtin:smoke", "wide_door_open is missing")
        })
}

/// Human-readable lines: each figure's median [min–max] over the repeats and its target,
/// a missed target flagged.
pub fn describe(r: &BenchReport) -> String {
    let mut out = format!(
        "bench on '{}' (one core; median [min–max] of {REPEATS} samples each)\n",
        r.scenario
    );
    for f in &r.figures {
        let target = match f.target {
            Some(Target::AtMost(t)) => format!("target ≤ {t}"),
            Some(Target::AtLeast(t)) => format!("target ≥ {t}"),
            None => String::new(),
        };
        let flag = if f.met { "" } else { "  MISSED" };
        out.push_str(&format!(
            "  {:<68} {:>9.1} [{:.1}–{:.1}] {:<12} {target}{flag}\n",
            f.what, f.median, f.min, f.max, f.unit
        ));
    }
    out.push_str(&format!(
        "  camera: {} triangles on {}\n",
        r.render_triangles, r.render_adapter
    ));
    let missed = r.missed();
    if !missed.is_empty() {
        out.push_str(&format!(
            "{} of {} targets missed\n",
            missed.len(),
            r.figures.iter().filter(|f| f.target.is_some()).count()
        ));
    }
    out
}

//! `doorsim bench`: the speed targets, measured (never asserted in tests).

use doorsim_msgs::WheelSpeeds;
use doorsim_runner::run_trial;
use doorsim_scenario::presets::Presets;
use doorsim_scenario::{InputError, Pipeline, Scenario};
use doorsim_sim::{Lidar, Sim};
use rand::SeedableRng;
use serde::Serialize;
use std::time::Instant;

/// Measured figures and their targets.
#[derive(Debug, Clone, Serialize)]
pub struct BenchReport {
    /// Scenario used.
    pub scenario: String,
    /// Beams per scan.
    pub beams: usize,
    /// Mean LiDAR cost per scan, microseconds (target ≤ 30).
    pub lidar_us_per_scan: f64,
    /// Rays per second.
    pub lidar_rays_per_s: f64,
    /// Mean physics step cost, microseconds (target ≤ 10).
    pub physics_us_per_step: f64,
    /// Whole-trial real-time factor on one core (target ≥ 500, aim 1000).
    pub trial_realtime_factor: f64,
    /// Trials timed.
    pub trials_timed: u64,
    /// Mean heuristic laser door detector cost per 541-beam scan, microseconds, over the
    /// LaserDoors-like samples (target ≤ 100).
    pub detector_us_per_scan: f64,
    /// Samples the detector was timed on.
    pub detector_samples: usize,
    /// Camera frames per second, 640×480 grey + metric depth, both targets read back,
    /// office light, leaves and handles rebuilt and uploaded every frame; NaN when no
    /// graphics adapter exists.
    pub render_fps: f64,
    /// The same with no leaf moving (nothing uploaded).
    pub render_fps_static: f64,
    /// The static scene with three point lights.
    pub render_fps_point_lights: f64,
    /// Triangles in the rendered room.
    pub render_triangles: usize,
    /// The adapter, or why there is none.
    pub render_adapter: String,
}

/// Runs the benchmarks on `scenario` (a LiDAR-only one-door room). Fails (bad input) when
/// its start distribution leaves the robot no room.
pub fn run(scenario: &Scenario, iterations: u32) -> Result<BenchReport, InputError> {
    let setup = scenario.sample(0)?;
    let build = || Sim::new(&setup.world, &scenario.robot, setup.start, scenario.dt_s);
    let mut sim =
        build().map_err(|e| InputError::field(&scenario.origin, "robot", e.to_string()))?;
    let mut lidar = Lidar::new(scenario.lidar.clone(), scenario.lidar_mount);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    let mut checksum = 0.0f64;
    let started = Instant::now();
    for _ in 0..iterations {
        let scan = lidar.scan(&sim, &mut rng);
        checksum += f64::from(scan.ranges[scan.ranges.len() / 2]);
    }
    let lidar_s = started.elapsed().as_secs_f64() / f64::from(iterations);
    let beams = scenario.lidar.beam_count();

    sim.command_wheels(WheelSpeeds {
        left_mps: 0.2,
        right_mps: 0.25,
    });
    let started = Instant::now();
    for _ in 0..iterations {
        sim.step();
    }
    let physics_s = started.elapsed().as_secs_f64() / f64::from(iterations);
    checksum += sim.robot_pose().x;

    let trials = 20u64;
    let started = Instant::now();
    let sim_time: f64 = (0..trials)
        .map(|t| run_trial(scenario, Pipeline::Oracle, t).map(|r| r.time_s))
        .sum::<Result<f64, _>>()?;
    let wall = started.elapsed().as_secs_f64();
    let (detector_us_per_scan, detector_samples) = detector_bench(iterations);
    // The camera looks from the start pose (the physics bench has driven the robot off).
    let (
        [render_fps, render_fps_static, render_fps_point_lights],
        render_triangles,
        render_adapter,
    ) = match build() {
        Ok(fresh) => render_bench(&fresh, 400),
        Err(e) => ([f64::NAN; 3], 0, e.to_string()),
    };
    std::hint::black_box(checksum);
    Ok(BenchReport {
        scenario: scenario.name.clone(),
        beams,
        lidar_us_per_scan: lidar_s * 1e6,
        lidar_rays_per_s: beams as f64 / lidar_s,
        physics_us_per_step: physics_s * 1e6,
        trial_realtime_factor: sim_time / wall,
        trials_timed: trials,
        detector_us_per_scan,
        detector_samples,
        render_fps,
        render_fps_static,
        render_fps_point_lights,
        render_triangles,
        render_adapter,
    })
}

/// Captures `frames` Kinect-like frames of the bench room with
/// [`doorsim_render::furnish_office`]'s furniture from a slowly panning head, through the
/// trial's own camera path ([`doorsim_camera::capture`]: render, lens, noise, exposure;
/// here an ideal lens, no noise, a fixed gain), as the runner does: with the leaves and handles rebuilt from the sim and uploaded every frame
/// (a leaf moving); with nothing uploaded (no leaf moving); and the latter with three
/// point lights (a lamp per room and a window's). Returns those three frame rates, the
/// triangles and the adapter.
fn render_bench(sim: &Sim, frames: u32) -> ([f64; 3], usize, String) {
    use doorsim_camera::{CameraState, Exposure, capture};
    use doorsim_render::{
        Backend, Calibration, CameraNoise, Intrinsics, PanTilt, PanTiltSpec, PointLight,
        RadialDistortion, Renderer,
    };
    let mut renderer = match Renderer::new(Backend::Auto) {
        Ok(r) => r,
        Err(e) => return ([f64::NAN; 3], 0, e.to_string()),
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
    let mut fps = [f64::NAN; 3];
    let calibration = Calibration::perturbed(
        Intrinsics::KINECT_V1,
        0.0,
        [0.0; 2],
        RadialDistortion::default(),
    );
    let mut state = CameraState::new(Exposure::Fixed(1.0));
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
    for (case, fps) in fps.iter_mut().enumerate() {
        let leaf_moving = case == 0;
        if case == 2 {
            scene.lighting.points = [[-1.5, -1.5, 2.3], [1.0, 1.5, 2.3], [2.0, -0.8, 1.5]]
                .map(|position_m| PointLight {
                    position_m,
                    intensity: 1.0,
                })
                .to_vec();
        }
        renderer.set_mesh(&fixed(&scene));
        renderer.set_moving_mesh(&doorsim_camera::moving_scene_mesh(sim, &scene));
        let mut head = PanTilt::new(PanTiltSpec::playbot_like());
        // The first frames compile the shaders (llvmpipe JIT): untimed.
        let warm_up = 10;
        let mut started = Instant::now();
        for f in 0..frames + warm_up {
            if f == warm_up {
                started = Instant::now();
            }
            if leaf_moving {
                renderer.set_moving_mesh(&doorsim_camera::moving_scene_mesh(sim, &scene));
            }
            head.command(0.3 * (f64::from(f) * 0.05).sin(), 0.1);
            head.step(0.02);
            let frame = capture(
                &mut renderer,
                world_from_base * head.base_from_optical(),
                &calibration,
                &scene.lighting,
                &CameraNoise::NONE,
                &mut state,
                &mut rng,
            );
            match frame {
                Ok(frame) => {
                    std::hint::black_box(frame);
                }
                Err(e) => return ([f64::NAN; 3], triangles, e.to_string()),
            }
        }
        *fps = f64::from(frames) / started.elapsed().as_secs_f64();
    }
    (fps, triangles, renderer.adapter_name().to_string())
}

/// Times the seed 000 detector on 96 LaserDoors-like samples at 0.5° (541 beams): every
/// door class, side, position and state. Returns (µs per scan, samples).
fn detector_bench(iterations: u32) -> (f64, usize) {
    use crate::laser_eval::{EvalSuite, detector_rng, generate};
    use doorsim_perception::laser::HeuristicDoorDetector;
    let Ok(mut suite) = EvalSuite::builtin() else {
        return (f64::NAN, 0);
    };
    suite.settings.resolutions_deg = vec![0.5];
    let samples: Vec<_> = (0..96).filter_map(|i| generate(&suite, i).ok()).collect();
    if samples.is_empty() {
        return (f64::NAN, 0);
    }
    let mut detector = HeuristicDoorDetector::new(suite.detector.clone());
    let mut rng = detector_rng(0, 0);
    let mut found = 0usize;
    let started = Instant::now();
    for k in 0..iterations as usize {
        let s = &samples[k % samples.len()];
        found += usize::from(
            detector
                .detect(&s.scan, &s.prior, s.map_from_laser, &mut rng)
                .is_ok(),
        );
    }
    std::hint::black_box(found);
    (
        started.elapsed().as_secs_f64() * 1e6 / f64::from(iterations.max(1)),
        samples.len(),
    )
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

/// Human-readable lines.
pub fn describe(r: &BenchReport) -> String {
    format!(
        "bench on '{}' (one core)\n  lidar   {:>9.2} µs per {}-beam scan  ({:.1} M rays/s; target ≤ 30 µs)\n  physics {:>9.2} µs per step                ( target ≤ 10 µs)\n  trial   {:>9.0} × real time over {} trials   (target ≥ 500×, aim 1000×)\n  laser door detector {:>6.1} µs per 541-beam scan over {} LaserDoors-like samples (target ≤ 100 µs)\n  camera  {:>9.0} frames/s, 640×480 grey + depth read back, {} triangles, leaves and handles rebuilt and uploaded each frame (a leaf moving), on {} (target ≥ 400)\n          {:>9.0} frames/s with no leaf moving (nothing uploaded)\n          {:>9.0} frames/s with no leaf moving and three point lights\n",
        r.scenario,
        r.lidar_us_per_scan,
        r.beams,
        r.lidar_rays_per_s / 1e6,
        r.physics_us_per_step,
        r.trial_realtime_factor,
        r.trials_timed,
        r.detector_us_per_scan,
        r.detector_samples,
        r.render_fps,
        r.render_triangles,
        r.render_adapter,
        r.render_fps_static,
        r.render_fps_point_lights
    )
}

//! The camera path on the CPU adapter: render, lens, noise.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use doorsim_camera::{CameraState, Exposure, capture};
use doorsim_msgs::Point2;
use doorsim_render::{
    Backend, Calibration, CameraNoise, Fixtures, Heights, INVALID_DEPTH_M, Intrinsics, Lighting,
    Materials, RadialDistortion, Renderer, ShapeKind, build_mesh, camera_from_optical,
};
use glam::{DAffine3, DVec3};
use rand::SeedableRng;

/// Depth pixels the Kinect noise model drops in a frame of a bare 6 × 6 m room (floor,
/// walls and ceiling, seen level from 1.2 m up) through a lens with `k1`.
fn floor_dropouts(k1: f64) -> usize {
    let mut renderer = Renderer::new(Backend::Auto)
        .expect("a graphics adapter (EGL + Mesa llvmpipe on CPU-only machines)");
    let wall = |a: (f64, f64), b: (f64, f64)| {
        let (dx, dy) = (b.0 - a.0, b.1 - a.1);
        let n = (dx.hypot(dy)).max(1e-9);
        let (ox, oy) = (-dy / n * 0.05, dx / n * 0.05);
        vec![
            Point2::new(a.0 - ox, a.1 - oy),
            Point2::new(b.0 - ox, b.1 - oy),
            Point2::new(b.0 + ox, b.1 + oy),
            Point2::new(a.0 + ox, a.1 + oy),
        ]
    };
    let corners = [(-3.0, -3.0), (3.0, -3.0), (3.0, 3.0), (-3.0, 3.0)];
    let shapes: Vec<_> = (0..4)
        .map(|i| (ShapeKind::Wall, wall(corners[i], corners[(i + 1) % 4])))
        .collect();
    let mesh = build_mesh(
        &shapes,
        &[],
        &Fixtures::default(),
        &Materials::default(),
        &Heights::default(),
    );
    renderer.set_mesh(&mesh).unwrap();
    let world_from_optical = DAffine3::from_translation(DVec3::new(-1.0, 0.0, 1.2))
        * DAffine3::from_rotation_y(0.0)
        * camera_from_optical();
    let calibration = Calibration::perturbed(
        Intrinsics::KINECT_V1,
        0.0,
        [0.0; 2],
        RadialDistortion { k1, k2: 0.0 },
    );
    let mut shoot = |noise: &CameraNoise| {
        let mut state = CameraState::new(Exposure::Fixed(1.0));
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        capture(
            &mut renderer,
            world_from_optical,
            &calibration,
            &Lighting::default(),
            noise,
            &mut state,
            &mut rng,
        )
        .unwrap()
        .clone()
    };
    let clean = shoot(&CameraNoise::NONE);
    let noisy = shoot(&CameraNoise::KINECT_V1);
    // Pixels the noise model dropped (the lens's own border, invalid in both, aside).
    (0..noisy.depth_m.len())
        .filter(|&i| noisy.depth_m[i] == INVALID_DEPTH_M && clean.depth_m[i] != INVALID_DEPTH_M)
        .count()
}

#[test]
fn regression_a_distorted_noisy_depth_image_had_dropout_arcs_across_floor_and_ceiling() {
    let pinhole = floor_dropouts(0.0);
    let barrel = floor_dropouts(-0.12);
    let pincushion = floor_dropouts(0.08);
    // The lens moves pixels but adds no dropouts of its own to a plain room (before the
    // fix: 6265 through the barrel lens, 214 through the pincushion, 0 through a pinhole).
    for (name, n) in [("barrel", barrel), ("pincushion", pincushion)] {
        assert!(
            n <= pinhole,
            "{name}: the noise model dropped {n} pixels, {pinhole} through a pinhole"
        );
    }
}

//! Frames per second of the renderer on a furnished office with a door (640×480 grey +
//! depth read back): `cargo run --release -p doorsim-render --example fps`.
//! `FPS_SCALE=0.5` scales the resolution; `WGPU_BACKEND=gl|vulkan` picks the backend.
#![allow(clippy::unwrap_used, missing_docs)]
use doorsim_msgs::Point2;
use doorsim_render::*;
use glam::{DAffine3, DVec3};
fn main() {
    let mut r = Renderer::new(Backend::Auto).unwrap();
    let rect = |x0: f64, x1: f64, y0: f64, y1: f64| {
        vec![
            Point2::new(x0, y0),
            Point2::new(x1, y0),
            Point2::new(x1, y1),
            Point2::new(x0, y1),
        ]
    };
    let shapes = vec![
        (ShapeKind::Wall, rect(3.0, 3.1, -3.0, -0.5)),
        (ShapeKind::Wall, rect(3.0, 3.1, 0.5, 3.0)),
        (ShapeKind::Wall, rect(-3.0, 3.0, 3.0, 3.1)),
        (ShapeKind::Wall, rect(-3.0, 3.0, -3.1, -3.0)),
        (ShapeKind::Wall, rect(-3.1, -3.0, -3.0, 3.0)),
        (ShapeKind::Leaf, rect(3.0, 3.9, 0.5, 0.55)),
    ];
    let materials = Materials::default();
    let mut mesh = build_mesh(
        &shapes,
        &[],
        &Fixtures::default(),
        &materials,
        &Heights::default(),
    );
    if std::env::var("FPS_BARE").is_err() {
        furnish_office(&mut mesh, &materials);
    }
    println!("{} triangles", mesh.triangles());
    let scale: f64 = std::env::var("FPS_SCALE")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1.0);
    let mut k = Intrinsics::KINECT_V1;
    k.width = (640.0 * scale) as u32;
    k.height = (480.0 * scale) as u32;
    (k.fx, k.fy, k.cx, k.cy) = (k.fx * scale, k.fy * scale, k.cx * scale, k.cy * scale);
    let n = 300;
    let mut frame = Frame::default();
    for upload in [false, true] {
        r.set_mesh(&mesh).unwrap();
        let t = std::time::Instant::now();
        for i in 0..n {
            if upload {
                r.set_mesh(&mesh).unwrap();
            }
            let yaw = 0.6 * (f64::from(i) * 0.05).sin();
            let pose = DAffine3::from_translation(DVec3::new(-1.0, 0.0, 1.2))
                * DAffine3::from_rotation_z(yaw)
                * camera_from_optical();
            r.render_into(pose, &k, &Lighting::default(), 1.0, &mut frame)
                .unwrap();
            std::hint::black_box(&frame);
        }
        println!(
            "upload {upload}: {:.0} fps on {}",
            f64::from(n) / t.elapsed().as_secs_f64(),
            r.adapter_name()
        );
    }
}

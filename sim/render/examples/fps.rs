//! Frames per second of the renderer on a room of boxes: `cargo run --release -p doorsim-render --example fps`.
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
    let mut shapes = vec![
        (ShapeKind::Wall, rect(3.0, 3.1, -3.0, -0.5)),
        (ShapeKind::Wall, rect(3.0, 3.1, 0.5, 3.0)),
        (ShapeKind::Wall, rect(-3.0, 3.0, 3.0, 3.1)),
        (ShapeKind::Wall, rect(-3.0, 3.0, -3.1, -3.0)),
        (ShapeKind::Leaf, rect(3.0, 3.9, 0.5, 0.55)),
    ];
    for k in 0..40 {
        let x = -2.5 + 0.12 * f64::from(k);
        shapes.push((ShapeKind::Obstacle, rect(x, x + 0.1, 2.0, 2.3)));
    }
    let mesh = build_mesh(&shapes, &[], &Materials::default(), &Heights::default());
    println!("{} triangles", mesh.triangles());
    let pose = DAffine3::from_translation(DVec3::new(0.0, 0.0, 1.2)) * camera_from_optical();
    let n = 300;
    for upload in [false, true] {
        r.set_mesh(&mesh);
        let t = std::time::Instant::now();
        for _ in 0..n {
            if upload {
                r.set_mesh(&mesh);
            }
            let f = r
                .render(pose, &Intrinsics::KINECT_V1, &Lighting::default())
                .unwrap();
            std::hint::black_box(f);
        }
        println!(
            "upload {upload}: {:.0} fps on {}",
            f64::from(n) / t.elapsed().as_secs_f64(),
            r.adapter_name()
        );
    }
}

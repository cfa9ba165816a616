//! Prints what each stage of seed 003's recogniser made of one `eval rgbd` frame, and
//! writes its depth image as a PNG: `cargo run --release -p doorsim-eval --example
//! rgbd_frame -- CLASS ANGLE INDEX [SEED] [OUT.png]` with CLASS one of open, semi,
//! closed, stairs.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::print_stdout)]

use doorsim_eval::rgbd::{Landmark, RgbdConfig, frame_with_stages};
use doorsim_render::{Backend, Frame, Renderer};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let class = match args.get(1).map(String::as_str) {
        Some("open") => Landmark::OpenDoor,
        Some("semi") => Landmark::SemiOpenDoor,
        Some("closed") => Landmark::ClosedDoor,
        _ => Landmark::Stairs,
    };
    let angle: u32 = args.get(2).and_then(|a| a.parse().ok()).unwrap_or(0);
    let index: usize = args.get(3).and_then(|a| a.parse().ok()).unwrap_or(0);
    let seed: u64 = args.get(4).and_then(|a| a.parse().ok()).unwrap_or(3);
    let mut renderer = Renderer::new(Backend::Auto).expect("a renderer");
    let mut frame = Frame::default();
    let config = RgbdConfig::default();
    let (r, stages) = frame_with_stages(
        seed,
        (class, angle, index),
        &mut renderer,
        &mut frame,
        &config,
    )
    .expect("a frame");
    println!(
        "truth {:?} at {:?}; predicted {:?} at {:?}; clutter {}",
        r.truth, r.centroid_truth_m, r.predicted, r.centroid_m, r.clutter
    );
    println!(
        "cloud points {}",
        stages
            .cloud
            .cells
            .iter()
            .filter(|c| c.point().is_some())
            .count()
    );
    for (i, p) in stages.planes.iter().enumerate() {
        let pts: Vec<[f64; 3]> = p
            .inliers
            .iter()
            .filter_map(|&c| stages.cloud.cells[c].point())
            .collect();
        let ext = |k: usize| {
            let lo = pts.iter().map(|q| q[k]).fold(f64::INFINITY, f64::min);
            let hi = pts.iter().map(|q| q[k]).fold(f64::NEG_INFINITY, f64::max);
            format!("{lo:.2}..{hi:.2}")
        };
        println!(
            "plane {i}: n [{:.2} {:.2} {:.2}] d {:.3} inliers {} x {} y {} z {}",
            p.normal[0],
            p.normal[1],
            p.normal[2],
            p.d,
            p.inliers.len(),
            ext(0),
            ext(1),
            ext(2)
        );
    }
    println!(
        "hull points {}, edge points {}",
        stages.hull_points,
        stages.edges.len()
    );
    let mut kinds: std::collections::BTreeMap<String, Vec<[f64; 3]>> = Default::default();
    for e in &stages.edges {
        kinds
            .entry(format!(
                "{:?} plane {} other {:?} upright {}",
                e.kind, e.plane, e.other, e.upright
            ))
            .or_default()
            .push(e.p);
    }
    for (k, v) in kinds {
        let r = |i: usize| {
            let lo = v.iter().map(|q| q[i]).fold(f64::INFINITY, f64::min);
            let hi = v.iter().map(|q| q[i]).fold(f64::NEG_INFINITY, f64::max);
            format!("{lo:.2}..{hi:.2}")
        };
        println!("  {k}: {} x {} y {} z {}", v.len(), r(0), r(1), r(2));
    }
    for (i, c) in stages.recognition.clusters.iter().enumerate() {
        println!(
            "cluster {i}: {:?} at ({:.3}, {:.3}) axis ({:.2}, {:.2}) length {:.3} height {:.3} points {}",
            c.shape,
            c.centre_m[0],
            c.centre_m[1],
            c.axis[0],
            c.axis[1],
            c.length_m,
            c.height_m,
            c.points
        );
    }
    for j in &stages.recognition.jumps {
        println!("jump {:?}", j);
    }
    println!("door {:?}", stages.recognition.door);
    if std::env::var("NOISE").is_ok() {
        let normals = doorsim_perception::rgbd::planes::grid_normals(&stages.cloud, [2, 4], 0.04);
        for (k, pl) in stages.planes.iter().enumerate() {
            let mut a: Vec<f64> = (0..stages.cloud.cells.len())
                .filter_map(|i| {
                    let p = stages.cloud.cells[i].point()?;
                    (pl.distance(p).abs() < 0.01).then_some(i)
                })
                .filter_map(|i| normals[i])
                .map(|n| {
                    let c = (n[0] * pl.normal[0] + n[1] * pl.normal[1] + n[2] * pl.normal[2]).abs();
                    c.min(1.0).acos().to_degrees()
                })
                .collect();
            a.sort_by(f64::total_cmp);
            if a.len() > 100 {
                let q = |f: f64| a[((a.len() - 1) as f64 * f) as usize];
                println!(
                    "plane {k} normal angle p50 {:.1} p90 {:.1} p95 {:.1} p99 {:.1} n {}",
                    q(0.5),
                    q(0.9),
                    q(0.95),
                    q(0.99),
                    a.len()
                );
            }
        }
    }
    if let Ok(row) = std::env::var("ROW") {
        let row: usize = row.parse().unwrap();
        let cols = stages.cloud.cols;
        let normals = doorsim_perception::rgbd::planes::grid_normals(&stages.cloud, [3, 4], 0.04);
        for c in 0..cols {
            if let Some(p) = stages.cloud.cells[row * cols + c].point() {
                let plane = stages
                    .planes
                    .iter()
                    .position(|pl| pl.inliers.contains(&(row * cols + c)));
                let n =
                    normals[row * cols + c].map(|n| format!("{:.2} {:.2} {:.2}", n[0], n[1], n[2]));
                println!(
                    "col {c}: x {:.3} z {:.3} plane {:?} normal {:?}",
                    p[0], p[2], plane, n
                );
            }
        }
    }
    if let Some(out) = args.get(5) {
        let (w, h) = (frame.width, frame.height);
        let img = image::GrayImage::from_fn(w, h, |x, y| {
            let v = frame.depth_m[(y * w + x) as usize];
            image::Luma([if v.is_finite() && v > 0.0 {
                (255.0 - v * 60.0).clamp(0.0, 255.0) as u8
            } else {
                0
            }])
        });
        img.save(out).expect("png");
    }
}

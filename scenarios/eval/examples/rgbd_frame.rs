//! Prints what each stage of seed 003's recogniser made of one `eval rgbd` frame, and
//! writes its depth image as a PNG: `cargo run --release -p doorsim-eval --example
//! rgbd_frame -- CLASS ANGLE INDEX [SEED] [OUT.png]` with CLASS one of open, semi,
//! closed, stairs. With `NOISE=1` it also prints how far the cells' window normals stray
//! from each plane's; with `ROW=R` every cell of cloud row R (position, plane, normal).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::print_stdout)]

use doorsim_eval::rgbd::{Landmark, RgbdConfig, frame_with_stages};
use doorsim_perception::rgbd::normals::grid_normals;
use doorsim_perception::rgbd::{OrganisedCloud, RgbdResult};
use doorsim_render::{Backend, Frame, Renderer};
use std::collections::BTreeMap;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let class = match args.get(1).map(String::as_str) {
        Some("open") => Landmark::OpenDoor,
        Some("semi") => Landmark::SemiOpenDoor,
        Some("closed") => Landmark::ClosedDoor,
        _ => Landmark::Stairs,
    };
    let number =
        |k: usize, default: u64| args.get(k).and_then(|a| a.parse().ok()).unwrap_or(default);
    let (angle, index, seed) = (number(2, 0) as u32, number(3, 0) as usize, number(4, 3));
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
        "truth {:?} at {:?}; predicted {:?} at {:?}; clutter {}; scene {:?}",
        r.truth, r.centroid_truth_m, r.predicted, r.centroid_m, r.clutter, r.scene
    );
    print_planes(&stages);
    print_edges(&stages);
    print_recognition(&stages);
    let normals = || {
        let ransac = &config.ransac;
        grid_normals(&stages.cloud, ransac.normal_window, 2.0 * ransac.distance_m)
    };
    if std::env::var("NOISE").is_ok() {
        print_normal_noise(&stages, &normals());
    }
    if let Some(row) = std::env::var("ROW").ok().and_then(|r| r.parse().ok()) {
        print_row(&stages, &normals(), row);
    }
    if let Some(out) = args.get(5) {
        write_depth_png(&frame, out);
    }
}

/// "lo..hi" of coordinate `k` over `points`.
fn extent(points: &[[f64; 3]], k: usize) -> String {
    let lo = points.iter().map(|q| q[k]).fold(f64::INFINITY, f64::min);
    let hi = points
        .iter()
        .map(|q| q[k])
        .fold(f64::NEG_INFINITY, f64::max);
    format!("{lo:.2}..{hi:.2}")
}

/// The points of `cells` in `cloud`.
fn points_of(cloud: &OrganisedCloud, cells: &[usize]) -> Vec<[f64; 3]> {
    cells
        .iter()
        .filter_map(|&c| cloud.cells[c].point())
        .collect()
}

fn print_planes(stages: &RgbdResult) {
    let cloud_points = stages.cloud.cells.iter().filter(|c| c.point().is_some());
    println!("cloud points {}", cloud_points.count());
    for (i, p) in stages.planes.iter().enumerate() {
        let pts = points_of(&stages.cloud, &p.inliers);
        println!(
            "plane {i}: n [{:.2} {:.2} {:.2}] d {:.3} inliers {} x {} y {} z {}",
            p.normal[0],
            p.normal[1],
            p.normal[2],
            p.d,
            p.inliers.len(),
            extent(&pts, 0),
            extent(&pts, 1),
            extent(&pts, 2)
        );
    }
}

/// The edge points grouped by kind, planes and orientation, with their extents.
fn print_edges(stages: &RgbdResult) {
    println!(
        "hull points {}, edge points {}",
        stages.hull_points,
        stages.edges.len()
    );
    let mut kinds: BTreeMap<String, Vec<[f64; 3]>> = BTreeMap::new();
    for e in &stages.edges {
        let key = format!(
            "{:?} plane {} other {:?} upright {}",
            e.kind, e.plane, e.other, e.upright
        );
        kinds.entry(key).or_default().push(e.p);
    }
    for (k, v) in kinds {
        let (x, y, z) = (extent(&v, 0), extent(&v, 1), extent(&v, 2));
        println!("  {k}: {} x {x} y {y} z {z}", v.len());
    }
}

fn print_recognition(stages: &RgbdResult) {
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
        println!("jump {j:?}");
    }
    println!("door {:?}", stages.recognition.door);
}

/// Per plane, percentiles of the angle between the window normals of the cells within
/// 1 cm of it and its own normal, degrees.
fn print_normal_noise(stages: &RgbdResult, normals: &[Option<[f64; 3]>]) {
    for (k, pl) in stages.planes.iter().enumerate() {
        let mut angles: Vec<f64> = (0..stages.cloud.cells.len())
            .filter(|&i| {
                let p = stages.cloud.cells[i].point();
                p.is_some_and(|p| pl.distance(p).abs() < 0.01)
            })
            .filter_map(|i| normals[i])
            .map(|n| {
                let c = (n[0] * pl.normal[0] + n[1] * pl.normal[1] + n[2] * pl.normal[2]).abs();
                c.min(1.0).acos().to_degrees()
            })
            .collect();
        if angles.len() <= 100 {
            continue;
        }
        angles.sort_by(f64::total_cmp);
        let q = |f: f64| angles[((angles.len() - 1) as f64 * f) as usize];
        println!(
            "plane {k} normal angle p50 {:.1} p90 {:.1} p95 {:.1} p99 {:.1} n {}",
            q(0.5),
            q(0.9),
            q(0.95),
            q(0.99),
            angles.len()
        );
    }
}

/// Every cell with a point on cloud row `row`: position, plane, window normal.
fn print_row(stages: &RgbdResult, normals: &[Option<[f64; 3]>], row: usize) {
    let cols = stages.cloud.cols;
    for c in 0..cols {
        let i = row * cols + c;
        let Some(p) = stages.cloud.cells.get(i).and_then(|cell| cell.point()) else {
            continue;
        };
        let plane = stages.planes.iter().position(|pl| pl.inliers.contains(&i));
        let n = normals[i].map(|n| format!("{:.2} {:.2} {:.2}", n[0], n[1], n[2]));
        println!(
            "col {c}: x {:.3} z {:.3} plane {plane:?} normal {n:?}",
            p[0], p[2]
        );
    }
}

/// The depth image as grey levels (near is bright, no return black).
fn write_depth_png(frame: &Frame, out: &str) {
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

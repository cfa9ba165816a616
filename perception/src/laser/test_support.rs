//! Test fixtures: a door entry, a noise-free box ray caster and normal noise.

use doorsim_msgs::{DoorEntry, DoorGeometry, LaserScan, OpeningDirection, Point2, Pose2};
use rand::Rng;

/// A normal draw of standard deviation `sigma` (Box–Muller), in `sigma`'s unit.
pub(crate) fn gaussian(rng: &mut impl Rng, sigma: f64) -> f64 {
    let (u, v): (f64, f64) = (rng.random::<f64>().max(1e-12), rng.random());
    sigma * (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
}

pub(crate) fn door() -> DoorEntry {
    DoorEntry {
        id: "d".into(),
        hinge: Point2::new(0.0, 0.0),
        lock: Point2::new(0.9, 0.0),
        direction: OpeningDirection::Right,
        geometry: DoorGeometry {
            width_inside: 0.88,
            width_outside: 0.84,
            hinge_offset: 0.01,
            depth_inside: 0.0,
            depth_outside: 0.025,
            leaf_thickness: 0.04,
            jamb_width: 0.05,
            casing_width: 0.0,
            casing_thickness: 0.0,
            frame_wall_gap: 0.0,
            handle_offset: 0.06,
            handle_height: 1.05,
        },
    }
}

/// A noise-free scan of axis-aligned boxes `[x0, x1, y0, y1]` from `map_from_laser`.
pub(crate) fn scan_of_boxes(boxes: &[[f64; 4]], map_from_laser: Pose2) -> LaserScan {
    let (n, increment) = (541, 0.5f64.to_radians());
    let angle_min = -135f64.to_radians();
    let origin = map_from_laser.translation();
    let ranges = (0..n)
        .map(|i| {
            let dir = map_from_laser
                .transform_vector(Point2::from_angle(angle_min + i as f64 * increment));
            let mut best = f64::INFINITY;
            for &[x0, x1, y0, y1] in boxes {
                let corners = [
                    Point2::new(x0, y0),
                    Point2::new(x1, y0),
                    Point2::new(x1, y1),
                    Point2::new(x0, y1),
                ];
                for k in 0..4 {
                    let (a, b) = (corners[k], corners[(k + 1) % 4]);
                    let e = b - a;
                    let denom = dir.cross(e);
                    if denom.abs() < 1e-12 {
                        continue;
                    }
                    let t = (a - origin).cross(e) / denom;
                    let u = (a - origin).cross(dir) / denom;
                    if t > 0.0 && (0.0..=1.0).contains(&u) {
                        best = best.min(t);
                    }
                }
            }
            best as f32
        })
        .collect();
    LaserScan {
        stamp_s: 0.0,
        angle_min,
        angle_increment: increment,
        range_min: 0.05,
        range_max: 30.0,
        ranges,
        labels: vec![],
    }
}

/// Wall pieces, jambs and stops of `door()` closed, the wall flush with the frame.
pub(crate) fn closed_door_world() -> Vec<[f64; 4]> {
    let g = door().geometry;
    let (y_in, y_out) = (g.depth_inside, -(g.leaf_thickness + g.depth_outside));
    let a = g.hinge_offset + 0.5 * (g.width_inside - g.width_outside);
    vec![
        [-3.0, -0.05, y_out, y_in],
        [0.95, 4.0, y_out, y_in],
        [-0.05, 0.0, y_out, y_in],
        [0.9, 0.95, y_out, y_in],
        [0.0, a, y_out, -g.leaf_thickness - 0.002],
        [a + g.width_outside, 0.9, y_out, -g.leaf_thickness - 0.002],
        [0.01, 0.89, -g.leaf_thickness, 0.0],
    ]
}

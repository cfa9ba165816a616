//! Office furniture for benchmarks and examples.

use crate::scene::{Materials, Mesh};
use doorsim_msgs::Point2;

/// Adds office furniture, for benchmarks and examples, to two rooms spanning x, y ∈
/// [−3, 3] m (map frame) split by a wall at y = 0 with a door near x = 0: desks on legs,
/// chairs, a cabinet, bins, a bookshelf and standing persons, about 5000 triangles, clear
/// of the middle of the near room where a robot starts.
pub fn furnish_office(mesh: &mut Mesh, materials: &Materials) {
    let m = materials.obstacle;
    let boxed = |mesh: &mut Mesh, x: f64, y: f64, dx: f64, dy: f64, z0, z1| {
        let outline =
            [(0.0, 0.0), (dx, 0.0), (dx, dy), (0.0, dy)].map(|(u, v)| Point2::new(x + u, y + v));
        mesh.prism(&outline, z0, z1, m);
    };
    let cylinder = |mesh: &mut Mesh, x: f64, y: f64, r: f64, z0, z1| {
        let outline: Vec<Point2> = (0..32)
            .map(|j| {
                Point2::new(x, y)
                    + Point2::from_angle(f64::from(j) * std::f64::consts::TAU / 32.0).scale(r)
            })
            .collect();
        mesh.prism(&outline, z0, z1, m);
    };
    let desk = |mesh: &mut Mesh, x: f64, y: f64, along_y: bool| {
        // A 1.2 × 0.7 m desk with its lower-left corner at (x, y): top and four legs.
        let (dx, dy) = if along_y { (0.7, 1.2) } else { (1.2, 0.7) };
        boxed(mesh, x, y, dx, dy, 0.72, 0.75);
        for (u, v) in [
            (0.03, 0.03),
            (dx - 0.07, 0.03),
            (0.03, dy - 0.07),
            (dx - 0.07, dy - 0.07),
        ] {
            boxed(mesh, x + u, y + v, 0.04, 0.04, 0.0, 0.72);
        }
    };
    let chair = |mesh: &mut Mesh, cx: f64, cy: f64| {
        // Seat, back, a column and a five-spoke base.
        boxed(mesh, cx - 0.22, cy - 0.22, 0.44, 0.44, 0.45, 0.5);
        boxed(mesh, cx - 0.22, cy + 0.18, 0.44, 0.04, 0.5, 0.95);
        cylinder(mesh, cx, cy, 0.03, 0.08, 0.45);
        for spoke in 0..5 {
            let a = Point2::from_angle(f64::from(spoke) * std::f64::consts::TAU / 5.0);
            cylinder(mesh, cx + 0.25 * a.x, cy + 0.25 * a.y, 0.03, 0.0, 0.08);
        }
    };
    // The near room (y < 0): desks and chairs along the west wall, a cabinet and bins
    // along the east wall, leaving the middle free for the robot.
    desk(mesh, -2.9, -2.8, true);
    desk(mesh, -2.9, -1.4, true);
    chair(mesh, -1.9, -2.2);
    chair(mesh, -1.9, -0.8);
    boxed(mesh, 2.45, -2.0, 0.45, 1.0, 0.0, 1.1);
    for y in [-2.6, -0.4] {
        cylinder(mesh, 2.6, y, 0.15, 0.0, 0.4);
    }
    // The far room (y > 0): desks against the north wall, a bookshelf against the east
    // wall, and three standing persons (legs, body, shoulders, head).
    desk(mesh, -2.6, 2.2, false);
    desk(mesh, 1.0, 2.2, false);
    chair(mesh, -2.0, 1.9);
    chair(mesh, 1.6, 1.9);
    for shelf in 0..6 {
        let z = 0.02 + 0.38 * shelf as f32;
        boxed(mesh, 2.6, 0.4, 0.3, 0.9, z, z + 0.02);
    }
    boxed(mesh, 2.6, 0.4, 0.3, 0.02, 0.0, 1.95);
    boxed(mesh, 2.6, 1.28, 0.3, 0.02, 0.0, 1.95);
    for (x, y) in [(-1.2, 1.2), (0.2, 1.6), (1.3, 1.0)] {
        cylinder(mesh, x - 0.08, y, 0.07, 0.0, 0.85);
        cylinder(mesh, x + 0.08, y, 0.07, 0.0, 0.85);
        cylinder(mesh, x, y, 0.18, 0.85, 1.45);
        cylinder(mesh, x, y, 0.22, 1.4, 1.5);
        cylinder(mesh, x, y, 0.1, 1.55, 1.78);
    }
}

//! The 3D scene: the 2D world extruded into upright prisms (walls, frames, leaves,
//! obstacles), door heads above the openings, lever handles, floor and ceiling.

use bytemuck::{Pod, Zeroable};
use doorsim_msgs::{DoorEntry, Point2};
use serde::{Deserialize, Serialize};

/// A surface material: grey albedo and the strength of its procedural texture.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Material {
    /// Diffuse grey albedo, 0 to 1.
    pub albedo: f32,
    /// Amplitude of the procedural texture (paint stipple, wood grain), 0 to 1.
    pub texture: f32,
}

/// Materials per kind of surface (presets; scenario files may override them).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Materials {
    /// Walls.
    pub wall: Material,
    /// Door frames and heads.
    pub frame: Material,
    /// Door leaves.
    pub leaf: Material,
    /// Handles (metal).
    pub handle: Material,
    /// Furniture and persons.
    pub obstacle: Material,
    /// Floor.
    pub floor: Material,
    /// Ceiling.
    pub ceiling: Material,
}

impl Default for Materials {
    fn default() -> Self {
        let m = |albedo, texture| Material { albedo, texture };
        Self {
            wall: m(0.80, 0.05),
            frame: m(0.55, 0.08),
            leaf: m(0.70, 0.15),
            handle: m(0.35, 0.0),
            obstacle: m(0.45, 0.2),
            floor: m(0.40, 0.25),
            ceiling: m(0.90, 0.02),
        }
    }
}

/// Heights of the extruded world, metres.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Heights {
    /// Walls and ceiling.
    pub wall_m: f32,
    /// Door leaves and the underside of door heads.
    pub door_m: f32,
    /// Obstacles.
    pub obstacle_m: f32,
}

impl Default for Heights {
    fn default() -> Self {
        Self {
            wall_m: 2.5,
            door_m: 2.05,
            obstacle_m: 0.9,
        }
    }
}

/// What a 2D shape is, for its material and height.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ShapeKind {
    /// Room or corridor wall.
    Wall,
    /// Door frame piece.
    Frame,
    /// Door leaf.
    Leaf,
    /// Obstacle.
    Obstacle,
}

/// One vertex: position in the map (z up), normal, material.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct Vertex {
    /// Position, metres.
    pub position: [f32; 3],
    /// Unit normal.
    pub normal: [f32; 3],
    /// Albedo and texture amplitude.
    pub material: [f32; 2],
}

/// A triangle mesh in the map frame.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Mesh {
    /// Vertices.
    pub vertices: Vec<Vertex>,
    /// Triangle indices, counter-clockwise seen from outside.
    pub indices: Vec<u32>,
}

impl Mesh {
    /// Number of triangles.
    pub fn triangles(&self) -> usize {
        self.indices.len() / 3
    }

    fn quad(&mut self, corners: [[f32; 3]; 4], normal: [f32; 3], m: Material) {
        let base = self.vertices.len() as u32;
        for position in corners {
            self.vertices.push(Vertex {
                position,
                normal,
                material: [m.albedo, m.texture],
            });
        }
        self.indices
            .extend_from_slice(&[base, base + 1, base + 2, base, base + 2, base + 3]);
    }

    /// Adds an upright prism over a counter-clockwise outline from `z0` to `z1`: sides,
    /// top and bottom.
    pub fn prism(&mut self, outline: &[Point2], z0: f32, z1: f32, m: Material) {
        let n = outline.len();
        if n < 3 {
            return;
        }
        let ccw = signed_area(outline) >= 0.0;
        let at = |k: usize| {
            let p = outline[if ccw { k % n } else { (n - k % n) % n }];
            [p.x as f32, p.y as f32]
        };
        for k in 0..n {
            let (a, b) = (at(k), at(k + 1));
            let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
            let len = dx.hypot(dy);
            if len < 1e-6 {
                continue;
            }
            let normal = [dy / len, -dx / len, 0.0];
            self.quad(
                [
                    [a[0], a[1], z0],
                    [b[0], b[1], z0],
                    [b[0], b[1], z1],
                    [a[0], a[1], z1],
                ],
                normal,
                m,
            );
        }
        // Caps as fans (outlines here are convex: boxes and circles).
        for (z, normal, reverse) in [(z1, [0.0, 0.0, 1.0], false), (z0, [0.0, 0.0, -1.0], true)] {
            let base = self.vertices.len() as u32;
            for k in 0..n {
                let p = at(k);
                self.vertices.push(Vertex {
                    position: [p[0], p[1], z],
                    normal,
                    material: [m.albedo, m.texture],
                });
            }
            for k in 1..n as u32 - 1 {
                if reverse {
                    self.indices
                        .extend_from_slice(&[base, base + k + 1, base + k]);
                } else {
                    self.indices
                        .extend_from_slice(&[base, base + k, base + k + 1]);
                }
            }
        }
    }

    /// Adds an axis-aligned horizontal rectangle at height `z` facing up or down.
    pub fn horizontal(&mut self, min: [f32; 2], max: [f32; 2], z: f32, up: bool, m: Material) {
        let c = [
            [min[0], min[1], z],
            [max[0], min[1], z],
            [max[0], max[1], z],
            [min[0], max[1], z],
        ];
        if up {
            self.quad(c, [0.0, 0.0, 1.0], m);
        } else {
            self.quad([c[0], c[3], c[2], c[1]], [0.0, 0.0, -1.0], m);
        }
    }
}

fn signed_area(outline: &[Point2]) -> f64 {
    let n = outline.len();
    (0..n)
        .map(|k| outline[k].cross(outline[(k + 1) % n]))
        .sum::<f64>()
        * 0.5
}

/// Box outline (counter-clockwise) of canonical door rectangle `[x0, x1] × [y0, y1]`.
fn door_rect(door: &DoorEntry, x0: f64, x1: f64, y0: f64, y1: f64) -> Vec<Point2> {
    [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]
        .into_iter()
        .map(|(x, y)| door.to_map(Point2::new(x, y)))
        .collect()
}

/// Builds the mesh of a world: `shapes` are the 2D outlines in the map (from the physics
/// world, leaves at their current angles), `doors` with their opening angles give heads
/// and handles.
pub fn build_mesh(
    shapes: &[(ShapeKind, Vec<Point2>)],
    doors: &[(DoorEntry, f64)],
    materials: &Materials,
    heights: &Heights,
) -> Mesh {
    let mut mesh = Mesh::default();
    let (mut min, mut max) = ([f32::MAX; 2], [f32::MIN; 2]);
    for (kind, outline) in shapes {
        let (z1, m) = match kind {
            ShapeKind::Wall => (heights.wall_m, materials.wall),
            ShapeKind::Frame => (heights.door_m + 0.05, materials.frame),
            ShapeKind::Leaf => (heights.door_m, materials.leaf),
            ShapeKind::Obstacle => (heights.obstacle_m, materials.obstacle),
        };
        mesh.prism(outline, 0.0, z1, m);
        for p in outline {
            min = [min[0].min(p.x as f32), min[1].min(p.y as f32)];
            max = [max[0].max(p.x as f32), max[1].max(p.y as f32)];
        }
    }
    for (door, angle) in doors {
        let g = &door.geometry;
        let w = door.width();
        let (y_in, y_out) = (g.frame_inside_y(), g.frame_outside_y());
        // The frame's head and the wall above the opening.
        mesh.prism(
            &door_rect(door, -g.jamb_width, w + g.jamb_width, y_out, y_in),
            heights.door_m,
            heights.door_m + 0.05,
            materials.frame,
        );
        mesh.prism(
            &door_rect(door, -g.jamb_width, w + g.jamb_width, y_out, y_in),
            heights.door_m + 0.05,
            heights.wall_m,
            materials.wall,
        );
        // Lever handles on both faces near the leaf's lock-side corner, with a key plate.
        let (sin, cos) = angle.sin_cos();
        let along = g.leaf_reach() - g.handle_offset;
        let z = g.handle_height as f32;
        for (face_y, out) in [(0.0, 1.0), (-g.leaf_thickness, -1.0)] {
            let leaf = |u: f64, v: f64| {
                // Leaf coordinates (u along the leaf from the hinge, v across it) to canonical.
                Point2::new(u * cos - v * sin, u * sin + v * cos)
            };
            let rect = |u0: f64, u1: f64, v0: f64, v1: f64| -> Vec<Point2> {
                [(u0, v0), (u1, v0), (u1, v1), (u0, v1)]
                    .into_iter()
                    .map(|(u, v)| door.to_map(leaf(u, v)))
                    .collect()
            };
            let (v0, v1) = if out > 0.0 {
                (face_y + 0.045, face_y + 0.065)
            } else {
                (face_y - 0.065, face_y - 0.045)
            };
            // The lever runs from the pivot towards the hinge, 0.13 m long.
            mesh.prism(
                &rect(along - 0.13, along + 0.01, v0, v1),
                z - 0.011,
                z + 0.011,
                materials.handle,
            );
            // The neck from the rosette to the lever.
            let (n0, n1) = if out > 0.0 {
                (face_y, face_y + 0.045)
            } else {
                (face_y - 0.045, face_y)
            };
            mesh.prism(
                &rect(along - 0.01, along + 0.01, n0, n1),
                z - 0.01,
                z + 0.01,
                materials.handle,
            );
            // The key plate below, flush-ish with the face.
            let (p0, p1) = if out > 0.0 {
                (face_y, face_y + 0.006)
            } else {
                (face_y - 0.006, face_y)
            };
            mesh.prism(
                &rect(along - 0.02, along + 0.02, p0, p1),
                z - 0.2,
                z - 0.07,
                materials.handle,
            );
        }
    }
    if min[0] <= max[0] {
        let pad = 1.0;
        let (lo, hi) = ([min[0] - pad, min[1] - pad], [max[0] + pad, max[1] + pad]);
        mesh.horizontal(lo, hi, 0.0, true, materials.floor);
        mesh.horizontal(lo, hi, heights.wall_m, false, materials.ceiling);
    }
    mesh
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_box_prism_has_six_faces_with_outward_normals() {
        let mut mesh = Mesh::default();
        let square = vec![
            Point2::new(0.0, 0.0),
            Point2::new(1.0, 0.0),
            Point2::new(1.0, 1.0),
            Point2::new(0.0, 1.0),
        ];
        mesh.prism(&square, 0.0, 2.0, Materials::default().wall);
        assert_eq!(mesh.triangles(), 12);
        // Every side normal points away from the centre.
        for v in &mesh.vertices {
            let [nx, ny, _] = v.normal;
            let [x, y, _] = v.position;
            assert!(nx * (x - 0.5) + ny * (y - 0.5) >= -1e-6);
        }
        // Clockwise input gives the same outward normals.
        let mut reversed = Mesh::default();
        let cw: Vec<Point2> = square.iter().rev().copied().collect();
        reversed.prism(&cw, 0.0, 2.0, Materials::default().wall);
        assert_eq!(reversed.triangles(), 12);
        for v in &reversed.vertices {
            let [nx, ny, _] = v.normal;
            let [x, y, _] = v.position;
            assert!(nx * (x - 0.5) + ny * (y - 0.5) >= -1e-6);
        }
    }
}

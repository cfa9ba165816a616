//! The 3D scene: the 2D world extruded into upright prisms (walls, frames, leaves,
//! obstacles), door heads above the openings, lever handles, floor and ceiling.

use crate::fixtures::Fixtures;
use bytemuck::{Pod, Zeroable};
use doorsim_msgs::{DoorEntry, Point2};
use serde::{Deserialize, Serialize};

/// A surface material: grey albedo, the strength of its procedural texture, light it
/// gives off, whether it is specular (metal: no structured-light depth return), and its
/// colour for cameras with a colour target.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Material {
    /// Diffuse grey albedo, 0 to 1.
    pub albedo: f32,
    /// Amplitude of the procedural texture (paint stipple, wood grain), 0 to 1.
    pub texture: f32,
    /// Radiance the surface emits, in grey levels at exposure 1 (1 = white): windows.
    #[serde(default)]
    pub emission: f32,
    /// Specular (polished metal): depth sensors with a noise model get no return here.
    #[serde(default)]
    pub specular: bool,
    /// Linear RGB hue, each channel ≥ 0 (default white). Only hue and saturation count:
    /// it is scaled to unit Rec. 601 luma, so the colour target's luma is the grey image
    /// and the albedo alone sets the brightness.
    #[serde(default = "white")]
    pub colour: [f32; 3],
}

/// The default colour: none.
fn white() -> [f32; 3] {
    [1.0; 3]
}

/// Rec. 601 luma of a linear RGB triple, the weights grey = 0.299 R + 0.587 G + 0.114 B.
pub fn luma(rgb: [f32; 3]) -> f32 {
    0.299 * rgb[0] + 0.587 * rgb[1] + 0.114 * rgb[2]
}

impl Material {
    fn vertex_material(self) -> [f32; 4] {
        [
            self.albedo,
            self.texture,
            self.emission,
            if self.specular { 1.0 } else { 0.0 },
        ]
    }

    /// The colour scaled to unit luma (validated: positive luma).
    fn vertex_colour(self) -> [f32; 4] {
        let l = luma(self.colour).max(f32::MIN_POSITIVE);
        [
            self.colour[0] / l,
            self.colour[1] / l,
            self.colour[2] / l,
            0.0,
        ]
    }

    /// Checks the ranges; names the bad field.
    pub fn validate(&self) -> Result<(), String> {
        for (name, value, max) in [
            ("albedo", self.albedo, 1.0),
            ("texture", self.texture, 1.0),
            ("emission", self.emission, 100.0),
        ] {
            if !(value.is_finite() && (0.0..=max).contains(&value)) {
                return Err(format!("{name} must be within 0..={max}, got {value}"));
            }
        }
        if !(self
            .colour
            .iter()
            .all(|c| c.is_finite() && (0.0..=1.0).contains(c))
            && luma(self.colour) > 0.0)
        {
            return Err(format!(
                "colour must be three channels within 0..=1, not all 0, got {:?}",
                self.colour
            ));
        }
        Ok(())
    }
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
    /// The keyslot in a handle's key plate (a dark hole).
    pub keyslot: Material,
    /// Furniture and persons.
    pub obstacle: Material,
    /// Floor.
    pub floor: Material,
    /// Ceiling.
    pub ceiling: Material,
    /// Stairs.
    pub stairs: Material,
    /// Window panes (emissive: daylight).
    pub window: Material,
}

impl Materials {
    /// Every material with its field name, for validation and listings.
    pub fn named(&self) -> [(&'static str, &Material); 10] {
        [
            ("wall", &self.wall),
            ("frame", &self.frame),
            ("leaf", &self.leaf),
            ("handle", &self.handle),
            ("keyslot", &self.keyslot),
            ("obstacle", &self.obstacle),
            ("floor", &self.floor),
            ("ceiling", &self.ceiling),
            ("stairs", &self.stairs),
            ("window", &self.window),
        ]
    }

    /// Checks every material; names the bad one, e.g. `leaf.albedo must be ...`.
    pub fn validate(&self) -> Result<(), String> {
        for (name, m) in self.named() {
            m.validate().map_err(|e| format!("{name}.{e}"))?;
        }
        Ok(())
    }
}

impl Default for Materials {
    /// The `office` preset: painted walls, wooden leaves and frames, brushed-steel handles.
    fn default() -> Self {
        let m = |albedo, texture, colour| Material {
            albedo,
            texture,
            emission: 0.0,
            specular: false,
            colour,
        };
        Self {
            wall: m(0.80, 0.05, [0.95, 0.93, 0.88]),
            frame: m(0.55, 0.08, [0.62, 0.45, 0.30]),
            leaf: m(0.70, 0.15, [0.80, 0.62, 0.42]),
            handle: Material {
                specular: true,
                ..m(0.35, 0.0, [0.80, 0.82, 0.85])
            },
            keyslot: m(0.04, 0.0, white()),
            obstacle: m(0.45, 0.2, [0.30, 0.40, 0.65]),
            floor: m(0.40, 0.25, [0.55, 0.55, 0.52]),
            ceiling: m(0.90, 0.02, white()),
            stairs: m(0.50, 0.2, [0.60, 0.58, 0.55]),
            window: Material {
                emission: 1.6,
                ..m(0.2, 0.0, [0.85, 0.90, 1.00])
            },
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
    /// Obstacles without a height of their own.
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
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ShapeKind {
    /// Room or corridor wall.
    Wall,
    /// Door frame piece.
    Frame,
    /// Door leaf.
    Leaf,
    /// Obstacle of [`Heights::obstacle_m`].
    Obstacle,
    /// Obstacle of its own height, metres (a person, a cabinet).
    ObstacleOfHeight(f32),
}

/// One vertex: position in the map (z up), normal, material.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct Vertex {
    /// Position, metres.
    pub position: [f32; 3],
    /// Unit normal.
    pub normal: [f32; 3],
    /// Albedo, texture amplitude, emission, specular (0 or 1).
    pub material: [f32; 4],
    /// The material's colour at unit luma (RGB; the fourth is unused).
    pub colour: [f32; 4],
}

/// A triangle mesh in the map frame.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Mesh {
    /// Vertices.
    pub vertices: Vec<Vertex>,
    /// Triangle indices, counter-clockwise seen from outside.
    pub indices: Vec<u32>,
    /// The solids the indices form, in order, so that the renderer can draw them nearest
    /// first (a software rasteriser then shades each pixel about once).
    pub parts: Vec<Part>,
}

/// One solid of a [`Mesh`]: a contiguous run of its indices and their bounds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Part {
    /// First index.
    pub first: u32,
    /// Number of indices.
    pub count: u32,
    /// Lower corner of the bounding box, map frame, metres.
    pub min: [f32; 3],
    /// Upper corner of the bounding box, map frame, metres.
    pub max: [f32; 3],
    /// Floor and ceiling planes: behind everything, so drawn last.
    pub backdrop: bool,
}

impl Part {
    /// Squared distance from `point` (map frame, metres) to the bounding box.
    pub fn distance_sq(&self, point: [f32; 3]) -> f32 {
        (0..3)
            .map(|i| {
                let d = (self.min[i] - point[i])
                    .max(point[i] - self.max[i])
                    .max(0.0);
                d * d
            })
            .sum()
    }
}

impl Mesh {
    /// Number of triangles.
    pub fn triangles(&self) -> usize {
        self.indices.len() / 3
    }

    /// Appends `other`, its indices and parts shifted past this mesh's.
    pub fn append(&mut self, other: &Mesh) {
        let (vertex_shift, index_shift) = (self.vertices.len() as u32, self.indices.len() as u32);
        self.vertices.extend_from_slice(&other.vertices);
        self.indices
            .extend(other.indices.iter().map(|i| i + vertex_shift));
        self.parts.extend(other.parts.iter().map(|p| Part {
            first: p.first + index_shift,
            ..*p
        }));
    }

    /// Adds the upright prism of a 2D shape of `kind`, at its kind's height and material.
    fn extrude(
        &mut self,
        kind: ShapeKind,
        outline: &[Point2],
        materials: &Materials,
        heights: &Heights,
    ) {
        let (z1, m) = match kind {
            ShapeKind::Wall => (heights.wall_m, materials.wall),
            ShapeKind::Frame => (heights.door_m + 0.05, materials.frame),
            ShapeKind::Leaf => (heights.door_m, materials.leaf),
            ShapeKind::Obstacle => (heights.obstacle_m, materials.obstacle),
            ShapeKind::ObstacleOfHeight(h) => (h, materials.obstacle),
        };
        self.prism(outline, 0.0, z1, m);
    }

    /// Closes the part formed by the indices added since index `first`.
    fn close_part(&mut self, first: usize, backdrop: bool) {
        let (mut min, mut max) = ([f32::MAX; 3], [f32::MIN; 3]);
        for &i in &self.indices[first..] {
            let p = self.vertices[i as usize].position;
            for k in 0..3 {
                min[k] = min[k].min(p[k]);
                max[k] = max[k].max(p[k]);
            }
        }
        if self.indices.len() > first {
            self.parts.push(Part {
                first: first as u32,
                count: (self.indices.len() - first) as u32,
                min,
                max,
                backdrop,
            });
        }
    }

    fn quad(&mut self, corners: [[f32; 3]; 4], normal: [f32; 3], m: Material) {
        let base = self.vertices.len() as u32;
        for position in corners {
            self.vertices.push(Vertex {
                position,
                normal,
                material: m.vertex_material(),
                colour: m.vertex_colour(),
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
        let first = self.indices.len();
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
                    material: m.vertex_material(),
                    colour: m.vertex_colour(),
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
        self.close_part(first, false);
    }

    /// Adds an axis-aligned horizontal rectangle at height `z` facing up or down.
    pub fn horizontal(&mut self, min: [f32; 2], max: [f32; 2], z: f32, up: bool, m: Material) {
        let c = [
            [min[0], min[1], z],
            [max[0], min[1], z],
            [max[0], max[1], z],
            [min[0], max[1], z],
        ];
        let first = self.indices.len();
        if up {
            self.quad(c, [0.0, 0.0, 1.0], m);
        } else {
            self.quad([c[0], c[3], c[2], c[1]], [0.0, 0.0, -1.0], m);
        }
        self.close_part(first, true);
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
/// and handles, `fixtures` add windows and stairs. It is [`build_static_mesh`] of the
/// shapes that are not leaves with [`build_moving_mesh`] of the leaves appended.
pub fn build_mesh(
    shapes: &[(ShapeKind, Vec<Point2>)],
    doors: &[(DoorEntry, f64)],
    fixtures: &Fixtures,
    materials: &Materials,
    heights: &Heights,
) -> Mesh {
    let (leaves, fixed): (Vec<_>, Vec<_>) = shapes
        .iter()
        .cloned()
        .partition(|(kind, _)| *kind == ShapeKind::Leaf);
    let entries: Vec<&DoorEntry> = doors.iter().map(|(d, _)| d).collect();
    let mut mesh = build_static_mesh(&fixed, &entries, fixtures, materials, heights);
    mesh.append(&build_moving_mesh(&leaves, doors, materials, heights));
    mesh
}

/// The moving part of a world's mesh: the `leaves` (outlines in the map at their current
/// angles) and the handles of `doors` at their opening angles.
pub fn build_moving_mesh(
    leaves: &[(ShapeKind, Vec<Point2>)],
    doors: &[(DoorEntry, f64)],
    materials: &Materials,
    heights: &Heights,
) -> Mesh {
    let mut mesh = Mesh::default();
    for (kind, outline) in leaves {
        mesh.extrude(*kind, outline, materials, heights);
    }
    for (door, angle) in doors {
        let g = &door.geometry;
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
            // The layer from `a` to `b` metres off the face at `y`, on this face's side.
            let outward = |y: f64, a: f64, b: f64| {
                if out > 0.0 {
                    (y + a, y + b)
                } else {
                    (y - b, y - a)
                }
            };
            // The lever runs from the pivot towards the hinge, 0.13 m long.
            let (v0, v1) = outward(face_y, 0.045, 0.065);
            mesh.prism(
                &rect(along - 0.13, along + 0.01, v0, v1),
                z - 0.011,
                z + 0.011,
                materials.handle,
            );
            // The neck from the rosette to the lever.
            let (n0, n1) = outward(face_y, 0.0, 0.045);
            mesh.prism(
                &rect(along - 0.01, along + 0.01, n0, n1),
                z - 0.01,
                z + 0.01,
                materials.handle,
            );
            // The key plate below, flush-ish with the face.
            let (p0, p1) = outward(face_y, 0.0, 0.006);
            mesh.prism(
                &rect(along - 0.02, along + 0.02, p0, p1),
                z - 0.2,
                z - 0.07,
                materials.handle,
            );
            // The keyslot: a dark slot 8 mm wide, 3 cm tall, centred under the pivot, on
            // the plate's outer face.
            let (k0, k1) = outward(if out > 0.0 { p1 } else { p0 }, 0.0, 0.001);
            mesh.prism(
                &rect(along - 0.004, along + 0.004, k0, k1),
                z - 0.165,
                z - 0.135,
                materials.keyslot,
            );
        }
    }
    mesh
}

/// The part of a world's mesh that does not move: `shapes` (walls, frames, obstacles;
/// leaves are drawn too if given), the doors' heads and the wall above them, windows,
/// stairs, and floor and ceiling spanning the shapes with a metre to spare.
pub fn build_static_mesh(
    shapes: &[(ShapeKind, Vec<Point2>)],
    doors: &[&DoorEntry],
    fixtures: &Fixtures,
    materials: &Materials,
    heights: &Heights,
) -> Mesh {
    let mut mesh = Mesh::default();
    let (mut min, mut max) = ([f32::MAX; 2], [f32::MIN; 2]);
    for (kind, outline) in shapes {
        mesh.extrude(*kind, outline, materials, heights);
        for p in outline {
            min = [min[0].min(p.x as f32), min[1].min(p.y as f32)];
            max = [max[0].max(p.x as f32), max[1].max(p.y as f32)];
        }
    }
    for door in doors {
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
    }
    for w in &fixtures.windows {
        let Some(n) = w.inward() else { continue };
        // The pane stands 5 mm in front of the wall face.
        let (a, b) = (w.a + n.scale(0.005), w.b + n.scale(0.005));
        let (a, b) = ([a.x as f32, a.y as f32], [b.x as f32, b.y as f32]);
        let first = mesh.indices.len();
        // Seen from the room b is on the left: b, a, a up, b up winds counter-clockwise.
        mesh.quad(
            [
                [b[0], b[1], w.sill_m],
                [a[0], a[1], w.sill_m],
                [a[0], a[1], w.head_m],
                [b[0], b[1], w.head_m],
            ],
            [n.x as f32, n.y as f32, 0.0],
            materials.window,
        );
        mesh.close_part(first, false);
    }
    for flight in &fixtures.stairs {
        for k in 0..flight.steps {
            // Step k as a solid block from the floor to its tread.
            let u0 = f64::from(k) * flight.run_m;
            mesh.prism(
                &flight.outline(u0, u0 + flight.run_m),
                0.0,
                (f64::from(k + 1) * flight.rise_m) as f32,
                materials.stairs,
            );
        }
        for p in flight.footprint() {
            min = [min[0].min(p.x as f32), min[1].min(p.y as f32)];
            max = [max[0].max(p.x as f32), max[1].max(p.y as f32)];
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

    #[test]
    fn a_colour_is_scaled_to_unit_luma_and_a_bad_one_is_named() {
        let mut m = Materials::default().leaf;
        let [r, g, b, _] = m.vertex_colour();
        assert!((luma([r, g, b]) - 1.0).abs() < 1e-6);
        // The hue is kept: the channels' ratios are the material's.
        assert!((g / r - m.colour[1] / m.colour[0]).abs() < 1e-6);
        m.colour = [0.0; 3];
        assert!(m.validate().unwrap_err().starts_with("colour must be"));
        m.colour = [1.2, 0.5, 0.5];
        let all = Materials {
            handle: m,
            ..Materials::default()
        };
        assert!(
            all.validate()
                .unwrap_err()
                .starts_with("handle.colour must be")
        );
    }
}

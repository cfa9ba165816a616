//! Seed 001 §3.2, scene prediction: the door frame as a wire-frame model of upright
//! edges with visibility ranges, projected into the image through the current pose
//! estimate and the nominal intrinsics.

use super::segments::ImageSegment;
use doorsim_msgs::image::Intrinsics;
use doorsim_msgs::{DoorEntry, Point2, Pose2, Pose3};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};

/// One upright edge of the door frame in the door frame (origin at the hinge, +x to the
/// lock, +y the baseline's left normal), with its visibility range: it shows from a
/// viewpoint on the outer side of at least one of its two faces (seed 001 §3.2 after
/// its ref. [6]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModelEdge {
    /// Floor position of the edge, door frame, metres.
    pub at_in_door: Point2,
    /// Outward normals of its two faces, door frame (unit).
    pub face_normals: [Point2; 2],
    /// The frame piece it is a corner of (index into [`FrameModel::pieces`]).
    pub piece: usize,
}

impl ModelEdge {
    /// Whether the edge shows from `viewer_in_door` (metres): self-occlusion only.
    pub fn visible_from(&self, viewer_in_door: Point2) -> bool {
        let to_viewer = viewer_in_door - self.at_in_door;
        self.face_normals.iter().any(|n| n.dot(to_viewer) > 0.0)
    }
}

/// The wire-frame model of one door: its frame's upright edges and the two edges of the
/// opening on each face (the "object" whose image width and centre the hypotheses give).
#[derive(Debug, Clone, PartialEq)]
pub struct FrameModel {
    /// Upright edges of the frame pieces (jambs, stops, casings), door frame.
    pub edges: Vec<ModelEdge>,
    /// The frame pieces' outlines (four corners each), door frame, metres: they hide
    /// each other's edges.
    pub pieces: Vec<[Point2; 4]>,
    /// Height of the edges, metres.
    pub height_m: f64,
    /// The opening's edges on the face towards −y of the door frame, `[hinge, lock]`,
    /// metres.
    pub opening_minus_y: [Point2; 2],
    /// The opening's edges on the face towards +y.
    pub opening_plus_y: [Point2; 2],
}

impl FrameModel {
    /// The model of `door` (from its database geometry), edges `height_m` tall.
    pub fn new(door: &DoorEntry, height_m: f64) -> Self {
        let door_from_map = door.map_from_door().inverse();
        let to_door = |p: Point2| door_from_map.transform_point(door.to_map(p));
        let rects = door.frame_rects();
        let mut edges = Vec::new();
        for (i, r) in rects.iter().enumerate() {
            for (x, nx) in [(r[0], -1.0), (r[1], 1.0)] {
                for (y, ny) in [(r[2], -1.0), (r[3], 1.0)] {
                    let covered = rects
                        .iter()
                        .enumerate()
                        .any(|(j, o)| j != i && inside(o, x, y));
                    if covered {
                        continue;
                    }
                    let at = Point2::new(x, y);
                    let normal = |d: Point2| to_door(at + d) - to_door(at);
                    edges.push(ModelEdge {
                        piece: i,
                        at_in_door: to_door(at),
                        face_normals: [normal(Point2::new(nx, 0.0)), normal(Point2::new(0.0, ny))],
                    });
                }
            }
        }
        let pieces = rects
            .iter()
            .map(|r| {
                [(r[0], r[2]), (r[1], r[2]), (r[1], r[3]), (r[0], r[3])]
                    .map(|(x, y)| to_door(Point2::new(x, y)))
            })
            .collect();
        let g = &door.geometry;
        let [out_l, out_r] = door.outside_edges_x();
        let inside_face = [
            to_door(Point2::new(0.0, g.frame_inside_y())),
            to_door(Point2::new(door.width(), g.frame_inside_y())),
        ];
        let outside_face = [
            to_door(Point2::new(out_l, g.frame_outside_y())),
            to_door(Point2::new(out_r, g.frame_outside_y())),
        ];
        let (opening_minus_y, opening_plus_y) = if inside_face[0].y > outside_face[0].y {
            (outside_face, inside_face)
        } else {
            (inside_face, outside_face)
        };
        Self {
            edges,
            pieces,
            height_m,
            opening_minus_y,
            opening_plus_y,
        }
    }

    /// Whether another frame piece stands between `viewer_in_door` and the edge.
    pub fn hidden(&self, edge: &ModelEdge, viewer_in_door: Point2) -> bool {
        self.pieces
            .iter()
            .enumerate()
            .filter(|(i, _)| *i != edge.piece)
            .any(|(_, outline)| crosses(viewer_in_door, edge.at_in_door, outline))
    }

    /// The opening's two edges on the face a viewer at `viewer_in_door` looks at, metres.
    pub fn opening_facing(&self, viewer_in_door: Point2) -> [Point2; 2] {
        if viewer_in_door.y < 0.0 {
            self.opening_minus_y
        } else {
            self.opening_plus_y
        }
    }
}

/// Whether the open segment `a`–`b` passes through the inside of the convex `outline`
/// (touching its boundary at `b`, the edge itself, does not count).
fn crosses(a: Point2, b: Point2, outline: &[Point2; 4]) -> bool {
    // Liang–Barsky against each side's inward half-plane, shrunk by a millimetre.
    const SHRINK_M: f64 = 1e-3;
    let d = b - a;
    let (mut t0, mut t1) = (0.0_f64, 1.0_f64);
    for k in 0..4 {
        let (p, q) = (outline[k], outline[(k + 1) % 4]);
        let side = q - p;
        let inward = Point2::new(-side.y, side.x)
            .normalized()
            .unwrap_or(Point2::new(0.0, 0.0));
        let orient = if (outline[(k + 2) % 4] - p).dot(inward) < 0.0 {
            -1.0
        } else {
            1.0
        };
        let n = inward.scale(orient);
        let num = (a - p).dot(n) - SHRINK_M;
        let den = d.dot(n);
        if den.abs() < 1e-15 {
            if num < 0.0 {
                return false;
            }
            continue;
        }
        let t = -num / den;
        if den > 0.0 {
            t0 = t0.max(t);
        } else {
            t1 = t1.min(t);
        }
        if t0 >= t1 {
            return false;
        }
    }
    t1 > t0 && t0 < 1.0 - 1e-9
}

/// Whether canonical point (x, y) lies in the closed rectangle `[x0, x1, y0, y1]`.
fn inside(r: &[f64; 4], x: f64, y: f64) -> bool {
    const EPS: f64 = 1e-9;
    x >= r[0] - EPS && x <= r[1] + EPS && y >= r[2] - EPS && y <= r[3] + EPS
}

/// Rigid 3D transform from a message pose.
pub fn isometry(p: &Pose3) -> Isometry3<f64> {
    let r = &p.rotation;
    let m = nalgebra::Matrix3::new(
        r[0][0], r[0][1], r[0][2], r[1][0], r[1][1], r[1][2], r[2][0], r[2][1], r[2][2],
    );
    let rotation = UnitQuaternion::from_matrix(&m);
    Isometry3::from_parts(Translation3::from(Vector3::from(p.translation_m)), rotation)
}

/// A planar pose as a rigid 3D transform about +z.
pub fn isometry_planar(p: Pose2) -> Isometry3<f64> {
    Isometry3::new(Vector3::new(p.x, p.y, 0.0), Vector3::new(0.0, 0.0, p.theta))
}

/// A predicted upright edge in the image.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PredictedEdge {
    /// Its image, clipped to the part in front of the camera, pixels.
    pub segment: ImageSegment,
    /// Its column at the principal row, pixels.
    pub u_px: f64,
    /// The model edge's floor point, door frame, metres.
    pub model_point_in_door: Point2,
    /// That floor point as the camera sees it; `None` where it lies behind the near
    /// clipping plane.
    pub floor: Option<FloorPoint>,
}

/// An upright edge's floor point in the optical frame, split into its part along the
/// floor and its part along the vertical (metres), with the focal length and principal
/// row that image it (pixels). A hypothesis that sees the door `s` times larger puts it
/// `1/s` times as far along the floor at the same height below the camera: the floor
/// point's row then follows from both parts, whatever the camera's tilt.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FloorPoint {
    /// Part along the floor plane, optical frame, metres.
    pub along_floor: Vector3<f64>,
    /// Part along the vertical (the camera's height above the floor), optical frame,
    /// metres.
    pub vertical: Vector3<f64>,
    /// `f_y`, pixels.
    pub fy_px: f64,
    /// `c_y`, pixels.
    pub cy_px: f64,
}

impl FloorPoint {
    /// The floor point of `point_in_optical` (metres) for a camera whose up direction in
    /// the optical frame is `up_in_optical` (unit).
    pub fn new(
        point_in_optical: Vector3<f64>,
        up_in_optical: Vector3<f64>,
        k: &Intrinsics,
    ) -> Self {
        let vertical = up_in_optical * point_in_optical.dot(&up_in_optical);
        Self {
            along_floor: point_in_optical - vertical,
            vertical,
            fy_px: k.fy,
            cy_px: k.cy,
        }
    }

    /// Its image row where a hypothesis scales the door's image by `scale`, pixels;
    /// `None` where it would lie behind the camera. Level, this is
    /// `c_y + scale·(v − c_y)`.
    pub fn row_at_scale(&self, scale: f64) -> Option<f64> {
        let p = self.along_floor + self.vertical * scale;
        (p.z > 1e-9).then(|| self.cy_px + self.fy_px * p.y / p.z)
    }
}

/// Where the world's verticals meet in the image: their vanishing point `K·up` in
/// homogeneous pixels (at infinity, `z = 0`, for a level camera). Seed 001's camera is
/// level, so the door's uprights are parallel in its image; tilted, they converge on
/// this point, and "near-parallel" (§3.3) is judged on each segment's lean from the
/// vertical through it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Verticals {
    /// The vanishing point, homogeneous pixels.
    pub vanishing_point: Vector3<f64>,
}

impl Verticals {
    /// A level camera's: straight down the image.
    pub const LEVEL: Self = Self {
        vanishing_point: Vector3::new(0.0, 1.0, 0.0),
    };

    /// The verticals of a camera whose up direction in the optical frame is
    /// `up_in_optical`.
    pub fn new(up_in_optical: Vector3<f64>, k: &Intrinsics) -> Self {
        let u = up_in_optical;
        Self {
            vanishing_point: Vector3::new(k.fx * u.x + k.cx * u.z, k.fy * u.y + k.cy * u.z, u.z),
        }
    }

    /// The tilt of the world's vertical through pixel `p` (radians, as
    /// [`ImageSegment::tilt_rad`]).
    pub fn tilt_at_rad(&self, p: [f64; 2]) -> f64 {
        let vp = self.vanishing_point;
        let (du, dv) = (vp.x - p[0] * vp.z, vp.y - p[1] * vp.z);
        // Pointing down the image.
        let (du, dv) = if dv < 0.0 { (-du, -dv) } else { (du, dv) };
        du.atan2(dv)
    }

    /// How far `s` leans from the world's vertical through its middle, radians.
    pub fn lean_rad(&self, s: &ImageSegment) -> f64 {
        let mid = [
            0.5 * (s.top[0] + s.bottom[0]),
            0.5 * (s.top[1] + s.bottom[1]),
        ];
        s.tilt_rad() - self.tilt_at_rad(mid)
    }
}

/// The predicted view of the door (seed 001 §3.2).
#[derive(Debug, Clone, PartialEq)]
pub struct Prediction {
    /// Visible, in-cone upright edges.
    pub edges: Vec<PredictedEdge>,
    /// The object (the opening on the facing side): its image centre and width at the
    /// principal row, pixels (`x_obj^pred`, `w_obj^pred`).
    pub object_u_px: f64,
    /// `w_obj^pred`, pixels.
    pub object_w_px: f64,
    /// The viewer in the door frame, metres.
    pub camera_in_door: Point2,
    /// Heading of the optical axis in the door frame, radians.
    pub camera_heading_in_door_rad: f64,
    /// Where the world's verticals meet in the image.
    pub verticals: Verticals,
}

/// Nearest depth a predicted edge is kept to, metres.
const NEAR_M: f64 = 0.1;

/// Predicts the view of `model` from a camera at `door_from_optical`, with the sensor
/// cone widened by `cone_margin_px` on both sides (seed 001 §3.2: wider closer to the
/// door, where a pose error moves the image more). `None` when the object is behind the
/// camera.
pub fn predict(
    model: &FrameModel,
    door_from_optical: &Isometry3<f64>,
    k: &Intrinsics,
    cone_margin_px: f64,
) -> Option<Prediction> {
    let optical_from_door = door_from_optical.inverse();
    let cam = door_from_optical.translation.vector;
    let camera_in_door = Point2::new(cam.x, cam.y);
    let axis = door_from_optical.rotation * Vector3::z();
    let row_z = cam.z;
    let project_u = |p: Point2| {
        let q = optical_from_door * Point3::new(p.x, p.y, row_z);
        (q.z > NEAR_M).then(|| k.fx * q.x / q.z + k.cx)
    };
    let [a, b] = model.opening_facing(camera_in_door);
    let (ua, ub) = (project_u(a)?, project_u(b)?);
    let in_cone = |u: f64| u > -cone_margin_px && u < k.width as f64 + cone_margin_px;
    let up_in_optical = optical_from_door.rotation * Vector3::z();
    let mut edges = Vec::new();
    for e in model
        .edges
        .iter()
        .filter(|e| e.visible_from(camera_in_door) && !model.hidden(e, camera_in_door))
    {
        let Some(p) = project_edge(e, model.height_m, &optical_from_door, up_in_optical, k)
            .filter(|p| in_cone(p.u_px))
        else {
            continue;
        };
        edges.push(p);
    }
    Some(Prediction {
        edges,
        object_u_px: 0.5 * (ua + ub),
        object_w_px: (ub - ua).abs(),
        camera_in_door,
        camera_heading_in_door_rad: axis.y.atan2(axis.x),
        verticals: Verticals::new(up_in_optical, k),
    })
}

/// The image of one upright edge, clipped to depths beyond [`NEAR_M`].
fn project_edge(
    e: &ModelEdge,
    height_m: f64,
    optical_from_door: &Isometry3<f64>,
    up_in_optical: Vector3<f64>,
    k: &Intrinsics,
) -> Option<PredictedEdge> {
    let lo = optical_from_door * Point3::new(e.at_in_door.x, e.at_in_door.y, 0.0);
    let hi = optical_from_door * Point3::new(e.at_in_door.x, e.at_in_door.y, height_m);
    let clip = |p: Point3<f64>, q: Point3<f64>| {
        if p.z >= NEAR_M {
            Some(p)
        } else if q.z > NEAR_M {
            let t = (NEAR_M - p.z) / (q.z - p.z);
            Some(p + (q - p) * t)
        } else {
            None
        }
    };
    let (p, q) = (clip(lo, hi)?, clip(hi, lo)?);
    let uv = |p: Point3<f64>| [k.fx * p.x / p.z + k.cx, k.fy * p.y / p.z + k.cy];
    let segment = ImageSegment::new(uv(p), uv(q));
    Some(PredictedEdge {
        segment,
        u_px: segment.u_at(k.cy),
        model_point_in_door: e.at_in_door,
        floor: (lo.z >= NEAR_M).then(|| FloorPoint::new(lo.coords, up_in_optical, k)),
    })
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use doorsim_msgs::{DoorGeometry, OpeningDirection};

    pub(crate) fn door() -> DoorEntry {
        DoorEntry {
            id: "d".into(),
            hinge: Point2::new(-0.43, 0.0),
            lock: Point2::new(0.43, 0.0),
            direction: OpeningDirection::Right,
            geometry: DoorGeometry {
                width_inside: 0.845,
                width_outside: 0.805,
                hinge_offset: 0.008,
                depth_inside: 0.005,
                depth_outside: 0.025,
                leaf_thickness: 0.04,
                jamb_width: 0.045,
                casing_width: 0.07,
                casing_thickness: 0.015,
                frame_wall_gap: 0.0,
                handle_offset: 0.06,
                handle_height: 1.05,
            },
        }
    }

    /// A level camera 1.2 m up at `at` (door frame) looking along `heading`.
    pub(crate) fn door_from_optical(at: Point2, heading: f64) -> Isometry3<f64> {
        // Optical z forward, x right, y down from base x forward, y left, z up.
        let base_from_optical = Pose3 {
            rotation: [[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]],
            translation_m: [0.0, 0.0, 1.2],
        };
        isometry_planar(Pose2::new(at.x, at.y, heading)) * isometry(&base_from_optical)
    }

    #[test]
    fn a_camera_on_the_door_axis_sees_the_opening_centred_and_as_wide_as_the_pinhole_says() {
        let door = door();
        let model = FrameModel::new(&door, 2.05);
        let k = Intrinsics::LENS_6MM;
        // Door frame: hinge at the origin, lock at x = 0.86. The outside face is at
        // y = -0.065; the stops narrow the opening to 0.805 m. The camera stands 3 m
        // before the opening's centre, facing +y.
        let [a, b] = model.opening_minus_y;
        let centre_x = 0.5 * (a.x + b.x);
        let cam = door_from_optical(Point2::new(centre_x, -3.0), std::f64::consts::FRAC_PI_2);
        let p = predict(&model, &cam, &k, 0.0).unwrap();
        assert!((b.x - a.x - 0.805).abs() < 1e-9, "{a:?} {b:?}");
        let depth = 3.0 - 0.065;
        assert!(
            (p.object_w_px - k.fx * 0.805 / depth).abs() < 1e-6,
            "{}",
            p.object_w_px
        );
        assert!((p.object_u_px - k.cx).abs() < 1e-6);
        assert!(p.edges.len() >= 6, "{:?}", p.edges);
        assert!(p.edges.iter().all(|e| e.segment.tilt_rad().abs() < 1e-9));
    }

    #[test]
    fn the_inner_faces_of_the_jambs_hide_from_a_viewer_straight_in_front() {
        let model = FrameModel::new(&door(), 2.05);
        // The hinge jamb's far corner, seen through the opening from its own side, hides.
        let far_hinge = model
            .edges
            .iter()
            .find(|e| (e.at_in_door.x - 0.0).abs() < 1e-9 && e.at_in_door.y > 0.0)
            .unwrap();
        assert!(!far_hinge.visible_from(Point2::new(-1.0, -3.0)));
        assert!(far_hinge.visible_from(Point2::new(1.0, -3.0)));
    }

    #[test]
    fn the_stop_hides_the_far_corner_of_its_jamb_unless_seen_across_the_opening() {
        let model = FrameModel::new(&door(), 2.05);
        let far_hinge = model
            .edges
            .iter()
            .find(|e| e.at_in_door.x.abs() < 1e-9 && e.at_in_door.y > 0.0)
            .unwrap();
        // From 3 m straight ahead the stop (2.8 cm into the opening) is in the way; from
        // a metre away on the lock side the line of sight passes beside it.
        assert!(model.hidden(far_hinge, Point2::new(0.43, -3.0)));
        assert!(!model.hidden(far_hinge, Point2::new(1.0, -1.0)));
    }

    #[test]
    fn a_tilted_camera_puts_the_floor_point_of_a_nearer_or_further_door_where_the_pinhole_does() {
        // 12° down: the floor point's row is not c_y + s·(v − c_y) any more.
        let tilt = 12f64.to_radians();
        let level = door_from_optical(Point2::new(0.43, -3.0), std::f64::consts::FRAC_PI_2);
        let cam = level * nalgebra::UnitQuaternion::from_axis_angle(&Vector3::x_axis(), -tilt);
        let optical_from_door = cam.inverse();
        let k = Intrinsics::LENS_6MM;
        let row = |p: Point3<f64>| {
            let q = optical_from_door * p;
            k.cy + k.fy * q.y / q.z
        };
        let hinge = Point3::new(0.0, 0.0, 0.0);
        let up = optical_from_door.rotation * Vector3::z();
        let floor = FloorPoint::new((optical_from_door * hinge).coords, up, &k);
        assert!((floor.row_at_scale(1.0).unwrap() - row(hinge)).abs() < 1e-9);
        // Seen 1.25 times larger, the hinge stands at 0.8 of its distance along the floor.
        for scale in [0.8, 1.25] {
            let camera = Point3::new(0.43, -3.0, 0.0);
            let moved = camera + (hinge - camera) / scale;
            let expected = row(moved);
            let got = floor.row_at_scale(scale).unwrap();
            assert!(
                (got - expected).abs() < 1e-6,
                "{scale}: {got} vs {expected}"
            );
            // The level formula would be off by pixels.
            let level_rule = k.cy + scale * (row(hinge) - k.cy);
            assert!(
                (level_rule - expected).abs() > 3.0,
                "{level_rule} vs {expected}"
            );
        }
    }

    #[test]
    fn a_tilted_camera_sees_the_uprights_converge_and_each_one_lean_nothing_from_its_vertical() {
        let level = door_from_optical(Point2::new(0.43, -1.6), std::f64::consts::FRAC_PI_2);
        let tilt = 12f64.to_radians();
        let cam = level * nalgebra::UnitQuaternion::from_axis_angle(&Vector3::x_axis(), -tilt);
        let k = Intrinsics::LENS_6MM;
        let p = predict(&FrameModel::new(&door(), 2.05), &cam, &k, 0.0).unwrap();
        let tilts: Vec<f64> = p.edges.iter().map(|e| e.segment.tilt_rad()).collect();
        let spread = tilts.iter().fold(0.0_f64, |m, t| m.max(*t))
            - tilts.iter().fold(0.0_f64, |m, t| m.min(*t));
        assert!(spread > 3f64.to_radians(), "{tilts:?}");
        for e in &p.edges {
            assert!(p.verticals.lean_rad(&e.segment).abs() < 1e-6, "{e:?}");
        }
        // Level, the verticals are the image's.
        let seg = ImageSegment::new([100.0, 0.0], [110.0, 100.0]);
        assert!((Verticals::LEVEL.lean_rad(&seg) - seg.tilt_rad()).abs() < 1e-12);
    }
}

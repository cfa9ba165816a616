//! Seed 003 on ray-cast depth images of boxes: a sensor 0.45 m above the floor looking
//! level at a wall 1.5 m ahead with a door opening, or at a flight of stairs.

use super::*;
use crate::rgbd::planes::angle_between;
use doorsim_msgs::image::Intrinsics;

/// The sensor's height above the floor, metres.
pub(super) const H: f64 = 0.45;

/// A box in the levelled sensor frame (x right, y down, z forward): centre, half-sizes
/// and yaw about the vertical (y) axis.
#[derive(Clone, Copy)]
pub(super) struct Box3 {
    centre: [f64; 3],
    half: [f64; 3],
    yaw_rad: f64,
}

impl Box3 {
    /// The box spanning `x`, `y`, `z` (levelled frame).
    pub(super) fn span(x: [f64; 2], y: [f64; 2], z: [f64; 2]) -> Self {
        Self {
            centre: [
                0.5 * (x[0] + x[1]),
                0.5 * (y[0] + y[1]),
                0.5 * (z[0] + z[1]),
            ],
            half: [
                0.5 * (x[1] - x[0]),
                0.5 * (y[1] - y[0]),
                0.5 * (z[1] - z[0]),
            ],
            yaw_rad: 0.0,
        }
    }

    /// The box as a base at `base_pose` sees it (the pose in the base frame the box was
    /// placed from: x forward, y left, metres and radians).
    pub(super) fn seen_from(&self, base_pose: doorsim_msgs::Pose2) -> Self {
        let in_base = doorsim_msgs::Point2::new(self.centre[2], -self.centre[0]);
        let local = base_pose.inverse().transform_point(in_base);
        Self {
            centre: [-local.y, self.centre[1], local.x],
            half: self.half,
            yaw_rad: self.yaw_rad + base_pose.theta,
        }
    }

    /// Distance along unit-z-scaled ray `d` from the origin to the box, if hit.
    fn hit(&self, d: [f64; 3]) -> Option<f64> {
        let (s, c) = self.yaw_rad.sin_cos();
        // Into the box frame: rotate by −yaw about y.
        let to_box = |v: [f64; 3]| [c * v[0] - s * v[2], v[1], s * v[0] + c * v[2]];
        let o = to_box([-self.centre[0], -self.centre[1], -self.centre[2]]);
        let d = to_box(d);
        let (mut t0, mut t1) = (0.0f64, f64::INFINITY);
        for k in 0..3 {
            if d[k].abs() < 1e-12 {
                if o[k].abs() > self.half[k] {
                    return None;
                }
                continue;
            }
            let (a, b) = ((-self.half[k] - o[k]) / d[k], (self.half[k] - o[k]) / d[k]);
            t0 = t0.max(a.min(b));
            t1 = t1.min(a.max(b));
        }
        (t0 <= t1 && t0 > 0.0).then_some(t0)
    }
}

/// The depth image of `boxes` from a level sensor at the origin (Kinect intrinsics).
pub(super) fn depth_of(boxes: &[Box3]) -> DepthImage {
    let k = Intrinsics::KINECT_V1;
    let mut depth_m = Vec::with_capacity((k.width * k.height) as usize);
    for v in 0..k.height {
        for u in 0..k.width {
            let d = k.ray(f64::from(u), f64::from(v));
            let t = boxes
                .iter()
                .filter_map(|b| b.hit(d))
                .fold(f64::INFINITY, f64::min);
            // t is the depth along z, since the ray has unit z.
            depth_m.push(if t.is_finite() { t as f32 } else { 0.0 });
        }
    }
    DepthImage {
        stamp_s: 0.0,
        intrinsics: k,
        depth_m,
    }
}

/// The optical frame of a camera looking along the base's +x, 0.45 m up.
pub(super) fn mount() -> Pose3 {
    Pose3 {
        rotation: [[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]],
        translation_m: [0.0, 0.0, H],
    }
}

/// The floor, and a 20 cm wall whose face is 1.5 m ahead with an opening of `width`
/// centred on x = 0, 2.1 m high.
pub(super) fn wall_with_opening(width: f64) -> Vec<Box3> {
    let top = H - 2.1;
    vec![
        Box3::span([-4.0, 4.0], [H, H + 0.1], [0.0, 8.0]),
        Box3::span([-4.0, -0.5 * width], [H - 2.6, H], [1.5, 1.7]),
        Box3::span([0.5 * width, 4.0], [H - 2.6, H], [1.5, 1.7]),
        Box3::span([-0.5 * width, 0.5 * width], [H - 2.6, top], [1.5, 1.7]),
    ]
}

/// A leaf hinged at the right jamb's back edge, turned `angle_deg` away from the sensor.
pub(super) fn leaf(width: f64, angle_deg: f64) -> Box3 {
    let a = angle_deg.to_radians();
    let (hx, hz) = (0.5 * width, 1.7);
    // The leaf runs from the hinge towards −x when closed; turned, it swings into +z.
    let centre = [
        hx - 0.5 * width * a.cos(),
        H - 1.05,
        hz - 0.02 + 0.5 * width * a.sin(),
    ];
    Box3 {
        centre,
        half: [0.5 * width, 1.05, 0.02],
        yaw_rad: -a,
    }
}

/// The floor and five steps of 0.2 m rise and 0.3 m run, 1.2 m wide, the first riser
/// 1.2 m ahead.
pub(super) fn stairs() -> Vec<Box3> {
    let mut boxes = vec![Box3::span([-4.0, 4.0], [H, H + 0.1], [0.0, 8.0])];
    for k in 0..5 {
        let top = H - 0.2 * f64::from(k + 1);
        boxes.push(Box3::span(
            [-0.6, 0.6],
            [top, H],
            [1.2 + 0.3 * f64::from(k), 3.0],
        ));
    }
    boxes
}

fn recognised(boxes: &[Box3]) -> RgbdResult {
    recognise_depth(&depth_of(boxes), &mount(), &RgbdConfig::default())
}

#[test]
fn the_narrow_down_filter_keeps_table_1s_box_and_levels_a_tilted_sensor() {
    let ndf = NarrowDownFilter::default();
    assert!(ndf.contains([0.5, -0.55, 3.0]) && ndf.contains([-0.6, 0.2, 1.0]));
    assert!(!ndf.contains([0.7, 0.0, 1.0]) && !ndf.contains([0.0, 0.25, 1.0]));
    assert!(!ndf.contains([0.0, -0.65, 1.0]));
    // Tilted 10° down: a point straight ahead along the optical axis is below the level.
    let t = 10f64.to_radians();
    let (s, c) = t.sin_cos();
    let tilted = Pose3 {
        // Columns: optical x, y, z in the base frame.
        rotation: [[0.0, -s, c], [-1.0, 0.0, 0.0], [0.0, -c, -s]],
        translation_m: [0.0, 0.0, H],
    };
    let r = levelled_from_optical(&tilted);
    let ahead = [0, 1, 2].map(|i| r[i][2]);
    assert!(
        (ahead[1] - s).abs() < 1e-12 && (ahead[2] - c).abs() < 1e-12,
        "{ahead:?}"
    );
}

#[test]
fn ransac_finds_the_wall_and_the_leaf_and_a_chair_does_not_make_a_door() {
    let mut boxes = wall_with_opening(0.9);
    boxes.push(leaf(0.9, 0.0));
    // A chair-sized box before the wall, mostly outside the filter's box.
    boxes.push(Box3::span([-1.2, -0.5], [H - 0.45, H], [1.0, 1.3]));
    let r = recognised(&boxes);
    let at = |depth: f64| {
        r.planes
            .iter()
            .any(|p| p.is_vertical() && (p.d + depth).abs() < 0.01 && p.normal[2] < -0.99)
    };
    // The wall's face and the closed leaf 16 cm behind it (the leaf fills more of the
    // filter's 1.2 m wide box, so it comes first).
    assert!(at(1.5) && at(1.66), "{} planes", r.planes.len());
    assert!((-r.planes[0].d - 1.66).abs() < 0.01);
    // The chair's face may be a plane, but no door edge: the closed door is still found.
    assert_eq!(r.recognition.landmark, Some(Landmark::ClosedDoor));
    let [x, z] = r.recognition.centroid_m.unwrap();
    assert!(x.abs() < 0.01 && (z - 1.5).abs() < 0.02, "{x} {z}");
}

#[test]
fn edge_points_come_from_the_jambs_not_from_the_filters_box() {
    let r = recognised(&wall_with_opening(0.9));
    assert!(!r.edges.is_empty());
    for e in &r.edges {
        // Every edge point is at a jamb: the wall's face or its reveal (20 cm deep).
        assert!((e.p[0].abs() - 0.45).abs() < 0.03, "{:?}", e.p);
        assert!((1.47..1.73).contains(&e.p[2]), "{:?}", e.p);
    }
}

#[test]
fn a_crease_needs_normals_more_than_45_degrees_apart() {
    // The reveals (planes at 90° to the wall) meet the wall's face in creases at the
    // jambs' front corners.
    let r = recognised(&wall_with_opening(0.9));
    let creases: Vec<[f64; 3]> = r
        .edges
        .iter()
        .filter(|e| e.kind == EdgeKind::Crease)
        .map(|e| e.p)
        .collect();
    assert!(creases.len() > 20, "{} creases", creases.len());
    for p in &creases {
        assert!(
            (p[0].abs() - 0.45).abs() < 0.03 && (p[2] - 1.5).abs() < 0.04,
            "{p:?}"
        );
    }
    // With the crease angle raised past 90° there are none.
    let config = RgbdConfig {
        edges: EdgeConfig {
            crease_deg: 91.0,
            ..EdgeConfig::default()
        },
        ..RgbdConfig::default()
    };
    let r = recognise_depth(&depth_of(&wall_with_opening(0.9)), &mount(), &config);
    assert!(r.edges.iter().all(|e| e.kind != EdgeKind::Crease));
}

#[test]
fn a_closed_semi_open_and_open_door_and_stairs_are_told_apart_with_their_centroids() {
    let cases = [
        (0.0, Landmark::ClosedDoor),
        (40.0, Landmark::SemiOpenDoor),
        (90.0, Landmark::OpenDoor),
    ];
    for (angle, class) in cases {
        let mut boxes = wall_with_opening(0.9);
        boxes.push(leaf(0.86, angle));
        let r = recognised(&boxes);
        let rec = &r.recognition;
        assert_eq!(rec.landmark, Some(class), "{angle}°: {:#?}", rec.clusters);
        let [x, z] = rec.centroid_m.unwrap();
        assert!(
            x.abs() < 0.01 && (z - 1.5).abs() < 0.02,
            "{angle}°: {x} {z}"
        );
    }
    let r = recognised(&stairs());
    assert_eq!(
        r.recognition.landmark,
        Some(Landmark::Stairs),
        "{:?}",
        r.recognition.clusters
    );
}

#[test]
fn a_blank_wall_is_no_landmark() {
    let r = recognised(&[Box3::span([-4.0, 4.0], [H - 2.6, H], [1.5, 1.7])]);
    assert_eq!(r.recognition.landmark, None);
    assert!(r.edges.is_empty());
}

/// The floor and a 20 cm wall 1.5 m ahead whose opening runs from `left` to `right` (x),
/// each jamb with a stop: a 5 cm strip parallel to the wall 10 cm behind its face.
fn wall_with_stopped_opening(left: f64, right: f64) -> Vec<Box3> {
    let mut boxes = vec![
        Box3::span([-4.0, 4.0], [H, H + 0.1], [0.0, 8.0]),
        Box3::span([-4.0, left], [H - 2.6, H], [1.5, 1.7]),
        Box3::span([right, 4.0], [H - 2.6, H], [1.5, 1.7]),
        Box3::span([left, right], [H - 2.6, H - 2.1], [1.5, 1.7]),
    ];
    boxes.push(Box3::span([left, left + 0.05], [H - 2.1, H], [1.6, 1.7]));
    boxes.push(Box3::span([right - 0.05, right], [H - 2.1, H], [1.6, 1.7]));
    boxes
}

#[test]
fn regression_a_plane_ran_diagonally_through_a_jambs_face_reveal_and_stop() {
    // Each jamb is an L of two narrow strips (the 10 cm reveal, the 5 cm stop): within a
    // 2 cm band by distance alone, one plane 20–45° off both could take the L.
    let r = recognised(&wall_with_stopped_opening(-0.45, 0.45));
    let wall = [0.0, 0.0, -1.0];
    for p in r.planes.iter().filter(|p| p.is_vertical()) {
        let off = angle_between(p.normal, wall).to_degrees();
        let xs: Vec<f64> = p
            .inliers
            .iter()
            .map(|&i| r.cloud.cells[i].point().unwrap()[0])
            .collect();
        let zs: Vec<f64> = p
            .inliers
            .iter()
            .map(|&i| r.cloud.cells[i].point().unwrap()[2])
            .collect();
        eprintln!(
            "DBG {:?} {} x {:?} z {:?}",
            p.normal,
            p.d,
            xs.iter().copied().fold(f64::INFINITY, f64::min)
                ..xs.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            zs.iter().copied().fold(f64::INFINITY, f64::min)
                ..zs.iter().copied().fold(f64::NEG_INFINITY, f64::max)
        );
        assert!(
            !(10.0..80.0).contains(&off),
            "a plane {off:.0}° off the wall with {} inliers",
            p.inliers.len()
        );
    }
    assert_eq!(r.recognition.landmark, Some(Landmark::OpenDoor));
    let [x, z] = r.recognition.centroid_m.unwrap();
    assert!(x.abs() < 0.01 && (z - 1.5).abs() < 0.02, "{x} {z}");
}

#[test]
fn a_closed_door_whose_far_jamb_lies_beyond_the_box_is_still_a_door() {
    // Jambs at x = −0.45 and +0.65 (1.10 m): Table 1's box ends at +0.6, inside the opening.
    let (left, right) = (-0.45, 0.65);
    let mut boxes = wall_with_opening(0.0);
    boxes.truncate(1);
    boxes.extend([
        Box3::span([-4.0, left], [H - 2.6, H], [1.5, 1.7]),
        Box3::span([right, 4.0], [H - 2.6, H], [1.5, 1.7]),
        Box3::span([left, right], [H - 2.6, H - 2.1], [1.5, 1.7]),
        // The closed leaf 12 cm behind the wall's face.
        Box3::span([left, right], [H - 2.1, H], [1.62, 1.66]),
    ]);
    let r = recognised(&boxes);
    let door = r.recognition.door.expect("a door");
    assert_eq!(r.recognition.landmark, Some(Landmark::ClosedDoor));
    assert!(door.cut.is_some());
    // The width is taken as the middle of the 1.05–1.15 m it can have: 1.10 m.
    let [x, z] = door.centroid_m;
    let true_x = 0.5 * (left + right);
    assert!(
        (x - true_x).abs() < 0.03 && (z - 1.5).abs() < 0.02,
        "{x} {z}"
    );
    // With both jambs in the box, the two-jamb door is found, not a cut one.
    let r = recognised(&wall_with_stopped_opening(-0.45, 0.45));
    assert!(r.recognition.door.unwrap().cut.is_none());
}

#[test]
fn grid_normals_follow_each_surface_and_skip_depth_steps() {
    let r = recognised(&wall_with_opening(0.9));
    let normals = normals::grid_normals(&r.cloud, [2, 4], 0.04);
    let mut wall = 0;
    for (i, n) in normals.iter().enumerate() {
        let (Some(n), Some(p)) = (n, r.cloud.cells[i].point()) else {
            continue;
        };
        // Well inside the wall's face (away from the jambs): the face's normal.
        if (p[2] - 1.5).abs() < 0.01 && p[0].abs() > 0.52 {
            assert!(n[2] < -0.999, "{n:?} at {p:?}");
            wall += 1;
        }
    }
    assert!(wall > 500, "{wall} wall cells");
}

#[test]
fn the_closed_form_normal_matches_the_iterative_fit() {
    // Points on tilted planes with small off-plane scatter, and a corner's two faces.
    let sets: Vec<Vec<[f64; 3]>> = vec![
        (0..45)
            .map(|i| {
                let (u, v) = (f64::from(i % 5) * 0.01, f64::from(i / 5) * 0.01);
                let e = 0.001 * (f64::from(i) * 1.7).sin();
                [u, v, 1.5 + 0.3 * u - 0.1 * v + e]
            })
            .collect(),
        (0..40)
            .map(|i| {
                let t = f64::from(i % 10) * 0.01;
                let h = f64::from(i / 10) * 0.05;
                if i % 2 == 0 {
                    [t, h, 1.5]
                } else {
                    [0.0, h, 1.5 + t]
                }
            })
            .collect(),
    ];
    for pts in sets {
        let (n_ref, _) = planes::fit_plane(pts.iter().copied()).unwrap();
        let k = pts.len() as f64;
        let mean = [0, 1, 2].map(|a| pts.iter().map(|p| p[a]).sum::<f64>() / k);
        let cov = [0, 1, 2].map(|a| {
            [0, 1, 2].map(|b| {
                pts.iter()
                    .map(|p| (p[a] - mean[a]) * (p[b] - mean[b]))
                    .sum::<f64>()
                    / k
            })
        });
        let (n, curv) = planes::smallest_eigenvector(cov).unwrap();
        let eig = nalgebra::SymmetricEigen::new(nalgebra::Matrix3::from_fn(|a, b| cov[a][b]));
        let curv_ref = eig.eigenvalues.min().max(0.0) / eig.eigenvalues.sum();
        let c = (n[0] * n_ref[0] + n[1] * n_ref[1] + n[2] * n_ref[2]).abs();
        assert!(c > 1.0 - 1e-9, "{n:?} vs {n_ref:?}");
        assert!((curv - curv_ref).abs() < 1e-9, "{curv} vs {curv_ref}");
    }
}

#[test]
fn a_wall_ending_before_a_farther_surface_outside_the_box_is_an_occluding_edge() {
    // A wall's face 1.2 m ahead ends at x = −0.45 (too thin for its end to show); past its edge the sensor sees a
    // wall 3 m ahead, where the rays have left Table 1's box (x < −0.6). The edge is the
    // wall's, not the box's.
    let boxes = vec![
        Box3::span([-4.0, 4.0], [H, H + 0.1], [0.0, 8.0]),
        Box3::span([-4.0, -0.45], [H - 2.6, H], [1.2, 1.201]),
        Box3::span([-4.0, 4.0], [H - 2.6, H], [3.0, 3.2]),
    ];
    let r = recognised(&boxes);
    let at_edge = r
        .edges
        .iter()
        .filter(|e| e.kind == EdgeKind::Occluding && (e.p[0] + 0.45).abs() < 0.03)
        .count();
    assert!(
        at_edge > 20,
        "{at_edge} occluding edge points at the wall's end"
    );
}

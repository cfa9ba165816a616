//! Unit tests of the recognition stage on synthetic planes, clusters and clouds.

use super::*;

/// Points on a vertical plane through `from`–`to` (x, z), 0.6 m tall, 12 × 10.
fn strip(from: [f64; 2], to: [f64; 2]) -> Vec<[f64; 3]> {
    (0..12)
        .flat_map(|i| {
            let t = f64::from(i) / 11.0;
            let (x, z) = (
                from[0] + t * (to[0] - from[0]),
                from[1] + t * (to[1] - from[1]),
            );
            (0..10).map(move |k| [x, -0.5 + 0.07 * f64::from(k), z])
        })
        .collect()
}

/// The plane through `strip(from, to)`, facing the sensor.
fn plane_of(from: [f64; 2], to: [f64; 2], first: usize) -> Plane {
    let along = [to[0] - from[0], to[1] - from[1]];
    let n = along[0].hypot(along[1]);
    let mut normal = [along[1] / n, 0.0, -along[0] / n];
    let mut d = normal[0] * from[0] + normal[2] * from[1];
    if d > 0.0 {
        normal = normal.map(|v| -v);
        d = -d;
    }
    Plane {
        normal,
        d,
        inliers: (first..first + 120).collect(),
    }
}

/// A wall facing the sensor at depth `z_m`, metres, with no inliers.
fn facing_wall(z_m: f64) -> Plane {
    Plane {
        normal: [0.0, 0.0, -1.0],
        d: -z_m,
        inliers: Vec::new(),
    }
}

#[test]
fn regression_a_jambs_reveal_fitted_askew_made_an_open_door_semi_open() {
    let (a, b) = ([-0.4, 1.5], [0.4, 1.5]);
    let wall = facing_wall(1.5);
    // A reveal's narrow strip at the lock-side jamb, fitted 40° off the wall.
    let reveal = ([0.30, 1.56], [0.36, 1.63]);
    // A leaf at 40° from the hinge at b, across the opening.
    let leaf = ([0.4, 1.5], [0.4 - 0.7 * 0.766, 1.5 + 0.7 * 0.643]);
    let mut points = strip(reveal.0, reveal.1);
    points.extend(strip(leaf.0, leaf.1));
    let point = |i: usize| points[i];
    let view = View {
        cloud_point: &point,
        box_x_m: [-0.6, 0.6],
    };
    let askew = [wall.clone(), plane_of(reveal.0, reveal.1, 0)];
    let state = door_state(&askew, 0, &[], a, b, &view);
    assert_eq!(state.0, Landmark::OpenDoor);
    let swung = [wall, plane_of(leaf.0, leaf.1, 120)];
    let (state, angle) = door_state(&swung, 0, &[], a, b, &view);
    assert_eq!(state, Landmark::SemiOpenDoor);
    assert!(
        angle.is_some_and(|a| (a.to_degrees() - 40.0).abs() < 1.0),
        "{angle:?}"
    );
}

#[test]
fn regression_an_open_leaf_seen_edge_on_in_line_with_a_reveal_made_a_closed_door() {
    // The hinge jamb's reveal (13 cm, the wall's depth) and the leaf swung to 90° run
    // in one line; its dots are the reveal's back corner and the leaf's free edge, a
    // door's width apart.
    let (a, b) = ([0.45, 2.9], [0.45, 1.78]);
    let reveal = ([0.45, 1.78], [0.45, 1.65]);
    let points = strip(reveal.0, reveal.1);
    let point = |i: usize| points[i];
    let view = View {
        cloud_point: &point,
        box_x_m: [-0.6, 0.6],
    };
    assert!(!runs_on_beside(
        &plane_of(reveal.0, reveal.1, 0),
        a,
        b,
        &view
    ));
}

#[test]
fn a_doors_wall_runs_on_beside_a_jamb_or_the_box_leaves_no_room_to_tell() {
    let (a, b) = ([-0.45, 1.5], [0.45, 1.5]);
    let beside = ([0.45, 1.5], [0.9, 1.5]);
    let points = strip(beside.0, beside.1);
    let point = |i: usize| points[i];
    let wall = plane_of(beside.0, beside.1, 0);
    let wide = View {
        cloud_point: &point,
        box_x_m: [-1.0, 1.0],
    };
    assert!(runs_on_beside(&wall, a, b, &wide));
    // Only 8 cm of wall beside the jamb before the box's edge.
    let short = ([0.45, 1.5], [0.53, 1.5]);
    let points = strip(short.0, short.1);
    let point = |i: usize| points[i];
    let wide = View {
        cloud_point: &point,
        box_x_m: [-1.0, 1.0],
    };
    assert!(!runs_on_beside(&plane_of(short.0, short.1, 0), a, b, &wide));
    let narrow = View {
        cloud_point: &point,
        box_x_m: [-0.5, 0.5],
    };
    assert!(runs_on_beside(
        &plane_of(short.0, short.1, 0),
        a,
        b,
        &narrow
    ));
}

#[test]
fn a_doors_centroid_comes_forward_to_its_reveals_front_when_the_face_is_out_of_the_box() {
    // Jambs at the back corners (z 1.42); the reveals run 13 cm towards the sensor to
    // the wall's face (z 1.29), the face itself beyond the box.
    let (a, b) = ([-0.55, 1.42], [0.55, 1.42]);
    let back = plane_of([-0.55, 1.42], [0.55, 1.42], 0);
    let (left, right) = (([-0.56, 1.42], [-0.56, 1.29]), ([0.56, 1.42], [0.56, 1.29]));
    let mut points = strip([-0.55, 1.42], [0.55, 1.42]);
    points.extend(strip(left.0, left.1));
    points.extend(strip(right.0, right.1));
    let point = |i: usize| points[i];
    let view = View {
        cloud_point: &point,
        box_x_m: [-0.6, 0.6],
    };
    let planes = [
        back,
        plane_of(left.0, left.1, 120),
        plane_of(right.0, right.1, 240),
    ];
    let c = forward_to_reveals_front(&planes, 0, [a, b], [0.0, 1.42], &view);
    assert!(c[0].abs() < 1e-9 && (c[1] - 1.29).abs() < 0.005, "{c:?}");
    // Without reveals it stays.
    let c = forward_to_reveals_front(&planes[..1], 0, [a, b], [0.0, 1.42], &view);
    assert_eq!(c, [0.0, 1.42]);
}

#[test]
fn a_leaf_seen_by_its_edge_alone_is_semi_open_only_between_the_frame_and_an_open_leaf() {
    // A wall 0.9 m opening at z 1.5; only edges behind it, no leaf plane.
    let (a, b) = ([-0.45, 1.5], [0.45, 1.5]);
    let wall = facing_wall(1.5);
    let no_points = |_: usize| [0.0; 3];
    let view = View {
        cloud_point: &no_points,
        box_x_m: [-0.6, 0.6],
    };
    let dot = |x: f64, z: f64| Cluster {
        centre_m: [x, z],
        axis: [1.0, 0.0],
        length_m: 0.01,
        height_m: 0.7,
        points: 100,
        shape: ClusterShape::Dot,
    };
    let state = |c: Cluster| door_state(std::slice::from_ref(&wall), 0, &[c], a, b, &view).0;
    // Hinge at b, leaf 0.85 m: at 40° its edge is 0.55 m behind, 0.65 m across.
    let (s40, c40) = (40f64.to_radians().sin(), 40f64.to_radians().cos());
    assert_eq!(
        state(dot(0.4 - 0.85 * c40, 1.6 + 0.85 * s40)),
        Landmark::SemiOpenDoor
    );
    // At 88° the edge is almost straight behind the hinge.
    let (s88, c88) = (88f64.to_radians().sin(), 88f64.to_radians().cos());
    assert_eq!(
        state(dot(0.4 - 0.85 * c88, 1.6 + 0.85 * s88)),
        Landmark::OpenDoor
    );
    // A stop's back corner, 0.19 m behind the face, is the frame, not a leaf.
    assert_eq!(state(dot(-0.3, 1.69)), Landmark::OpenDoor);
}

#[test]
fn a_wall_seen_edge_on_is_no_doors_wall() {
    let facing = plane_of([-0.5, 1.5], [0.5, 1.5], 0);
    let at_45 = plane_of([-0.5, 1.0], [0.5, 2.0], 0);
    let reveal = plane_of([0.45, 1.4], [0.45, 1.6], 0);
    assert!(faces_sensor(&facing, [0.0, 1.5]));
    assert!(faces_sensor(&at_45, [0.0, 1.5]));
    assert!(!faces_sensor(&reveal, [0.45, 1.5]));
}

#[test]
fn a_closed_leaf_filling_the_box_beside_one_reveal_is_a_closed_door() {
    // A 1.1 m door from 1.3 m: the leaf (z 1.43) fills the box, the wall's face
    // (z 1.30) lies beyond it; only the left jamb's reveal shows.
    let (leaf, halves) = (
        ([-0.58, 1.43], [0.6, 1.43]),
        [([-0.58, 1.43], [0.0, 1.43]), ([0.01, 1.43], [0.6, 1.43])],
    );
    let reveal = ([-0.585, 1.43], [-0.585, 1.30]);
    let mut points = strip(halves[0].0, halves[0].1);
    points.extend(strip(halves[1].0, halves[1].1));
    points.extend(strip(reveal.0, reveal.1));
    let point = |i: usize| points[i];
    let view = View {
        cloud_point: &point,
        box_x_m: [-0.6, 0.6],
    };
    let leaf_plane = Plane {
        inliers: (0..240).collect(),
        ..plane_of(leaf.0, leaf.1, 0)
    };
    let planes = [leaf_plane, plane_of(reveal.0, reveal.1, 240)];
    let config = RecogniseConfig::default();
    let door = revealed_opening_at([-0.58, 1.43], &planes, &view, &config)
        .map(|o| o.door(&planes, &[], &view, config.door_width_m[1]));
    let door = door.expect("a door");
    assert_eq!(door.state, Landmark::ClosedDoor);
    assert!(door.cut.is_some());
    assert!(
        (door.centroid_m[1] - 1.30).abs() < 0.01,
        "{:?}",
        door.centroid_m
    );
    assert!(
        door.centroid_m[0] > -0.1 && door.centroid_m[0] < 0.1,
        "{:?}",
        door.centroid_m
    );
    // Without the reveal the leaf alone is no door.
    assert!(revealed_opening_at([-0.58, 1.43], &planes[..1], &view, &config).is_none());
}

/// A line cluster centred on `centre` (x, z) along unit `axis`, its 5th–95th percentile
/// extent `length_m`.
fn line(centre: [f64; 2], axis: [f64; 2], length_m: f64) -> Cluster {
    Cluster {
        centre_m: centre,
        axis,
        length_m,
        height_m: 0.01,
        points: 100,
        shape: ClusterShape::Line,
    }
}

/// Regression: at 45° the mean of each nosing's own midpoint came 2–12 cm too close, as
/// the field of view cut the near nosings on one side and the far ones on the other.
#[test]
fn regression_a_flight_seen_at_45_degrees_cut_differently_on_each_nosing_is_centred() {
    let (s, c) = (45f64.to_radians().sin(), 45f64.to_radians().cos());
    let along = [c, s];
    let across = [-s, c];
    // A 1.2 m flight: its centre line meets the nosings' mean at (0.1, 1.5); four nosings
    // 0.3 m apart along `across`, each seen over its own part [u0, u1] of [−0.6, 0.6].
    let centre = [0.1, 1.5];
    let at = |u: f64, v: f64| {
        [
            centre[0] + u * along[0] + v * across[0],
            centre[1] + u * along[1] + v * across[1],
        ]
    };
    let seen = [
        (-0.45, -0.6, 0.2),
        (-0.15, -0.6, 0.45),
        (0.15, -0.3, 0.6),
        (0.45, -0.1, 0.6),
    ];
    let mut clusters: Vec<Cluster> = seen
        .iter()
        .map(|&(v, u0, u1)| line(at(0.5 * (u0 + u1), v), along, 0.9 * (u1 - u0)))
        .collect();
    let jumps: Vec<Jump> = (0..3)
        .map(|k| Jump {
            between: [k, k + 1],
            stairs: true,
            distance_m: 0.3,
        })
        .collect();
    let close = |p: [f64; 2], q: [f64; 2]| (p[0] - q[0]).hypot(p[1] - q[1]) < 1e-9;
    assert!(close(stairs_centroid(&jumps, &clusters), centre));
    // The flight's side seen at the −u end (its stringer's edge, along `across`) is that
    // end, where the nosing beside it ran on 3 cm past it.
    clusters[0] = line(at(-0.215, -0.45), along, 0.9 * 0.83);
    let side = line(at(-0.6, 0.0), across, 0.85);
    assert!(!close(stairs_centroid(&jumps, &clusters), centre));
    clusters.push(side);
    assert!(close(stairs_centroid(&jumps, &clusters), centre));
}

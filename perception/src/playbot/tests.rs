//! The search on ray-cast views of a door at a known pose (no renderer: each pixel's ray
//! meets the door's wall plane, frame darker than wall and leaf).

use super::*;
use doorsim_msgs::image::{GreyImage, Intrinsics};
use doorsim_msgs::{CameraFrame, Pose3};
use nalgebra::{Isometry3, Matrix3, Point3, Rotation3, Vector3};

const K: Intrinsics = Intrinsics::BUMBLEBEE;

/// `base_from_optical` of a camera at `at_m` turned by `pan_deg` (left positive) and
/// `tilt_deg` (down positive).
fn camera(at_m: [f64; 3], pan_deg: f64, tilt_deg: f64) -> Isometry3<f64> {
    let body = Rotation3::from_axis_angle(&Vector3::z_axis(), pan_deg.to_radians())
        * Rotation3::from_axis_angle(&Vector3::y_axis(), tilt_deg.to_radians());
    let body_from_optical = Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[
        -Vector3::y(),
        -Vector3::z(),
        Vector3::x(),
    ]));
    Isometry3::from_parts(
        Vector3::from(at_m).into(),
        (body * body_from_optical).into(),
    )
}

fn pose3(iso: &Isometry3<f64>) -> Pose3 {
    let r = iso.rotation.to_rotation_matrix();
    let m = r.matrix();
    Pose3 {
        rotation: [
            [m[(0, 0)], m[(0, 1)], m[(0, 2)]],
            [m[(1, 0)], m[(1, 1)], m[(1, 2)]],
            [m[(2, 0)], m[(2, 1)], m[(2, 2)]],
        ],
        translation_m: iso.translation.vector.into(),
    }
}

/// The grey image a camera at `base_from_optical` sees of `model` placed at
/// `base_from_model`: frame 100, wall 190, leaf 160, floor 80, ceiling 220 (2.5 m), with
/// a little deterministic speckle.
fn ray_cast(
    base_from_optical: &Isometry3<f64>,
    model: &FrameModel,
    base_from_model: &Isometry3<f64>,
) -> Vec<u8> {
    let model_from_optical = base_from_model.inverse() * base_from_optical;
    let o = model_from_optical * Point3::origin();
    let (w, h) = (K.width as usize, K.height as usize);
    let mut grey = vec![0u8; w * h];
    for v in 0..h {
        for u in 0..w {
            let d = model_from_optical * Vector3::from(K.ray(u as f64, v as f64));
            let level = shade(&o, &d, model);
            let speckle = ((u * 7919 + v * 104_729) % 7) as i32 - 3;
            grey[v * w + u] = (level + speckle).clamp(0, 255) as u8;
        }
    }
    grey
}

fn shade(o: &Point3<f64>, d: &Vector3<f64>, m: &FrameModel) -> i32 {
    // The wall plane is the model's y = 0 (ahead of the camera: +y).
    let t = if d.y > 1e-9 {
        -o.y / d.y
    } else {
        f64::INFINITY
    };
    let at_wall = o + d * t;
    let t_floor = if d.z < 0.0 { -o.z / d.z } else { f64::INFINITY };
    let t_ceiling = if d.z > 0.0 {
        (2.5 - o.z) / d.z
    } else {
        f64::INFINITY
    };
    if t_floor < t && t_floor <= t_ceiling {
        return 80;
    }
    if t_ceiling < t {
        return 220;
    }
    let (x, z) = (at_wall.x.abs(), at_wall.z);
    if x <= 0.5 * m.inner_width_m && z <= m.inner_height_m {
        160
    } else if x <= 0.5 * m.outer_width_m && z <= m.outer_height_m {
        100
    } else {
        190
    }
}

fn view(base_from_optical: &Isometry3<f64>, model: &FrameModel, door: &Isometry3<f64>) -> View {
    let grey = ray_cast(base_from_optical, model, door);
    let frame = CameraFrame {
        stamp_s: 0.0,
        intrinsics: K,
        base_from_optical: pose3(base_from_optical),
        grey: Some(GreyImage {
            stamp_s: 0.0,
            intrinsics: K,
            grey,
        }),
        depth: None,
        right: None,
        colour: None,
    };
    let cfg = FeatureConfig::default();
    View::from_frame(&frame, &cfg).unwrap_or_else(|| panic!("a view of {:?}", frame.intrinsics))
}

/// The model placed with its centre at `centre` (base frame) and yaw `yaw_deg`.
fn placed(model: &FrameModel, centre: [f64; 3], yaw_deg: f64) -> Isometry3<f64> {
    FrameHypothesis {
        centre_in_base_m: centre,
        yaw_rad: yaw_deg.to_radians(),
        p: 1.0,
    }
    .base_from_model(&model.centre())
}

#[test]
fn phase_one_finds_a_door_three_metres_ahead_to_a_couple_of_centimetres_and_a_degree() {
    let model = FrameModel::default();
    let centre = [3.1, 0.45, model.centre().z];
    let door = placed(&model, centre, 12.0);
    let views: Vec<View> = [-20.0, -10.0, 0.0, 10.0, 20.0]
        .into_iter()
        .map(|pan| view(&camera([0.25, -0.25, 1.2], pan, -20.0), &model, &door))
        .collect();
    let phase = PhaseSearch::phase_one();
    let (found, stats) = search(&views, &model, &phase.first_region(&model), &phase.params);
    let found = found.unwrap_or_else(|| panic!("no door found: {stats:?}"));
    let [x, y, z] = found.centre_in_base_m;
    let error_m = ((x - centre[0]).powi(2) + (y - centre[1]).powi(2)).sqrt();
    assert!(error_m < 0.03, "{found:?} vs {centre:?} ({stats:?})");
    assert!((z - centre[2]).abs() < 0.03, "{found:?}");
    assert!((found.yaw_rad.to_degrees() - 12.0).abs() < 1.5, "{found:?}");
    assert!(found.p > 0.7, "{found:?}");
    // Coarse to fine: the rejections thin the hypotheses out scale by scale.
    assert_eq!(stats.hypotheses_per_scale.len(), 5);
    assert!(
        stats.hypotheses_per_scale[0] > 10 * stats.scored,
        "{stats:?}"
    );
}

#[test]
fn a_later_phase_relocalises_the_door_near_where_it_was_expected() {
    let model = FrameModel::default();
    let centre = [2.0, -0.1, model.centre().z];
    let door = placed(&model, centre, -4.0);
    let views: Vec<View> = [-26.0, -10.0, 6.0]
        .into_iter()
        .map(|tilt| view(&camera([0.25, -0.25, 1.2], 0.0, tilt), &model, &door))
        .collect();
    let phase = PhaseSearch::later_phase(0.005);
    let region = phase.region_about([2.2, 0.1, model.centre().z], 0.0);
    let (found, stats) = search(&views, &model, &region, &phase.params);
    let found = found.unwrap_or_else(|| panic!("no door found: {stats:?}"));
    let [x, y, _] = found.centre_in_base_m;
    assert!((x - 2.0).hypot(y + 0.1) < 0.02, "{found:?}");
    assert!((found.yaw_rad.to_degrees() + 4.0).abs() < 1.0, "{found:?}");
}

#[test]
fn no_door_is_found_outside_the_search_region() {
    let model = FrameModel::default();
    let door = placed(&model, [3.0, 0.0, model.centre().z], 0.0);
    let views = vec![view(&camera([0.0, 0.0, 1.2], 0.0, -20.0), &model, &door)];
    let phase = PhaseSearch::later_phase(0.005);
    let region = phase.region_about([3.0, 1.5, model.centre().z], 0.0);
    let (found, _) = search(&views, &model, &region, &phase.params);
    assert!(found.is_none_or(|f| f.p < 0.5), "{found:?}");
}

/// A door database entry whose frame matches [`FrameModel::for_door`] of the outside
/// face: hinge (−0.45, 0), lock (0.45, 0), swinging to −y (away from a robot at +y).
fn entry() -> DoorEntry {
    DoorEntry {
        id: "d".into(),
        hinge: Point2::new(-0.45, 0.0),
        lock: Point2::new(0.45, 0.0),
        direction: doorsim_msgs::OpeningDirection::Left,
        geometry: doorsim_msgs::DoorGeometry {
            width_inside: 0.88,
            width_outside: 0.84,
            hinge_offset: 0.01,
            depth_inside: 0.0,
            depth_outside: 0.02,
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

#[test]
fn a_found_frame_becomes_the_database_door_at_the_found_pose() {
    let door = entry();
    // The base 2 m before the door on its outside (+y), facing it, 0.3 m to the right.
    let map_from_base = Pose2::new(0.3, 2.0, -std::f64::consts::FRAC_PI_2);
    let face = face_seen(&door, map_from_base);
    assert_eq!(face, FrameFace::Outside);
    let model = FrameModel::for_door(&door, face, 2.05, 0.05);
    // The true centre of the outside face's corners, in the base frame.
    let g = &door.geometry;
    let face_y = g.frame_outside_y();
    let centre_in_map = door.to_map(Point2::new(0.45, face_y));
    let c = map_from_base.inverse().transform_point(centre_in_map);
    let found = FrameHypothesis {
        centre_in_base_m: [c.x, c.y, model.centre().z],
        yaw_rad: 0.0,
        p: 1.0,
    };
    let estimate = door_estimate(0.0, &door, map_from_base, face, &found);
    let truth = door.map_from_door().inverse() * map_from_base;
    let e = estimate.door_from_base;
    assert!(
        (e.x - truth.x).abs() < 1e-9 && (e.y - truth.y).abs() < 1e-9,
        "{e:?} vs {truth:?}"
    );
    assert!(doorsim_msgs::normalize_angle(e.theta - truth.theta).abs() < 1e-9);
}

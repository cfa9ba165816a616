//! Seed 001 §3.4, pose in world coordinates: from a fused image hypothesis (centre
//! `x_fin`, width `w_fin`) to the door's position, with the orientation frozen (eqs. 9–10).

use super::indexing::ImageHypothesis;
use doorsim_msgs::Point2;
use doorsim_msgs::image::Intrinsics;
use nalgebra::{Isometry3, Point3};

/// Eq. 9: the distance of the object along the optical axis, metres, from its true width
/// `object_width_m`, the angle `phi_obj_minus_s_rad` between the door's normal and the
/// optical axis (frozen orientation) and its image width `w_fin_px` (`f / s_p` is the
/// focal length in pixels, `fx`).
pub fn depth_eq9(object_width_m: f64, phi_obj_minus_s_rad: f64, fx: f64, w_fin_px: f64) -> f64 {
    object_width_m * phi_obj_minus_s_rad.cos() * fx / w_fin_px.max(1e-6)
}

/// Eq. 10: the object's offset across the optical axis, metres (optical +x, right), from
/// its depth and its image centre `x_fin_px` (`FP_x` is the principal point `cx`).
/// Seed 001 writes it with the opposite sign for its left-positive axis.
pub fn lateral_eq10(depth_m: f64, x_fin_px: f64, k: &Intrinsics) -> f64 {
    depth_m * (x_fin_px - k.cx) / k.fx
}

/// The object's centre in the door frame of the prediction (floor position, metres),
/// from one fused hypothesis seen by a camera at `door_from_optical` (the prediction's
/// pose, whose door orientation is the frozen one). `door_normal_in_door` is the door's
/// normal towards the camera's side.
pub fn object_centre_in_door(
    h: &ImageHypothesis,
    object_width_m: f64,
    door_from_optical: &Isometry3<f64>,
    k: &Intrinsics,
) -> Point2 {
    let axis = door_from_optical.rotation * nalgebra::Vector3::z();
    let cam = door_from_optical.translation.vector;
    // The door normal towards the camera: ±y of the door frame.
    let normal_y = if cam.y < 0.0 { -1.0 } else { 1.0 };
    // φ_Obj − φ_S: the angle between the optical axis (flattened) and the door's normal
    // pointing away from the camera.
    let axis_planar = Point2::new(axis.x, axis.y);
    let cos = (axis_planar.y * -normal_y) / axis_planar.norm().max(1e-12);
    let angle = cos.clamp(-1.0, 1.0).acos();
    let z = depth_eq9(object_width_m, angle, k.fx, h.w_px);
    let x = lateral_eq10(z, h.x_px, k);
    let at = door_from_optical * Point3::new(x, 0.0, z);
    Point2::new(at.x, at.y)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vdt::model::tests::{door, door_from_optical};
    use crate::vdt::model::{FrameModel, predict};

    #[test]
    fn eqs_9_and_10_invert_the_pinhole_for_a_door_seen_head_on() {
        let k = Intrinsics::LENS_6MM;
        // An 0.8 m object 3 m ahead and 0.2 m right images 216.3 px wide at 373.6 px.
        let (w, x) = (0.8 * k.fx / 3.0, k.cx + 0.2 * k.fx / 3.0);
        let z = depth_eq9(0.8, 0.0, k.fx, w);
        assert!((z - 3.0).abs() < 1e-12);
        assert!((lateral_eq10(z, x, &k) - 0.2).abs() < 1e-12);
    }

    #[test]
    fn the_predicted_object_maps_back_onto_the_model_opening_centre() {
        let model = FrameModel::new(&door(), 2.05);
        let k = Intrinsics::LENS_6MM;
        for (at, heading) in [
            (Point2::new(0.43, -3.0), std::f64::consts::FRAC_PI_2),
            (Point2::new(0.2, -2.0), 1.5),
            (Point2::new(0.6, -1.5), 1.7),
        ] {
            let cam = door_from_optical(at, heading);
            let p = predict(&model, &cam, &k, 0.0).unwrap();
            let h = ImageHypothesis {
                x_px: p.object_u_px,
                w_px: p.object_w_px,
                p: 1.0,
                a: 1.0,
            };
            let [a, b] = model.opening_minus_y;
            let c = object_centre_in_door(&h, b.x - a.x, &cam, &k);
            let truth = (a + b).scale(0.5);
            // Eq. 9 treats the door as flat and centred: a few cm off at an angle.
            assert!(c.distance(truth) < 0.05, "{at:?}: {c:?} vs {truth:?}");
        }
    }
}

//! The pinhole projection in wgpu's clip space and the view volume it bounds.

use crate::camera::Intrinsics;
use crate::scene::Part;
use glam::{DMat4, DVec4};

/// Near and far clipping distances along the optical axis, metres.
const NEAR_M: f64 = 0.05;
const FAR_M: f64 = 50.0;

/// `clip_from_optical` for pinhole `k` (wgpu NDC: x right, y up, z in [0, 1]).
pub fn clip_from_optical(k: &Intrinsics) -> DMat4 {
    let (w, h) = (f64::from(k.width), f64::from(k.height));
    let (a, b) = (FAR_M / (FAR_M - NEAR_M), -FAR_M * NEAR_M / (FAR_M - NEAR_M));
    // Rows: clip.x = (2fx/W)·x + (2(cx+½)/W − 1)·z, clip.y = −(2fy/H)·y + (1 − 2(cy+½)/H)·z,
    // clip.z = a·z + b, clip.w = z.
    DMat4::from_cols(
        DVec4::new(2.0 * k.fx / w, 0.0, 0.0, 0.0),
        DVec4::new(0.0, -2.0 * k.fy / h, 0.0, 0.0),
        DVec4::new(
            2.0 * (k.cx + 0.5) / w - 1.0,
            1.0 - 2.0 * (k.cy + 0.5) / h,
            a,
            1.0,
        ),
        DVec4::new(0.0, 0.0, b, 0.0),
    )
}

/// The six planes (a, b, c, d: inside where a·x + b·y + c·z + d ≥ 0, world frame) of the
/// view volume of `clip_from_world` (wgpu clip space, z in [0, 1]).
pub(crate) fn frustum_planes(clip_from_world: DMat4) -> [DVec4; 6] {
    let m = clip_from_world.transpose();
    let (r0, r1, r2, r3) = (m.x_axis, m.y_axis, m.z_axis, m.w_axis);
    [r3 + r0, r3 - r0, r3 + r1, r3 - r1, r2, r3 - r2]
}

/// Whether a part's bounding box reaches into the view volume (conservative).
pub(crate) fn in_frustum(planes: &[DVec4; 6], part: &Part) -> bool {
    planes.iter().all(|p| {
        // The box corner furthest along the plane's normal.
        let corner = |i: usize, n: f64| f64::from(if n >= 0.0 { part.max[i] } else { part.min[i] });
        p.x * corner(0, p.x) + p.y * corner(1, p.y) + p.z * corner(2, p.z) + p.w >= 0.0
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::{DAffine3, DVec3};

    #[test]
    fn frustum_culling_drops_parts_behind_or_beside_the_camera_only() {
        // A camera at the origin looking along world +x (optical z), 1.2 m up.
        let world_from_optical = DAffine3::from_translation(DVec3::new(0.0, 0.0, 1.2))
            * crate::camera::camera_from_optical();
        let clip_from_world =
            clip_from_optical(&Intrinsics::KINECT_V1) * DMat4::from(world_from_optical.inverse());
        let planes = frustum_planes(clip_from_world);
        let part = |min: [f32; 3], max: [f32; 3]| Part {
            first: 0,
            count: 3,
            min,
            max,
            backdrop: false,
        };
        // Ahead; straddling the view's edge; behind; far off to the left (62° field of view).
        assert!(in_frustum(
            &planes,
            &part([2.0, -0.5, 0.0], [2.2, 0.5, 2.0])
        ));
        assert!(in_frustum(&planes, &part([1.0, 0.5, 0.0], [1.2, 3.0, 2.0])));
        assert!(!in_frustum(
            &planes,
            &part([-2.2, -0.5, 0.0], [-2.0, 0.5, 2.0])
        ));
        assert!(!in_frustum(
            &planes,
            &part([1.0, 2.0, 0.0], [1.2, 2.5, 2.0])
        ));
        // Beyond the far plane (50 m).
        assert!(!in_frustum(
            &planes,
            &part([60.0, -0.5, 0.0], [61.0, 0.5, 2.0])
        ));
    }

    #[test]
    fn the_principal_point_maps_to_its_pixel_centre() {
        let k = Intrinsics::KINECT_V1;
        let clip = clip_from_optical(&k) * DVec4::new(0.0, 0.0, 2.0, 1.0);
        let ndc = [clip.x / clip.w, clip.y / clip.w];
        // Pixel centre (319.5, 239.5) in these coordinates is framebuffer (320, 240): NDC 0.
        assert!(ndc[0].abs() < 1e-12 && ndc[1].abs() < 1e-12, "{ndc:?}");
        assert!((0.0..=1.0).contains(&(clip.z / clip.w)));
    }
}

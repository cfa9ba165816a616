//! One pan-tilt view's features (seed 002 §3.3): its corners (`extract_corners`) as
//! beams in the base frame, the binary corner images `B_i^s` of §3.4 as one L∞ distance
//! image, and the Canny line image `L_i` (`extract_lines`).

use crate::corners::{Corner, CornerConfig, GreyView, good_features_to_track};
use crate::vdt::model::isometry;
use doorsim_msgs::CameraFrame;
use doorsim_msgs::image::Intrinsics;
use imageproc::distance_transform::{Norm, distance_transform};
use nalgebra::{Isometry3, Point3, Unit, Vector3};
use serde::{Deserialize, Serialize};

/// How each image's features are extracted.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FeatureConfig {
    /// Most corners kept per image (Good Features to Track).
    pub max_corners: usize,
    /// A corner's response is at least this fraction of the image's strongest.
    pub corner_quality: f32,
    /// No two corners nearer than this, pixels.
    pub corner_min_distance_px: f32,
    /// Canny's hysteresis thresholds on the Sobel gradient magnitude (grey levels):
    /// low, high.
    pub canny_thresholds: [f32; 2],
}

impl Default for FeatureConfig {
    fn default() -> Self {
        Self {
            max_corners: 1000,
            corner_quality: 0.01,
            corner_min_distance_px: 5.0,
            canny_thresholds: [20.0, 50.0],
        }
    }
}

/// A corner's beam: the ray in space the corner lies on (§3.3), base frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Beam {
    /// The camera's optical centre, base frame, metres.
    pub origin_m: Point3<f64>,
    /// Unit direction through the corner's pixel, base frame.
    pub direction: Unit<Vector3<f64>>,
}

/// One image of a pan-tilt sweep, ready for the search: taken with every other joint
/// still (§3.3), so every view's beams share the base frame.
#[derive(Debug, Clone)]
pub struct View {
    /// The camera pose the head reported, `base_from_optical`.
    pub base_from_optical: Isometry3<f64>,
    /// `optical_from_base`, for projecting.
    optical_from_base: Isometry3<f64>,
    /// The nominal intrinsics.
    pub intrinsics: Intrinsics,
    /// Good Features to Track's corners, strongest first.
    pub corners: Vec<Corner>,
    /// L∞ distance of each pixel to the nearest corner, pixels (255 and more as 255):
    /// `B_i^s` is 1 where it is at most `max(radius, 2^s)`.
    corner_distance_px: Vec<u8>,
    /// Canny's edge pixels, row-major.
    edges: Vec<bool>,
}

impl View {
    /// The features of a camera frame's grey image; `None` without one.
    pub fn from_frame(frame: &CameraFrame, cfg: &FeatureConfig) -> Option<Self> {
        let grey = frame.grey.as_ref()?;
        let k = frame.intrinsics;
        let (w, h) = (k.width as usize, k.height as usize);
        if grey.grey.len() != w * h || w == 0 || h == 0 {
            return None;
        }
        let corners = good_features_to_track(
            GreyView {
                width: w,
                height: h,
                grey: &grey.grey,
            },
            &CornerConfig {
                max_corners: cfg.max_corners,
                quality: cfg.corner_quality,
                min_distance_px: cfg.corner_min_distance_px,
                block: 3,
            },
        );
        let image = image::GrayImage::from_raw(k.width, k.height, grey.grey.clone())?;
        let [low, high] = cfg.canny_thresholds;
        let edges = imageproc::edges::canny(&image, low, high)
            .into_raw()
            .into_iter()
            .map(|e| e > 0)
            .collect();
        let base_from_optical = isometry(&frame.base_from_optical);
        Some(Self {
            base_from_optical,
            optical_from_base: base_from_optical.inverse(),
            intrinsics: k,
            corner_distance_px: corner_distance(&corners, k.width, k.height),
            corners,
            edges,
        })
    }

    /// The beams of this view's corners, base frame.
    pub fn beams(&self) -> impl Iterator<Item = Beam> + '_ {
        let k = self.intrinsics;
        let origin_m = Point3::from(self.base_from_optical.translation.vector);
        self.corners.iter().map(move |c| {
            let ray = Vector3::from(k.ray(c.u as f64, c.v as f64));
            Beam {
                origin_m,
                direction: Unit::new_normalize(self.base_from_optical.rotation * ray),
            }
        })
    }

    /// Pixel coordinates of a base-frame point, if it is in front of the camera (at
    /// least 5 cm) and inside the image.
    pub fn project(&self, p_in_base: &Point3<f64>) -> Option<[f64; 2]> {
        let p = self.optical_from_base * p_in_base;
        let uv = self.project_optical(&p)?;
        self.contains(uv).then_some(uv)
    }

    /// Pixel coordinates of an optical-frame point at least 5 cm in front of the camera,
    /// inside the image or not.
    fn project_optical(&self, p: &Point3<f64>) -> Option<[f64; 2]> {
        const NEAR_M: f64 = 0.05;
        (p.z > NEAR_M).then(|| self.intrinsics.project([p.x, p.y, p.z]))?
    }

    fn contains(&self, [u, v]: [f64; 2]) -> bool {
        let k = self.intrinsics;
        u >= 0.0 && v >= 0.0 && u < f64::from(k.width) - 0.5 && v < f64::from(k.height) - 0.5
    }

    /// Whether pixel (u, v) (rounded) is within `radius_px` of a corner (L∞): `B_i^s`.
    pub fn near_corner(&self, [u, v]: [f64; 2], radius_px: u32) -> bool {
        let i = self.index([u, v]);
        u32::from(self.corner_distance_px[i]) <= radius_px
    }

    /// Whether pixel (u, v) (rounded, inside the image) is a Canny edge: `L_i`.
    pub fn edge_at(&self, [u, v]: [f64; 2]) -> bool {
        self.contains([u, v]) && self.edges[self.index([u, v])]
    }

    /// The row-major index of the pixel nearest (u, v), which must be inside the image
    /// (so `+ 0.5` and truncation round).
    fn index(&self, [u, v]: [f64; 2]) -> usize {
        let w = self.intrinsics.width as usize;
        ((v + 0.5) as usize) * w + (u + 0.5) as usize
    }

    /// Lines a segment between two base-frame points up in this image: the part in
    /// front of the camera, projected and clipped to the image, or `None` when none of
    /// it shows; pixels.
    pub fn clip_segment(&self, a: &Point3<f64>, b: &Point3<f64>) -> Option<[[f64; 2]; 2]> {
        let (a, b) = clip_in_front(self.optical_from_base * a, self.optical_from_base * b)?;
        let (pa, pb) = (self.project_optical(&a)?, self.project_optical(&b)?);
        let k = self.intrinsics;
        clip_to_rect(
            pa,
            pb,
            [f64::from(k.width) - 0.51, f64::from(k.height) - 0.51],
        )
    }
}

/// The L∞ distance image of the corners, pixels (saturating at 255).
fn corner_distance(corners: &[Corner], width: u32, height: u32) -> Vec<u8> {
    let mut marks = image::GrayImage::new(width, height);
    for c in corners {
        marks.put_pixel(c.u as u32, c.v as u32, image::Luma([255]));
    }
    distance_transform(&marks, Norm::LInf).into_raw()
}

/// The part of the optical-frame segment a–b at least 5 cm in front of the camera.
fn clip_in_front(a: Point3<f64>, b: Point3<f64>) -> Option<(Point3<f64>, Point3<f64>)> {
    const NEAR_M: f64 = 0.0501;
    match (a.z >= NEAR_M, b.z >= NEAR_M) {
        (true, true) => Some((a, b)),
        (false, false) => None,
        (a_in, _) => {
            let t = (NEAR_M - a.z) / (b.z - a.z);
            let cut = a + (b - a) * t;
            Some(if a_in { (a, cut) } else { (cut, b) })
        }
    }
}

/// Liang–Barsky clipping of the 2D segment a–b to `[0, max[0]] × [0, max[1]]`.
fn clip_to_rect(a: [f64; 2], b: [f64; 2], max: [f64; 2]) -> Option<[[f64; 2]; 2]> {
    let d = [b[0] - a[0], b[1] - a[1]];
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for axis in 0..2 {
        for (p, q) in [(-d[axis], a[axis]), (d[axis], max[axis] - a[axis])] {
            if p == 0.0 {
                if q < 0.0 {
                    return None;
                }
            } else {
                let r = q / p;
                if p < 0.0 {
                    t0 = t0.max(r);
                } else {
                    t1 = t1.min(r);
                }
            }
        }
    }
    let at = |t: f64| [a[0] + t * d[0], a[1] + t * d[1]];
    (t0 <= t1).then(|| [at(t0), at(t1)])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_segment_is_clipped_to_the_image_and_one_outside_is_dropped() {
        let clipped = clip_to_rect([-10.0, 5.0], [20.0, 5.0], [9.0, 9.0]);
        assert_eq!(clipped, Some([[0.0, 5.0], [9.0, 5.0]]));
        assert_eq!(clip_to_rect([-10.0, -1.0], [20.0, -1.0], [9.0, 9.0]), None);
        let diagonal = clip_to_rect([-1.0, -1.0], [10.0, 10.0], [9.0, 9.0]);
        assert_eq!(diagonal, Some([[0.0, 0.0], [9.0, 9.0]]));
    }

    #[test]
    fn a_segment_through_the_camera_plane_keeps_its_front_part() {
        let (a, b) = (Point3::new(0.0, 0.0, -1.0), Point3::new(0.0, 0.0, 1.0));
        let clipped = clip_in_front(a, b);
        assert!(clipped.is_some_and(|(a, b)| a.z > 0.05 && b.z == 1.0));
        assert!(clip_in_front(a, Point3::new(1.0, 0.0, -2.0)).is_none());
    }

    #[test]
    fn the_corner_distance_is_the_chessboard_distance_to_the_nearest_corner() {
        let corners = [Corner {
            u: 5,
            v: 5,
            response: 1.0,
        }];
        let d = corner_distance(&corners, 12, 10);
        assert_eq!(d[5 * 12 + 5], 0);
        assert_eq!(d[7 * 12 + 8], 3);
        assert_eq!(d[2 * 12 + 4], 3);
    }
}

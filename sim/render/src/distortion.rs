//! Radial lens distortion (Brown–Conrady k1, k2) applied to rendered frames, and the
//! calibration-error model: the image is formed by the true (perturbed) camera while
//! perception is told the nominal one.

use crate::frame::Frame;
use doorsim_msgs::image::{INVALID_DEPTH_M, Intrinsics};
use glam::{DAffine3, DVec3};
use serde::{Deserialize, Serialize};

/// Radial distortion: a normalised undistorted point (x, y) images at
/// (x, y) · (1 + k1 r² + k2 r⁴), r² = x² + y².
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RadialDistortion {
    /// Second-order coefficient.
    pub k1: f64,
    /// Fourth-order coefficient.
    pub k2: f64,
}

impl RadialDistortion {
    /// Whether this is no distortion at all.
    pub fn is_identity(&self) -> bool {
        self.k1 == 0.0 && self.k2 == 0.0
    }

    /// The distorted image of normalised point (x, y).
    pub fn distort(&self, x: f64, y: f64) -> (f64, f64) {
        let r2 = x * x + y * y;
        let f = 1.0 + self.k1 * r2 + self.k2 * r2 * r2;
        (x * f, y * f)
    }

    /// The undistorted normalised point imaging at (xd, yd) (fixed-point iteration).
    pub fn undistort(&self, xd: f64, yd: f64) -> (f64, f64) {
        let (mut x, mut y) = (xd, yd);
        for _ in 0..20 {
            let r2 = x * x + y * y;
            let f = 1.0 + self.k1 * r2 + self.k2 * r2 * r2;
            if f.abs() < 1e-9 {
                break;
            }
            (x, y) = (xd / f, yd / f);
        }
        (x, y)
    }

    /// Resamples an undistorted `frame` (rendered with `k`) into the distorted image the
    /// lens forms with the same intrinsics; pixels whose source falls outside the frame get
    /// grey 0 and invalid depth. Nearest-neighbour sampling keeps depth values unmixed.
    pub fn apply(&self, frame: &Frame, k: &Intrinsics) -> Frame {
        let mut out = Frame::default();
        self.apply_into(frame, k, &mut out);
        out
    }

    /// [`RadialDistortion::apply`] into `out`, reusing its buffers.
    pub fn apply_into(&self, frame: &Frame, k: &Intrinsics, out: &mut Frame) {
        self.apply_remapped(frame, k, &mut None, out);
    }

    /// [`RadialDistortion::apply_into`] with the pixel remap kept in `remap` between
    /// calls: built on the first frame, again only when the lens, `k` or the frame's size
    /// changes. A camera's frames all share one (the per-pixel inversion of the lens is
    /// most of the cost of a frame).
    pub fn apply_remapped(
        &self,
        frame: &Frame,
        k: &Intrinsics,
        remap: &mut Option<LensRemap>,
        out: &mut Frame,
    ) {
        if self.is_identity() {
            out.clone_from(frame);
            return;
        }
        let (w, h) = (frame.width, frame.height);
        if !remap.as_ref().is_some_and(|r| r.is_for(self, k, w, h)) {
            *remap = Some(self.remap(k, w, h));
        }
        if let Some(r) = remap {
            r.apply_into(frame, out);
        }
    }

    /// The source pixel of every pixel of a `width` × `height` image through this lens
    /// with intrinsics `k`: what [`RadialDistortion::apply_into`] samples.
    fn remap(&self, k: &Intrinsics, width: u32, height: u32) -> LensRemap {
        let mut source = Vec::with_capacity((width * height) as usize);
        for v in 0..height {
            for u in 0..width {
                source.push(self.source_of(k, width, height, u, v));
            }
        }
        LensRemap {
            distortion: *self,
            k: *k,
            width,
            height,
            source,
        }
    }

    /// The index of the undistorted pixel that distorted pixel (u, v) images, if inside
    /// the `width` × `height` frame.
    fn source_of(&self, k: &Intrinsics, width: u32, height: u32, u: u32, v: u32) -> u32 {
        let xd = (f64::from(u) - k.cx) / k.fx;
        let yd = (f64::from(v) - k.cy) / k.fy;
        let (x, y) = self.undistort(xd, yd);
        let (us, vs) = ((k.fx * x + k.cx).round(), (k.fy * y + k.cy).round());
        if us >= 0.0 && vs >= 0.0 && us < f64::from(width) && vs < f64::from(height) {
            vs as u32 * width + us as u32
        } else {
            LensRemap::NO_SOURCE
        }
    }
}

/// A lens's pixel remap for one image size and intrinsics, kept between frames by
/// [`RadialDistortion::apply_remapped`].
#[derive(Debug, Clone, PartialEq)]
pub struct LensRemap {
    distortion: RadialDistortion,
    k: Intrinsics,
    width: u32,
    height: u32,
    /// Per distorted pixel, row-major: its source pixel's index, or
    /// [`LensRemap::NO_SOURCE`].
    source: Vec<u32>,
}

impl LensRemap {
    /// A pixel whose source falls outside the frame.
    const NO_SOURCE: u32 = u32::MAX;

    /// Whether this is the remap of `distortion` with `k` on a `width` × `height` image.
    fn is_for(
        &self,
        distortion: &RadialDistortion,
        k: &Intrinsics,
        width: u32,
        height: u32,
    ) -> bool {
        self.distortion == *distortion
            && self.k == *k
            && self.width == width
            && self.height == height
    }

    /// Resamples `frame`, of this remap's size ([`LensRemap::is_for`]), into `out`,
    /// reusing its buffers: [`RadialDistortion::apply`]'s image.
    fn apply_into(&self, frame: &Frame, out: &mut Frame) {
        let (w, h) = (frame.width, frame.height);
        out.width = w;
        out.height = h;
        out.grey.clear();
        out.grey.resize((w * h) as usize, 0);
        out.depth_m.clear();
        out.depth_m.resize((w * h) as usize, INVALID_DEPTH_M);
        let colour = frame.rgb.len() == 3 * frame.grey.len();
        out.rgb.clear();
        out.rgb
            .resize(if colour { 3 * (w * h) as usize } else { 0 }, 0);
        for (i, &j) in self.source.iter().enumerate() {
            if j == Self::NO_SOURCE {
                continue;
            }
            let j = j as usize;
            out.grey[i] = frame.grey[j];
            out.depth_m[i] = frame.depth_m[j];
            if colour {
                out.rgb[3 * i..3 * i + 3].copy_from_slice(&frame.rgb[3 * j..3 * j + 3]);
            }
        }
    }
}

/// How far the camera body actually sits from where the calibration says: a translation
/// and roll/pitch/yaw about the nominal camera body axes (x forward, y left, z up).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MountError {
    /// Offset, nominal camera frame, metres.
    pub translation_m: [f64; 3],
    /// Roll, pitch, yaw, radians (applied yaw, then pitch, then roll).
    pub rotation_rad: [f64; 3],
}

impl MountError {
    /// `nominal_camera_from_actual_camera`.
    pub fn nominal_from_actual(&self) -> DAffine3 {
        let [roll, pitch, yaw] = self.rotation_rad;
        DAffine3::from_translation(DVec3::from_array(self.translation_m))
            * DAffine3::from_rotation_z(yaw)
            * DAffine3::from_rotation_y(pitch)
            * DAffine3::from_rotation_x(roll)
    }
}

/// The camera a scenario believes in and the one that forms its images.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Calibration {
    /// What perception is told.
    pub nominal: Intrinsics,
    /// What renders the image (nominal plus the calibration error).
    pub actual: Intrinsics,
    /// The lens's actual distortion (perception is told none, as in an uncalibrated setup).
    pub distortion: RadialDistortion,
    /// Where the camera actually sits relative to its nominal extrinsics.
    #[serde(default)]
    pub mount_error: MountError,
}

impl Calibration {
    /// A camera whose true focal lengths are off by `focal_error` (0.02 = 2 % long) and
    /// principal point by `principal_error_px`, with `distortion`.
    pub fn perturbed(
        nominal: Intrinsics,
        focal_error: f64,
        principal_error_px: [f64; 2],
        distortion: RadialDistortion,
    ) -> Self {
        let actual = Intrinsics {
            fx: nominal.fx * (1.0 + focal_error),
            fy: nominal.fy * (1.0 + focal_error),
            cx: nominal.cx + principal_error_px[0],
            cy: nominal.cy + principal_error_px[1],
            ..nominal
        };
        Self {
            nominal,
            actual,
            distortion,
            mount_error: MountError::default(),
        }
    }

    /// The actual `world_from_optical` of a camera whose nominal one is
    /// `nominal_world_from_optical`.
    pub fn actual_world_from_optical(&self, nominal_world_from_optical: DAffine3) -> DAffine3 {
        let camera_from_optical = crate::camera::camera_from_optical();
        nominal_world_from_optical
            * camera_from_optical.inverse()
            * self.mount_error.nominal_from_actual()
            * camera_from_optical
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn undistort_inverts_distort() {
        let d = RadialDistortion {
            k1: -0.25,
            k2: 0.06,
        };
        for (x, y) in [(0.0, 0.0), (0.3, -0.2), (-0.55, 0.4)] {
            let (xd, yd) = d.distort(x, y);
            let (xu, yu) = d.undistort(xd, yd);
            assert!(
                (xu - x).abs() < 1e-9 && (yu - y).abs() < 1e-9,
                "{x} {y} → {xu} {yu}"
            );
        }
    }

    #[test]
    fn a_marked_pixel_moves_where_the_brown_model_says() {
        let k = Intrinsics::KINECT_V1;
        let (w, h) = (k.width, k.height);
        // One bright pixel at an undistorted position off-centre.
        let (u0, v0) = (520u32, 400u32);
        let mut frame = Frame {
            width: w,
            height: h,
            grey: vec![0; (w * h) as usize],
            depth_m: vec![1.0; (w * h) as usize],
            rgb: Vec::new(),
        };
        frame.grey[(v0 * w + u0) as usize] = 255;
        let d = RadialDistortion { k1: -0.2, k2: 0.0 };
        let out = d.apply(&frame, &k);
        let (x, y) = ((f64::from(u0) - k.cx) / k.fx, (f64::from(v0) - k.cy) / k.fy);
        let (xd, yd) = d.distort(x, y);
        let (ud, vd) = (k.fx * xd + k.cx, k.fy * yd + k.cy);
        let lit: Vec<(u32, u32)> = (0..h)
            .flat_map(|v| (0..w).map(move |u| (u, v)))
            .filter(|&(u, v)| out.grey[(v * w + u) as usize] == 255)
            .collect();
        assert!(!lit.is_empty());
        for (u, v) in lit {
            assert!(
                (f64::from(u) - ud).abs() <= 1.0 && (f64::from(v) - vd).abs() <= 1.0,
                "({u}, {v}) vs ({ud:.1}, {vd:.1})"
            );
        }
        // Barrel distortion pulls the image inwards: the corners have no source.
        assert_eq!(out.depth_m[0], INVALID_DEPTH_M);
        assert_eq!(RadialDistortion::default().apply(&frame, &k), frame);
    }

    #[test]
    fn one_remap_serves_every_frame_of_its_camera() {
        let k = Intrinsics::KINECT_V1;
        let (w, h) = (k.width, k.height);
        let d = RadialDistortion {
            k1: -0.07,
            k2: 0.01,
        };
        let remap = d.remap(&k, w, h);
        for seed in [3u32, 7] {
            let frame = Frame {
                width: w,
                height: h,
                grey: (0..w * h)
                    .map(|i| (i.wrapping_mul(seed) % 251) as u8)
                    .collect(),
                depth_m: (0..w * h).map(|i| 0.5 + (i % 97) as f32 * 0.01).collect(),
                rgb: Vec::new(),
            };
            let mut out = Frame::default();
            remap.apply_into(&frame, &mut out);
            assert_eq!(out, d.apply(&frame, &k));
        }
        assert!(remap.is_for(&d, &k, w, h));
        assert!(!remap.is_for(
            &RadialDistortion {
                k1: -0.08,
                k2: 0.01
            },
            &k,
            w,
            h
        ));
        assert!(!remap.is_for(&d, &k, w / 2, h / 2));
    }
}

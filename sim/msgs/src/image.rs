//! Camera vocabulary: pinhole intrinsics and grey and depth images, as a real camera
//! driver would publish them (optical frame: z forward, x right, y down).

use serde::{Deserialize, Serialize};

/// Pinhole intrinsics in pixels: a point (x, y, z) in the optical frame lands at
/// u = fx·x/z + cx, v = fy·y/z + cy, with pixel (i, j) covering [i, i+1) × [j, j+1) and
/// its centre at (i + ½, j + ½) − ½ = (i, j) in these coordinates.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Intrinsics {
    /// Focal length along u, pixels.
    pub fx: f64,
    /// Focal length along v, pixels.
    pub fy: f64,
    /// Principal point u, pixels.
    pub cx: f64,
    /// Principal point v, pixels.
    pub cy: f64,
    /// Image width, pixels.
    pub width: u32,
    /// Image height, pixels.
    pub height: u32,
}

impl Intrinsics {
    /// Kinect-v1-like RGB-D camera, 640×480, about 62° × 48° (seed 003).
    pub const KINECT_V1: Intrinsics = Intrinsics {
        fx: 525.0,
        fy: 525.0,
        cx: 319.5,
        cy: 239.5,
        width: 640,
        height: 480,
    };

    /// Bumblebee-like 640×480 camera with a 3.8 mm lens, 66° wide (seed 002).
    pub const BUMBLEBEE: Intrinsics = Intrinsics {
        fx: 490.0,
        fy: 490.0,
        cx: 319.5,
        cy: 239.5,
        width: 640,
        height: 480,
    };

    /// A 640×480 camera with seed 001's 6 mm lens on 7.4 µm pixels (f = 811 px).
    pub const LENS_6MM: Intrinsics = Intrinsics {
        fx: 811.0,
        fy: 811.0,
        cx: 319.5,
        cy: 239.5,
        width: 640,
        height: 480,
    };

    /// The Azure Kinect's wide depth mode (1024×1024, 120° × 120°; seed 000 §6's camera) as
    /// a pinhole: the real mode is a fisheye, whose outer rays this overstretches.
    pub const AZURE_KINECT_WFOV: Intrinsics = Intrinsics {
        fx: 295.6,
        fy: 295.6,
        cx: 511.5,
        cy: 511.5,
        width: 1024,
        height: 1024,
    };

    /// Pixel coordinates of a point `[x, y, z]` in the optical frame (metres), or `None`
    /// behind the camera.
    pub fn project(&self, p_in_optical: [f64; 3]) -> Option<[f64; 2]> {
        let [x, y, z] = p_in_optical;
        (z > 1e-9).then(|| [self.fx * x / z + self.cx, self.fy * y / z + self.cy])
    }

    /// The unit-depth ray `[x/z, y/z, 1]` through pixel coordinates (u, v).
    pub fn ray(&self, u: f64, v: f64) -> [f64; 3] {
        [(u - self.cx) / self.fx, (v - self.cy) / self.fy, 1.0]
    }

    /// Checks the values, naming the first bad field.
    pub fn validate(&self) -> Result<(), String> {
        for (name, v) in [("fx", self.fx), ("fy", self.fy)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!(
                    "{name}: must be a positive focal length in pixels, got {v}"
                ));
            }
        }
        for (name, v) in [("cx", self.cx), ("cy", self.cy)] {
            if !v.is_finite() {
                return Err(format!("{name}: must be finite, got {v}"));
            }
        }
        if !(8..=8192).contains(&self.width) || !(8..=8192).contains(&self.height) {
            return Err(format!(
                "width × height must lie in 8..8192 pixels, got {} × {}",
                self.width, self.height
            ));
        }
        Ok(())
    }
}

/// The value of a depth pixel with no measurement, metres (ROS depth-image convention).
pub const INVALID_DEPTH_M: f32 = 0.0;

/// A metric depth image: distance along the optical axis per pixel, metres, row-major with
/// the top row first; [`INVALID_DEPTH_M`] where there is no return.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DepthImage {
    /// Time of the image, seconds.
    pub stamp_s: f64,
    /// Intrinsics the image is to be interpreted with (nominal, not necessarily true).
    pub intrinsics: Intrinsics,
    /// Depth per pixel, metres.
    pub depth_m: Vec<f32>,
}

impl DepthImage {
    /// Depth at pixel (u, v), metres.
    pub fn at(&self, u: u32, v: u32) -> f32 {
        self.depth_m[(v * self.intrinsics.width + u) as usize]
    }
}

/// An 8-bit RGB colour image, channels interleaved, row-major with the top row first.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ColourImage {
    /// Time of the image, seconds.
    pub stamp_s: f64,
    /// Intrinsics the image is to be interpreted with.
    pub intrinsics: Intrinsics,
    /// Red, green, blue of each pixel in turn.
    pub rgb: Vec<u8>,
}

/// An 8-bit grey-level image, row-major with the top row first.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GreyImage {
    /// Time of the image, seconds.
    pub stamp_s: f64,
    /// Intrinsics the image is to be interpreted with.
    pub intrinsics: Intrinsics,
    /// Grey levels.
    pub grey: Vec<u8>,
}

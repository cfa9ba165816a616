//! Sensor noise applied to rendered frames: grey-level Gaussian and shot noise with an
//! exposure gain, and a Kinect-like depth model — noise growing with the square of the
//! distance, no return at grazing incidence or on metal, mixed ("flying") pixels at depth
//! edges.

use crate::frame::Frame;
use doorsim_msgs::image::{INVALID_DEPTH_M, Intrinsics};
use rand::Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

/// Noise parameters; all zero is a perfect sensor.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CameraNoise {
    /// Gaussian read noise of the grey level, in grey levels (0–255).
    pub grey_sigma: f64,
    /// Photons per grey level for shot noise (Poisson, approximated as Gaussian); 0 for none.
    pub photons_per_level: f64,
    /// Depth noise σ at 1 m, metres; σ grows with z² (Khoshelham & Elberink 2012 give
    /// about 1.4 mm at 1 m for the Kinect v1).
    pub depth_sigma_at_1m_m: f64,
    /// Beyond this angle between the viewing ray and the surface normal a depth pixel
    /// has no return, degrees; 90 disables.
    pub max_incidence_deg: f64,
    /// At a depth jump larger than this fraction of the depth, the nearer pixel becomes a
    /// mix of both sides (a flying pixel) with probability one half; 0 disables.
    pub mixed_pixel_jump: f64,
    /// No depth return on specular surfaces (metal handles: seed 000 §1 reports depth
    /// cameras failing there).
    #[serde(default)]
    pub specular_no_return: bool,
}

impl Default for CameraNoise {
    fn default() -> Self {
        Self::NONE
    }
}

impl CameraNoise {
    /// A perfect sensor.
    pub const NONE: CameraNoise = CameraNoise {
        grey_sigma: 0.0,
        photons_per_level: 0.0,
        depth_sigma_at_1m_m: 0.0,
        max_incidence_deg: 90.0,
        mixed_pixel_jump: 0.0,
        specular_no_return: false,
    };

    /// A Kinect-v1-like RGB-D sensor.
    pub const KINECT_V1: CameraNoise = CameraNoise {
        grey_sigma: 2.0,
        photons_per_level: 20.0,
        depth_sigma_at_1m_m: 0.0014,
        max_incidence_deg: 78.0,
        mixed_pixel_jump: 0.05,
        specular_no_return: true,
    };

    /// Whether grey levels get noise.
    fn models_grey(&self) -> bool {
        self.grey_sigma > 0.0 || self.photons_per_level > 0.0
    }

    /// The noise's σ at each grey level: read and shot noise together, grey levels.
    fn level_sigmas(&self) -> [f64; 256] {
        std::array::from_fn(|level| {
            let level = level as f64;
            let shot = if self.photons_per_level > 0.0 {
                (level / self.photons_per_level).sqrt()
            } else {
                0.0
            };
            self.grey_sigma.hypot(shot)
        })
    }

    /// Grey `levels` (or one colour channel's) with read and shot noise drawn from `rng`,
    /// in order; `sigmas` from [`Self::level_sigmas`].
    fn add_level_noise<R: Rng + ?Sized>(sigmas: &[f64; 256], levels: &mut [u8], rng: &mut R) {
        for g in levels {
            let n: f64 = StandardNormal.sample(rng);
            let level = f64::from(*g);
            *g = (level + sigmas[usize::from(*g)] * n)
                .round()
                .clamp(0.0, 255.0) as u8;
        }
    }

    /// Applies the grey-level noise model to each channel of `frame`'s colour image (if it
    /// has one), drawing from `rng`: a stream of its own, so that a camera's grey and
    /// depth images are the same whether or not it also gives colour.
    pub fn apply_colour<R: Rng + ?Sized>(&self, frame: &mut Frame, rng: &mut R) {
        if self.models_grey() {
            Self::add_level_noise(&self.level_sigmas(), &mut frame.rgb, rng);
        }
    }

    /// Applies the noise to `frame` (rendered with intrinsics `k`), drawing from `rng`;
    /// its colour image is left to [`CameraNoise::apply_colour`].
    pub fn apply<R: Rng + ?Sized>(&self, frame: &mut Frame, k: &Intrinsics, rng: &mut R) {
        let (w, h) = (frame.width as usize, frame.height as usize);
        if self.models_grey() {
            Self::add_level_noise(&self.level_sigmas(), &mut frame.grey, rng);
        }
        if !self.models_depth() {
            return;
        }
        if self.specular_no_return {
            // Before anything else, so that neighbours see the handle as no return too.
            for i in 0..frame.depth_m.len() {
                if frame.is_specular(i) {
                    frame.depth_m[i] = INVALID_DEPTH_M;
                }
            }
        }
        let clean = frame.depth_m.clone();
        let at = |u: usize, v: usize| clean[v * w + u];
        // Each pixel's ray, once per column and row: `k.ray(u, v)` is [xs[u], ys[v], 1].
        let xs: Vec<f64> = (0..w).map(|u| k.ray(u as f64, 0.0)[0]).collect();
        let ys: Vec<f64> = (0..h).map(|v| k.ray(0.0, v as f64)[1]).collect();
        let point = |u: usize, v: usize| {
            let z = f64::from(at(u, v));
            [xs[u] * z, ys[v] * z, z]
        };
        let cos_limit = self.max_incidence_deg.to_radians().cos();
        for v in 0..h {
            for u in 0..w {
                let i = v * w + u;
                let z = at(u, v);
                if z == INVALID_DEPTH_M {
                    continue;
                }
                let (u1, v1) = (
                    if u + 1 < w { u + 1 } else { u - 1 },
                    if v + 1 < h { v + 1 } else { v - 1 },
                );
                let (zu, zv) = (at(u1, v), at(u, v1));
                if self.mixed_pixel_jump > 0.0 {
                    for zn in [zu, zv] {
                        if zn != INVALID_DEPTH_M
                            && (zn - z) > self.mixed_pixel_jump as f32 * z
                            && rng.random_bool(0.5)
                        {
                            let t: f32 = rng.random_range(0.2..0.8);
                            frame.depth_m[i] = z + t * (zn - z);
                        }
                    }
                }
                if self.max_incidence_deg < 90.0 && zu != INVALID_DEPTH_M && zv != INVALID_DEPTH_M {
                    let (p, pu, pv) = (point(u, v), point(u1, v), point(u, v1));
                    let a = [pu[0] - p[0], pu[1] - p[1], pu[2] - p[2]];
                    let b = [pv[0] - p[0], pv[1] - p[1], pv[2] - p[2]];
                    let n = [
                        a[1] * b[2] - a[2] * b[1],
                        a[2] * b[0] - a[0] * b[2],
                        a[0] * b[1] - a[1] * b[0],
                    ];
                    let n_len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
                    let p_len = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
                    // Across a depth edge the "normal" is nearly perpendicular to the ray too:
                    // such pixels lose their return as well, as on a real structured-light
                    // sensor.
                    if n_len > 0.0 && p_len > 0.0 {
                        let cos = (n[0] * p[0] + n[1] * p[1] + n[2] * p[2]).abs() / (n_len * p_len);
                        if cos < cos_limit {
                            frame.depth_m[i] = INVALID_DEPTH_M;
                            continue;
                        }
                    }
                }
                if self.depth_sigma_at_1m_m > 0.0 && frame.depth_m[i] != INVALID_DEPTH_M {
                    let d = f64::from(frame.depth_m[i]);
                    let n: f64 = StandardNormal.sample(rng);
                    frame.depth_m[i] = (d + self.depth_sigma_at_1m_m * d * d * n).max(1e-3) as f32;
                }
            }
        }
        // The specular flag describes the rendered surface, not a measurement: a sensor's
        // depth carries none.
        for d in &mut frame.depth_m {
            *d = f32::from_bits(d.to_bits() & !1);
        }
    }

    /// Whether any part of the depth model is on.
    fn models_depth(&self) -> bool {
        self.depth_sigma_at_1m_m > 0.0
            || self.max_incidence_deg < 90.0
            || self.mixed_pixel_jump > 0.0
            || self.specular_no_return
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    fn flat(z: f32) -> Frame {
        Frame {
            width: 64,
            height: 48,
            grey: vec![128; 64 * 48],
            depth_m: vec![z; 64 * 48],
            rgb: Vec::new(),
        }
    }

    const K: Intrinsics = Intrinsics {
        fx: 52.5,
        fy: 52.5,
        cx: 31.5,
        cy: 23.5,
        width: 64,
        height: 48,
    };

    fn std_dev(values: &[f32], mean: f32) -> f64 {
        (values
            .iter()
            .map(|v| f64::from(v - mean).powi(2))
            .sum::<f64>()
            / values.len() as f64)
            .sqrt()
    }

    #[test]
    fn no_noise_changes_nothing() {
        let mut frame = flat(2.0);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        CameraNoise::NONE.apply(&mut frame, &K, &mut rng);
        assert_eq!(frame, flat(2.0));
    }

    #[test]
    fn depth_noise_grows_with_the_square_of_the_distance() {
        let noise = CameraNoise {
            depth_sigma_at_1m_m: 0.0014,
            ..CameraNoise::NONE
        };
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2);
        let mut near = flat(1.0);
        let mut far = flat(3.0);
        noise.apply(&mut near, &K, &mut rng);
        noise.apply(&mut far, &K, &mut rng);
        let (s1, s3) = (std_dev(&near.depth_m, 1.0), std_dev(&far.depth_m, 3.0));
        assert!((s1 - 0.0014).abs() < 0.0002, "{s1}");
        assert!((s3 / s1 - 9.0).abs() < 1.0, "{s3} / {s1}");
    }

    #[test]
    fn grazing_surfaces_return_nothing() {
        // A floor 1.2 m below the camera (optical y down): z = h / y_n below the horizon.
        let h = 1.2;
        let mut frame = flat(0.0);
        for v in 0..48usize {
            for u in 0..64usize {
                let [_, y_n, _] = K.ray(u as f64, v as f64);
                frame.depth_m[v * 64 + u] = if y_n > 0.0 {
                    (h / y_n) as f32
                } else {
                    INVALID_DEPTH_M
                };
            }
        }
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let limit = 78f64;
        CameraNoise {
            max_incidence_deg: limit,
            ..CameraNoise::NONE
        }
        .apply(&mut frame, &K, &mut rng);
        // The incidence angle's cosine at a pixel is y_n / |ray|; beyond the limit: no return.
        let mut wrong = 0;
        for v in 0..47usize {
            for u in 0..63usize {
                let [x_n, y_n, _] = K.ray(u as f64, v as f64);
                if y_n <= 0.0 {
                    continue;
                }
                let cos = y_n / (x_n * x_n + y_n * y_n + 1.0).sqrt();
                let margin = 0.03;
                let valid = frame.depth_m[v * 64 + u] != INVALID_DEPTH_M;
                if (cos < limit.to_radians().cos() - margin && valid)
                    || (cos > limit.to_radians().cos() + margin && !valid)
                {
                    wrong += 1;
                }
            }
        }
        assert_eq!(wrong, 0);
        let invalid = frame
            .depth_m
            .iter()
            .filter(|d| **d == INVALID_DEPTH_M)
            .count();
        assert!(invalid > 24 * 64 + 64, "{invalid}: grazing rows kept");
        // A wall facing the camera keeps every return.
        let mut wall = flat(2.0);
        CameraNoise {
            max_incidence_deg: limit,
            ..CameraNoise::NONE
        }
        .apply(&mut wall, &K, &mut rng);
        assert!(wall.depth_m.iter().all(|d| *d == 2.0));
    }
}

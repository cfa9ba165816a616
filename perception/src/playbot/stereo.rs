//! Seed 002 §4.2: the keyslot's depth from the Bumblebee's rectified stereo pair. A patch
//! about the keyslot in the left image is matched along the same row of the right image by
//! zero-mean normalised cross-correlation (insensitive to the two cameras' own exposure),
//! the best disparity refined to a fraction of a pixel by a parabola, and the depth is
//! Z = f·B / d.

use crate::corners::GreyView;

/// Stereo matching settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StereoMatch {
    /// Half the patch's width and height, pixels.
    pub half_px: [usize; 2],
    /// Depths searched, metres (near, far).
    pub depth_range_m: [f64; 2],
    /// The best correlation must reach this.
    pub min_zncc: f64,
}

impl Default for StereoMatch {
    fn default() -> Self {
        Self {
            half_px: [10, 14],
            depth_range_m: [0.2, 2.5],
            min_zncc: 0.8,
        }
    }
}

/// Zero-mean normalised cross-correlation of the patches about `(ul, v)` in `left` and
/// `(ur, v)` in `right`; `None` where a patch leaves its image or is flat.
fn zncc(
    left: GreyView<'_>,
    right: GreyView<'_>,
    ul: usize,
    ur: usize,
    v: usize,
    [hw, hh]: [usize; 2],
) -> Option<f64> {
    let fits =
        |u: usize, g: &GreyView<'_>| u >= hw && u + hw < g.width && v >= hh && v + hh < g.height;
    if !(fits(ul, &left) && fits(ur, &right)) {
        return None;
    }
    let n = ((2 * hw + 1) * (2 * hh + 1)) as f64;
    let (mut sl, mut sr, mut sll, mut srr, mut slr) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for y in v - hh..=v + hh {
        for dx in 0..=2 * hw {
            let a = f64::from(left.grey[y * left.width + ul - hw + dx]);
            let b = f64::from(right.grey[y * right.width + ur - hw + dx]);
            sl += a;
            sr += b;
            sll += a * a;
            srr += b * b;
            slr += a * b;
        }
    }
    let cov = slr - sl * sr / n;
    let var = (sll - sl * sl / n) * (srr - sr * sr / n);
    (var > 1e-6).then(|| cov / var.sqrt())
}

/// The disparity (left column minus right column, pixels) of the patch about `at` in
/// `left` for a pair with focal length `fx` px and baseline `baseline_m`, within the depth
/// range of `m`; `None` when no match reaches `m.min_zncc` or the best lies at the range's
/// end.
pub fn disparity(
    left: GreyView<'_>,
    right: GreyView<'_>,
    at: [f64; 2],
    fx: f64,
    baseline_m: f64,
    m: &StereoMatch,
) -> Option<f64> {
    let (u, v) = (at[0].round() as usize, at[1].round() as usize);
    let fb = fx * baseline_m;
    let lo = (fb / m.depth_range_m[1]).floor().max(0.0) as usize;
    let hi = (fb / m.depth_range_m[0]).ceil() as usize;
    let scores: Vec<(usize, f64)> = (lo..=hi.min(u))
        .filter_map(|d| zncc(left, right, u, u - d, v, m.half_px).map(|s| (d, s)))
        .collect();
    let (i, &(d, best)) = scores
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.1.total_cmp(&b.1.1).then(b.0.cmp(&a.0)))?;
    if best < m.min_zncc || i == 0 || i + 1 == scores.len() {
        return None;
    }
    let (before, after) = (scores[i - 1].1, scores[i + 1].1);
    let curvature = before - 2.0 * best + after;
    let offset = if curvature < 0.0 {
        0.5 * (before - after) / curvature
    } else {
        0.0
    };
    Some(d as f64 + offset.clamp(-0.5, 0.5))
}

/// Depth along the optical axis of a disparity `d` px, metres.
pub fn depth_from_disparity(fx: f64, baseline_m: f64, d: f64) -> f64 {
    fx * baseline_m / d.max(1e-9)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A smoothly textured pair: the right image is the left shifted `shift` px left.
    fn pair(shift: f64) -> (Vec<u8>, Vec<u8>, usize, usize) {
        let (w, h) = (200usize, 80usize);
        let texture = |x: f64, y: f64| {
            128.0
                + 60.0 * (0.21 * x + 0.05 * y).sin()
                + 40.0 * (0.13 * x - 0.17 * y).sin()
                + 20.0 * (0.017 * x).sin()
        };
        let left = (0..w * h)
            .map(|i| texture((i % w) as f64, (i / w) as f64) as u8)
            .collect();
        let right = (0..w * h)
            .map(|i| texture((i % w) as f64 + shift, (i / w) as f64) as u8)
            .collect();
        (left, right, w, h)
    }

    #[test]
    fn a_shifted_texture_gives_its_shift_as_disparity_and_depth_fb_over_d() {
        let (l, r, w, h) = pair(37.4);
        fn view(g: &[u8], width: usize, height: usize) -> GreyView<'_> {
            GreyView {
                width,
                height,
                grey: g,
            }
        }
        let m = StereoMatch {
            depth_range_m: [0.5, 5.0],
            ..StereoMatch::default()
        };
        // f·B = 58.8 px·m: 37.4 px is 1.57 m.
        let d = disparity(
            view(&l, w, h),
            view(&r, w, h),
            [120.0, 40.0],
            490.0,
            0.12,
            &m,
        );
        assert!(d.is_some_and(|d| (d - 37.4).abs() < 0.25), "{d:?}");
        let z = depth_from_disparity(490.0, 0.12, 37.4);
        assert!((z - 58.8 / 37.4).abs() < 1e-12);
    }

    #[test]
    fn a_flat_patch_has_no_disparity() {
        let flat = vec![100u8; 200 * 80];
        let view = GreyView {
            width: 200,
            height: 80,
            grey: &flat,
        };
        assert_eq!(
            disparity(
                view,
                view,
                [120.0, 40.0],
                490.0,
                0.12,
                &StereoMatch::default()
            ),
            None
        );
    }
}

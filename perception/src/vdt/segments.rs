//! Image line segments: extraction with LSD and the small geometry the matching needs.
//!
//! Seed 001 extracts line segments from the grey image (§3.1 state 2, §3.3); here the
//! `lsdetect` crate's LSD (Grompone von Gioi et al., IPOL 2012) finds them, and pieces
//! of one edge that LSD broke apart (noise, an occluder, a texture seam) are joined again
//! so that the length filter of §3.3 judges whole edges.

use super::upright;
use doorsim_msgs::image::GreyImage;

/// A line segment in image coordinates (pixels; u right, v down), ends ordered top to
/// bottom (`top[1] <= bottom[1]`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImageSegment {
    /// Upper end, pixels.
    pub top: [f64; 2],
    /// Lower end, pixels.
    pub bottom: [f64; 2],
}

impl ImageSegment {
    /// The segment between two ends in any order, pixels.
    pub fn new(a: [f64; 2], b: [f64; 2]) -> Self {
        if a[1] <= b[1] {
            Self { top: a, bottom: b }
        } else {
            Self { top: b, bottom: a }
        }
    }

    /// Length, pixels.
    pub fn length(&self) -> f64 {
        (self.bottom[0] - self.top[0]).hypot(self.bottom[1] - self.top[1])
    }

    /// Angle from the image's vertical, radians in (−π/2, π/2] (positive leans right
    /// going down).
    pub fn tilt_rad(&self) -> f64 {
        (self.bottom[0] - self.top[0]).atan2(self.bottom[1] - self.top[1])
    }

    /// Mean horizontal position of the two ends, pixels (seed 001 §3.3's
    /// `0.5·(x₀ + x₁)`).
    pub fn mid_u(&self) -> f64 {
        0.5 * (self.top[0] + self.bottom[0])
    }

    /// Horizontal position at image row `v`, on the segment's line, pixels.
    pub fn u_at(&self, v: f64) -> f64 {
        let dv = self.bottom[1] - self.top[1];
        if dv.abs() < 1e-9 {
            return self.mid_u();
        }
        self.top[0] + (v - self.top[1]) * (self.bottom[0] - self.top[0]) / dv
    }

    /// Length of the overlap of the two segments' row ranges, pixels (≤ 0: none).
    pub fn row_overlap(&self, other: &Self) -> f64 {
        self.bottom[1].min(other.bottom[1]) - self.top[1].max(other.top[1])
    }
}

/// LSD's working scale: it first shrinks the image by this factor against noise.
const LSD_SCALE: f64 = 0.8;

/// The line segments of a grey image, pixels: LSD's (by decreasing gradient), then the
/// faint near-upright edges only [`upright`](super::upright) finds. Segments along the
/// border of the region the lens left without data are dropped.
pub fn extract(image: &GreyImage) -> Vec<ImageSegment> {
    let (w, h) = (
        image.intrinsics.width as usize,
        image.intrinsics.height as usize,
    );
    let stretched = stretch_contrast(&image.grey);
    // The only failure is a buffer of the wrong size: then there is nothing to extract.
    let found = lsdetect::detect(&stretched, w, h, LSD_SCALE).unwrap_or_default();
    let mut segments: Vec<ImageSegment> = found
        .iter()
        .map(|s| ImageSegment::new([s.x1, s.y1], [s.x2, s.y2]))
        .filter(|s| !along_no_data(&image.grey, w, s))
        .collect();
    let faint = upright::extract_upright(&image.grey, w, h, &upright::UprightConfig::default());
    // Where LSD's pieces cover most of an edge its sub-pixel ends are kept (the pieces
    // are joined later); the band detector's columns are whole pixels on a sharp step.
    // Where they cover less, the band detector's whole edge replaces them.
    for f in faint {
        let rows = (f.bottom[1] - f.top[1]).max(1.0);
        let covered: f64 = segments
            .iter()
            .filter(|s| along(&f, s))
            .map(|s| f.row_overlap(s))
            .sum();
        if covered >= 0.5 * rows {
            continue;
        }
        segments.retain(|s| !along(&f, s));
        segments.push(f);
    }
    segments
}

/// Whether some of `b` lies within [`SAME_EDGE_PX`] of `a`'s line, at rows both span.
fn along(a: &ImageSegment, b: &ImageSegment) -> bool {
    if a.row_overlap(b) <= 0.0 {
        return false;
    }
    let v = 0.5 * (a.top[1].max(b.top[1]) + a.bottom[1].min(b.bottom[1]));
    (a.u_at(v) - b.u_at(v)).abs() < SAME_EDGE_PX
}

/// Two segments closer than this are one edge, pixels.
const SAME_EDGE_PX: f64 = 2.5;

/// Whether both ends of `s` lie within [`SAME_EDGE_PX`] of the border of the region
/// without data (exact zeros reaching the image's side, as a barrel-distorted image's
/// corners are): the lens's border, not the scene's.
fn along_no_data(grey: &[u8], width: usize, s: &ImageSegment) -> bool {
    let near = |p: [f64; 2]| {
        let v = (p[1].round().max(0.0) as usize).min(grey.len() / width.max(1) - 1);
        let (lo, hi) = upright::valid_span(&grey[v * width..(v + 1) * width]);
        (p[0] - lo as f64).abs() < SAME_EDGE_PX || (p[0] - hi as f64).abs() < SAME_EDGE_PX
    };
    near(s.top) && near(s.bottom)
}

/// Fraction of the pixels left out at each end of the grey range when it is stretched.
const STRETCH_TAIL: f64 = 0.005;

/// The image with its grey range (between the [`STRETCH_TAIL`] quantiles) stretched
/// linearly onto 0–255. LSD's gradient threshold is absolute (Grompone von Gioi et al.
/// §2.1: ρ = q / sin τ with q = 2 grey levels), so a low-contrast door (seed 001 §2.3:
/// a frame painted like its wall) would otherwise fall under it; the a-contrario
/// validation, not this threshold, is what rejects the amplified noise.
fn stretch_contrast(grey: &[u8]) -> Vec<u8> {
    let mut histogram = [0usize; 256];
    for &g in grey {
        histogram[usize::from(g)] += 1;
    }
    let tail = (STRETCH_TAIL * grey.len() as f64) as usize;
    let quantile = |from_top: bool| {
        let mut seen = 0;
        let levels: Vec<usize> = if from_top {
            (0..256).rev().collect()
        } else {
            (0..256).collect()
        };
        for level in levels {
            seen += histogram[level];
            if seen > tail {
                return level as f64;
            }
        }
        if from_top { 255.0 } else { 0.0 }
    };
    let (low, high) = (quantile(false), quantile(true));
    if high - low < 1.0 {
        return grey.to_vec();
    }
    let gain = 255.0 / (high - low);
    grey.iter()
        .map(|&g| ((f64::from(g) - low) * gain).round().clamp(0.0, 255.0) as u8)
        .collect()
}

/// Joins near-vertical pieces of one edge: same tilt within `max_tilt_diff_rad`, the lower
/// piece's top within `max_offset_px` of the upper piece's line, and a vertical gap of at
/// most `max_gap_px`. Keeps the input order of the first piece of each chain.
pub fn join_collinear(
    segments: &[ImageSegment],
    max_tilt_diff_rad: f64,
    max_offset_px: f64,
    max_gap_px: f64,
) -> Vec<ImageSegment> {
    let mut order: Vec<usize> = (0..segments.len()).collect();
    order.sort_by(|&a, &b| segments[a].top[1].total_cmp(&segments[b].top[1]));
    let mut chains: Vec<ImageSegment> = Vec::with_capacity(segments.len());
    for &i in &order {
        let s = segments[i];
        let joins = |c: &ImageSegment| {
            (c.tilt_rad() - s.tilt_rad()).abs() < max_tilt_diff_rad
                && (c.u_at(s.top[1]) - s.top[0]).abs() < max_offset_px
                && s.top[1] - c.bottom[1] < max_gap_px
                && s.bottom[1] > c.bottom[1]
        };
        match chains.iter_mut().find(|c| joins(c)) {
            Some(c) => c.bottom = s.bottom,
            None => chains.push(s),
        }
    }
    chains
}

#[cfg(test)]
mod tests {
    use super::*;
    use doorsim_msgs::image::Intrinsics;

    fn image_with_vertical_bars(bars: &[(usize, usize, u8)], background: u8) -> GreyImage {
        let k = Intrinsics::LENS_6MM;
        let (w, h) = (k.width as usize, k.height as usize);
        let mut grey = vec![background; w * h];
        for v in 40..h - 40 {
            for &(u0, u1, level) in bars {
                grey[v * w + u0..v * w + u1].fill(level);
            }
        }
        GreyImage {
            stamp_s: 0.0,
            intrinsics: k,
            grey,
        }
    }

    #[test]
    fn lsd_finds_both_long_vertical_edges_of_a_dark_bar() {
        let image = image_with_vertical_bars(&[(300, 340, 60)], 160);
        let long: Vec<_> = extract(&image)
            .into_iter()
            .filter(|s| s.length() > 300.0 && s.tilt_rad().abs() < 0.02)
            .collect();
        let mut us: Vec<f64> = long.iter().map(|s| s.mid_u()).collect();
        us.sort_by(f64::total_cmp);
        assert_eq!(us.len(), 2, "{long:?}");
        assert!(
            (us[0] - 300.0).abs() < 1.5 && (us[1] - 340.0).abs() < 1.5,
            "{us:?}"
        );
    }

    #[test]
    fn a_low_contrast_bar_is_found_once_the_grey_range_is_stretched() {
        // Five grey levels of contrast with ±1 level of noise: under LSD's fixed
        // gradient threshold (5.2 levels) on the raw image.
        let mut image = image_with_vertical_bars(&[(300, 340, 125)], 130);
        let mut state = 12345u32;
        for g in &mut image.grey {
            state = state.wrapping_mul(1_103_515_245).wrapping_add(12345);
            *g = g
                .saturating_add(((state >> 16) % 3) as u8)
                .saturating_sub(1);
        }
        let long = |found: &[ImageSegment]| {
            found
                .iter()
                .filter(|s| s.length() > 300.0 && s.tilt_rad().abs() < 0.02)
                .count()
        };
        let raw: Vec<ImageSegment> = lsdetect::detect(&image.grey, 640, 480, LSD_SCALE)
            .unwrap_or_default()
            .iter()
            .map(|s| ImageSegment::new([s.x1, s.y1], [s.x2, s.y2]))
            .collect();
        let joined = |found: &[ImageSegment]| join_collinear(found, 0.035, 2.5, 25.0);
        assert_eq!(long(&joined(&raw)), 0);
        assert_eq!(long(&joined(&extract(&image))), 2);
    }

    /// A rendered `seed001_short_range` frame, measured: the lock jamb stood 5 grey
    /// levels darker than the wall beside it in 3.4 levels of pixel noise, and LSD found
    /// nothing there; the barrel-distorted image's black corners gave two edges the height
    /// of the image.
    #[test]
    fn a_jamb_five_levels_off_its_wall_in_camera_noise_is_extracted_and_the_lens_border_is_not() {
        let mut image = image_with_vertical_bars(&[(400, 640, 116)], 121);
        let mut rng = 2024u64;
        for (i, g) in image.grey.iter_mut().enumerate() {
            if i % 640 >= 634 {
                *g = 0;
                continue;
            }
            // The sum of four uniform draws: σ ≈ 3.5 levels.
            let mut n = 0.0;
            for _ in 0..4 {
                rng = rng.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1);
                n += (rng >> 40) as f64 / (1u64 << 24) as f64 - 0.5;
            }
            *g = (f64::from(*g) + 6.0 * n).round().clamp(1.0, 255.0) as u8;
        }
        let long = |found: &[ImageSegment]| -> Vec<f64> {
            found
                .iter()
                .filter(|s| s.length() > 300.0 && s.tilt_rad().abs() < 0.02)
                .map(|s| s.mid_u())
                .collect()
        };
        let lsd: Vec<ImageSegment> =
            lsdetect::detect(&stretch_contrast(&image.grey), 640, 480, LSD_SCALE)
                .unwrap_or_default()
                .iter()
                .map(|s| ImageSegment::new([s.x1, s.y1], [s.x2, s.y2]))
                .collect();
        let joined = |found: &[ImageSegment]| join_collinear(found, 0.035, 2.5, 25.0);
        assert!(
            long(&joined(&lsd)).iter().all(|u| (u - 400.0).abs() > 3.0),
            "LSD alone finds the jamb: the test no longer shows the gain"
        );
        let found = long(&joined(&extract(&image)));
        assert_eq!(found.len(), 1, "{found:?}");
        assert!((found[0] - 400.0).abs() < 1.0, "{found:?}");
    }

    #[test]
    fn stretching_maps_the_grey_range_onto_the_full_range() {
        let grey: Vec<u8> = (0..1000).map(|i| 100 + (i % 21) as u8).collect();
        let out = stretch_contrast(&grey);
        assert_eq!(out.iter().min(), Some(&0));
        assert_eq!(out.iter().max(), Some(&255));
        assert_eq!(stretch_contrast(&[7; 10]), vec![7; 10]);
    }

    #[test]
    fn pieces_of_one_edge_are_joined_and_a_parallel_edge_is_not() {
        let pieces = [
            ImageSegment::new([100.0, 10.0], [100.5, 100.0]),
            ImageSegment::new([100.6, 110.0], [101.0, 200.0]),
            ImageSegment::new([140.0, 10.0], [140.0, 200.0]),
        ];
        let joined = join_collinear(&pieces, 0.05, 2.0, 20.0);
        assert_eq!(joined.len(), 2, "{joined:?}");
        assert_eq!(joined[0].top, [100.0, 10.0]);
        assert_eq!(joined[0].bottom, [101.0, 200.0]);
    }

    #[test]
    fn row_overlap_and_u_at_follow_the_segment_line() {
        let a = ImageSegment::new([0.0, 100.0], [10.0, 0.0]);
        assert_eq!(a.top, [10.0, 0.0]);
        assert!((a.u_at(50.0) - 5.0).abs() < 1e-12);
        let b = ImageSegment::new([20.0, 80.0], [20.0, 300.0]);
        assert!((a.row_overlap(&b) - 20.0).abs() < 1e-12);
    }
}

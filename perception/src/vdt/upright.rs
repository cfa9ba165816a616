//! Near-upright edges too faint for LSD: horizontal gradients summed over bands of rows,
//! peaks above the band's own noise, and peaks linked down the image by region growing.
//!
//! Seed 001 §2.3's doors show "only a weak contrast to the embedding walls": a jamb
//! painted like its wall differs from it only by shading, a few grey levels. With a
//! camera's noise of about as many levels per pixel, LSD's per-pixel gradient orientations
//! (Grompone von Gioi et al. §2) are too noisy to grow a region along such an edge. §3.3
//! matches only the non-horizontal edges of the frame, which span much of the image
//! height, so this detector integrates along the image's vertical before it decides:
//! summed over a band of `h` rows, the noise falls by `√h` while the step stays. A peak
//! must stand [`UprightConfig::min_snr`] band noise levels (estimated robustly from the
//! band's own profile) above zero; peaks of one sign in consecutive bands within a few
//! pixels are one edge, and an edge needs [`UprightConfig::min_bands`] bands. Tilts up to
//! about `atan(max_step_px / band_rows)` and a lens's gentle curvature are followed band
//! by band; the segment is the least-squares line through the peaks.
//!
//! Pixels the lens left without data (exact zeros reaching the image border, as a
//! barrel-distorted image's corners are) give no gradient, so the border of that region
//! is no edge.

use super::segments::ImageSegment;

/// The detector's settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UprightConfig {
    /// Rows per band, pixels.
    pub band_rows: usize,
    /// Smallest peak over the band's noise (standard deviations of the band sums).
    pub min_snr: f64,
    /// Fewest consecutive bands an edge spans.
    pub min_bands: usize,
    /// Largest column change of an edge from one band to the next, pixels.
    pub max_step_px: f64,
    /// Bands an edge may miss between two of its peaks (noise, a small occluder).
    pub max_gap_bands: usize,
    /// Smallest step a peak stands for whatever the noise, grey levels (a noise-free
    /// image's flat profile would otherwise make every ripple a peak).
    pub min_step_levels: f64,
}

impl Default for UprightConfig {
    fn default() -> Self {
        Self {
            band_rows: 24,
            min_snr: 4.5,
            min_bands: 4,
            max_step_px: 2.5,
            max_gap_bands: 1,
            min_step_levels: 1.5,
        }
    }
}

/// A peak of one band's summed gradient.
#[derive(Debug, Clone, Copy)]
struct Peak {
    /// Column, sub-pixel, pixels.
    u: f64,
    /// Sign of the gradient (dark to bright going right is positive).
    positive: bool,
}

/// The near-upright edges of a `width`×`height` grey image (row-major), pixels.
pub fn extract_upright(
    grey: &[u8],
    width: usize,
    height: usize,
    cfg: &UprightConfig,
) -> Vec<ImageSegment> {
    if grey.len() != width * height || width < 8 || cfg.band_rows == 0 {
        return Vec::new();
    }
    let bands = height / cfg.band_rows;
    let peaks: Vec<Vec<Peak>> = (0..bands)
        .map(|b| {
            let (profile, counted) = band_profile(grey, width, b * cfg.band_rows, cfg.band_rows);
            band_peaks(&profile, &counted, cfg)
        })
        .collect();
    link(&peaks, cfg)
}

/// The band's horizontal step response per column: the mean of the two columns right of
/// `u` minus the two left of it, summed over the band's rows; zero where any of the four
/// lies in the no-data region; and whether each column had any data.
fn band_profile(grey: &[u8], width: usize, first_row: usize, rows: usize) -> (Vec<f64>, Vec<bool>) {
    let mut sums = vec![0.0; width];
    let mut counted = vec![false; width];
    for row in grey.chunks_exact(width).skip(first_row).take(rows) {
        let (lo, hi) = valid_span(row);
        for u in (lo + 2).max(2)..hi.saturating_sub(2).min(width - 2) {
            let right = f64::from(row[u + 1]) + f64::from(row[u + 2]);
            let left = f64::from(row[u - 1]) + f64::from(row[u - 2]);
            sums[u] += 0.5 * (right - left);
            counted[u] = true;
        }
    }
    (sums, counted)
}

/// The row's columns with data: from the first to past the last that is not a zero run
/// reaching the border.
pub(super) fn valid_span(row: &[u8]) -> (usize, usize) {
    let lo = row.iter().position(|&g| g != 0).unwrap_or(row.len());
    let hi = row.iter().rposition(|&g| g != 0).map_or(lo, |i| i + 1);
    (lo, hi)
}

/// The profile's local extrema above `min_snr` robust noise levels, with sub-pixel
/// columns.
fn band_peaks(profile: &[f64], counted: &[bool], cfg: &UprightConfig) -> Vec<Peak> {
    let mut magnitudes: Vec<f64> = profile
        .iter()
        .zip(counted)
        .filter(|(_, c)| **c)
        .map(|(s, _)| s.abs())
        .collect();
    if magnitudes.len() < 16 {
        return Vec::new();
    }
    let mid = magnitudes.len() / 2;
    let (_, median, _) = magnitudes.select_nth_unstable_by(mid, f64::total_cmp);
    // The median of |N(0, σ²)| is 0.6745 σ.
    let floor = cfg.min_step_levels * cfg.band_rows as f64;
    let threshold = (cfg.min_snr * *median / 0.6745).max(floor);
    let mut peaks = Vec::new();
    for u in 2..profile.len().saturating_sub(2) {
        let s = profile[u];
        let a = s.abs();
        let is_max = (u - 2..=u + 2)
            .all(|j| j == u || profile[j].abs() < a || (profile[j].abs() == a && j > u));
        if a < threshold || !is_max {
            continue;
        }
        let (l, r) = (profile[u - 1].abs(), profile[u + 1].abs());
        let curvature = l - 2.0 * a + r;
        let offset = if curvature < 0.0 {
            0.5 * (l - r) / curvature
        } else {
            0.0
        };
        peaks.push(Peak {
            u: u as f64 + offset.clamp(-0.5, 0.5) + 0.5,
            positive: s > 0.0,
        });
    }
    peaks
}

/// An edge being grown down the image: its peaks' (row, column).
struct Chain {
    positive: bool,
    points: Vec<(f64, f64)>,
    last_band: usize,
}

/// Links peaks of one sign in consecutive bands (up to `max_gap_bands` missed) into edges
/// of at least `min_bands`.
fn link(peaks: &[Vec<Peak>], cfg: &UprightConfig) -> Vec<ImageSegment> {
    let rows = cfg.band_rows as f64;
    let mut open: Vec<Chain> = Vec::new();
    let mut done: Vec<Chain> = Vec::new();
    for (b, band) in peaks.iter().enumerate() {
        let v = (b as f64 + 0.5) * rows;
        let mut taken = vec![false; open.len()];
        let mut started = Vec::new();
        for p in band {
            let best = open
                .iter()
                .enumerate()
                .filter(|(i, c)| !taken[*i] && c.positive == p.positive && c.last_band < b)
                .map(|(i, c)| (i, (predicted_u(c, v) - p.u).abs()))
                .filter(|&(_, d)| d <= cfg.max_step_px)
                .min_by(|a, b| a.1.total_cmp(&b.1));
            match best {
                Some((i, _)) => {
                    taken[i] = true;
                    open[i].points.push((v, p.u));
                    open[i].last_band = b;
                }
                None => started.push(Chain {
                    positive: p.positive,
                    points: vec![(v, p.u)],
                    last_band: b,
                }),
            }
        }
        let (alive, ended): (Vec<Chain>, Vec<Chain>) = open
            .into_iter()
            .partition(|c| c.last_band + cfg.max_gap_bands >= b);
        done.extend(ended);
        open = alive;
        open.extend(started);
    }
    done.extend(open);
    done.iter()
        .filter(|c| c.points.len() >= cfg.min_bands)
        .filter_map(|c| fit_segment(&c.points, 0.5 * rows))
        .collect()
}

/// Where the chain's edge crosses row `v`: extrapolated from its last two peaks.
fn predicted_u(c: &Chain, v: f64) -> f64 {
    match c.points.as_slice() {
        [.., (v0, u0), (v1, u1)] => u1 + (u1 - u0) * (v - v1) / (v1 - v0).max(1.0),
        [.., (_, u)] => *u,
        [] => f64::NAN,
    }
}

/// The least-squares line `u = a + b·v` through the peaks, from half a band above the
/// first to half a band below the last, pixels.
fn fit_segment(points: &[(f64, f64)], half_band: f64) -> Option<ImageSegment> {
    let n = points.len() as f64;
    let (mv, mu) = points
        .iter()
        .fold((0.0, 0.0), |(a, b), (v, u)| (a + v / n, b + u / n));
    let (svv, svu) = points.iter().fold((0.0, 0.0), |(a, b), (v, u)| {
        (a + (v - mv) * (v - mv), b + (v - mv) * (u - mu))
    });
    if svv <= 0.0 {
        return None;
    }
    let slope = svu / svv;
    let (top, bottom) = (points.first()?.0 - half_band, points.last()?.0 + half_band);
    let at = |v: f64| [mu + slope * (v - mv), v];
    Some(ImageSegment::new(at(top), at(bottom)))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 640×480 image of `background` with columns `[u0, u1)` at `level` over rows
    /// 40..440, and uniform noise of ±`noise` levels from a fixed LCG.
    fn bar_image(u0: usize, u1: usize, level: u8, background: u8, noise: u32) -> Vec<u8> {
        let (w, h) = (640, 480);
        let mut grey = vec![background; w * h];
        for v in 40..440 {
            grey[v * w + u0..v * w + u1].fill(level);
        }
        let mut state = 99u32;
        for g in &mut grey {
            state = state.wrapping_mul(1_103_515_245).wrapping_add(12345);
            let n = ((state >> 16) % (2 * noise + 1)) as i32 - noise as i32;
            *g = (i32::from(*g) + n).clamp(1, 255) as u8;
        }
        grey
    }

    fn long_columns(found: &[ImageSegment]) -> Vec<f64> {
        let mut us: Vec<f64> = found
            .iter()
            .filter(|s| s.length() > 300.0)
            .map(|s| s.u_at(240.0))
            .collect();
        us.sort_by(f64::total_cmp);
        us
    }

    #[test]
    fn a_bar_five_levels_darker_in_six_levels_of_noise_gives_both_edges() {
        // Uniform noise of ±6 levels is σ ≈ 3.7: more than LSD can follow at a step of 5.
        let grey = bar_image(300, 340, 120, 125, 6);
        let found = extract_upright(&grey, 640, 480, &UprightConfig::default());
        let us = long_columns(&found);
        assert_eq!(us.len(), 2, "{found:?}");
        assert!(
            (us[0] - 300.0).abs() < 1.0 && (us[1] - 340.0).abs() < 1.0,
            "{us:?}"
        );
        let lsd = lsdetect::detect(&grey, 640, 480, 0.8).unwrap_or_default();
        let lsd_long = lsd
            .iter()
            .filter(|s| (s.y2 - s.y1).abs() > 300.0 && (s.x2 - s.x1).abs() < 10.0)
            .count();
        assert_eq!(
            lsd_long, 0,
            "LSD found it too: the test no longer shows the gain"
        );
    }

    #[test]
    fn noise_alone_gives_no_long_edge() {
        let grey = bar_image(300, 340, 125, 125, 6);
        let found = extract_upright(&grey, 640, 480, &UprightConfig::default());
        assert!(long_columns(&found).is_empty(), "{found:?}");
        assert!(found.len() <= 2, "{found:?}");
    }

    #[test]
    fn a_tilted_edge_is_followed_and_its_line_fitted() {
        let (w, h) = (640, 480);
        let mut grey = vec![100u8; w * h];
        for v in 0..h {
            // 4° of tilt: 0.07 px per row.
            let edge = 200.0 + 0.07 * v as f64;
            for u in 0..w {
                if u as f64 >= edge {
                    grey[v * w + u] = 140;
                }
            }
        }
        let found = extract_upright(&grey, w, h, &UprightConfig::default());
        let edge = found
            .iter()
            .find(|s| s.length() > 400.0)
            .unwrap_or_else(|| panic!("{found:?}"));
        assert!(
            (edge.u_at(240.0) - (200.0 + 0.07 * 240.0)).abs() < 0.7,
            "{edge:?}"
        );
        assert!((edge.tilt_rad() - 0.07f64.atan()).abs() < 0.01, "{edge:?}");
    }

    #[test]
    fn the_border_of_a_lens_no_data_region_is_no_edge() {
        let (w, h) = (640, 480);
        let mut grey = vec![120u8; w * h];
        for row in grey.chunks_exact_mut(w) {
            row[630..].fill(0);
            row[..6].fill(0);
        }
        let found = extract_upright(&grey, w, h, &UprightConfig::default());
        assert!(found.is_empty(), "{found:?}");
    }
}

//! Seed 002 §4.1's check against false handle detections: the normalised histogram of the
//! HSV saturation (S) channel inside a detection, intersected with the template's
//! (Swain and Ballard's histogram intersection, Σᵢ min(hᵢ, tᵢ) over unit-sum histograms).
//! Saturation does not change with the light's strength or the exposure, so one template
//! serves every view; a detection whose intersection falls below the template's
//! threshold is not the handle.

use crate::cascade::PixelBox;
use serde::{Deserialize, Serialize};

/// Bins of the S histogram over 0–255.
pub const SATURATION_BINS: usize = 32;

/// The committed template (`assets/models/handle_saturation.json`).
const TEMPLATE_JSON: &str = include_str!("../../../assets/models/handle_saturation.json");

/// HSV saturation of an 8-bit RGB pixel as OpenCV computes it: 255 · (max − min) / max,
/// 0 for black.
pub fn saturation(rgb: [u8; 3]) -> u8 {
    let max = rgb[0].max(rgb[1]).max(rgb[2]);
    let min = rgb[0].min(rgb[1]).min(rgb[2]);
    if max == 0 {
        return 0;
    }
    ((255 * u32::from(max - min) + u32::from(max) / 2) / u32::from(max)) as u8
}

/// A unit-sum histogram of S values in [`SATURATION_BINS`] bins.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SaturationHistogram(pub Vec<f64>);

impl SaturationHistogram {
    /// The histogram of the pixels of `rgb` (interleaved RGB, `width` columns) under `b`,
    /// clipped to the image; `None` when the box holds no pixel.
    pub fn of_box(rgb: &[u8], width: usize, b: &PixelBox) -> Option<Self> {
        let height = rgb.len() / (3 * width.max(1));
        let clip = |x: f64, n: usize| x.round().clamp(0.0, n as f64) as usize;
        let (u0, u1) = (clip(b.u, width), clip(b.u + b.width, width));
        let (v0, v1) = (clip(b.v, height), clip(b.v + b.height, height));
        let mut bins = vec![0.0; SATURATION_BINS];
        for v in v0..v1 {
            for px in rgb[3 * (v * width + u0)..3 * (v * width + u1)].chunks_exact(3) {
                let s = saturation([px[0], px[1], px[2]]);
                bins[usize::from(s) * SATURATION_BINS / 256] += 1.0;
            }
        }
        let total: f64 = bins.iter().sum();
        (total > 0.0).then(|| Self(bins.into_iter().map(|c| c / total).collect()))
    }

    /// The mean of unit-sum histograms (itself unit-sum); `None` for none.
    pub fn mean<'a>(histograms: impl IntoIterator<Item = &'a Self>) -> Option<Self> {
        let mut sum = vec![0.0; SATURATION_BINS];
        let mut n = 0usize;
        for h in histograms {
            sum.iter_mut().zip(&h.0).for_each(|(s, x)| *s += x);
            n += 1;
        }
        (n > 0).then(|| Self(sum.into_iter().map(|s| s / n as f64).collect()))
    }

    /// Histogram intersection Σᵢ min(aᵢ, bᵢ): 1 for equal histograms, 0 for disjoint ones.
    pub fn intersection(&self, other: &Self) -> f64 {
        self.0.iter().zip(&other.0).map(|(a, b)| a.min(*b)).sum()
    }
}

/// The handle's S histogram and the least intersection a detection needs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SaturationTemplate {
    /// The mean histogram of the training handles' template boxes.
    pub histogram: SaturationHistogram,
    /// Detections intersecting the template less than this are rejected (the training
    /// handles' 1st percentile).
    pub min_intersection: f64,
    /// Training handles the template was made from.
    pub handles: usize,
}

/// The quantile of the training intersections below which a detection is rejected.
pub const REJECT_QUANTILE: f64 = 0.01;

impl SaturationTemplate {
    /// The template of the training handles' histograms: their mean, and as threshold the
    /// [`REJECT_QUANTILE`] of their intersections with it. `None` for no histograms.
    pub fn from_handles(histograms: &[SaturationHistogram]) -> Option<Self> {
        let histogram = SaturationHistogram::mean(histograms)?;
        let mut scores: Vec<f64> = histograms
            .iter()
            .map(|h| h.intersection(&histogram))
            .collect();
        scores.sort_by(f64::total_cmp);
        let at = ((scores.len() as f64 - 1.0) * REJECT_QUANTILE).floor() as usize;
        Some(Self {
            min_intersection: scores[at.min(scores.len() - 1)],
            histogram,
            handles: histograms.len(),
        })
    }

    /// How well the pixels under `b` match the template (histogram intersection), `None`
    /// when the box holds no pixel.
    pub fn score(&self, rgb: &[u8], width: usize, b: &PixelBox) -> Option<f64> {
        SaturationHistogram::of_box(rgb, width, b).map(|h| h.intersection(&self.histogram))
    }

    /// Whether the pixels under `b` pass the check (a box with no pixel does not).
    pub fn accepts(&self, rgb: &[u8], width: usize, b: &PixelBox) -> bool {
        self.score(rgb, width, b)
            .is_some_and(|s| s >= self.min_intersection)
    }
}

/// The committed saturation template.
pub fn handle_saturation() -> Result<SaturationTemplate, serde_json::Error> {
    serde_json::from_str(TEMPLATE_JSON)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn image(width: usize, height: usize, px: impl Fn(usize, usize) -> [u8; 3]) -> Vec<u8> {
        let px = &px;
        (0..height)
            .flat_map(|v| (0..width).flat_map(move |u| px(u, v)))
            .collect()
    }

    #[test]
    fn saturation_is_opencvs_for_8_bit_images() {
        // cv2.cvtColor(np.uint8([[[b, g, r]]]), cv2.COLOR_BGR2HSV)[..., 1]
        assert_eq!(saturation([0, 0, 0]), 0);
        assert_eq!(saturation([200, 200, 200]), 0);
        assert_eq!(saturation([255, 0, 0]), 255);
        assert_eq!(saturation([200, 100, 50]), 191);
        assert_eq!(saturation([30, 60, 90]), 170);
    }

    #[test]
    fn equal_histograms_intersect_fully_and_disjoint_ones_not_at_all() {
        let grey = image(8, 8, |_, _| [120, 120, 120]);
        let red = image(8, 8, |_, _| [200, 20, 20]);
        let b = PixelBox {
            u: 0.0,
            v: 0.0,
            width: 8.0,
            height: 8.0,
        };
        let g = SaturationHistogram::of_box(&grey, 8, &b).unwrap();
        let r = SaturationHistogram::of_box(&red, 8, &b).unwrap();
        assert!((g.intersection(&g) - 1.0).abs() < 1e-12);
        assert_eq!(g.intersection(&r), 0.0);
        // Half grey, half red: half of each.
        let half = image(8, 8, |u, _| if u < 4 { [120; 3] } else { [200, 20, 20] });
        let h = SaturationHistogram::of_box(&half, 8, &b).unwrap();
        assert!((h.intersection(&g) - 0.5).abs() < 1e-12);
    }

    #[test]
    fn brightness_does_not_change_the_histogram() {
        let b = PixelBox {
            u: 1.0,
            v: 1.0,
            width: 6.0,
            height: 6.0,
        };
        let dim = image(8, 8, |u, v| [100, (40 + 5 * u) as u8, (20 + 3 * v) as u8]);
        let bright = image(8, 8, |u, v| [200, (80 + 10 * u) as u8, (40 + 6 * v) as u8]);
        let (d, br) = (
            SaturationHistogram::of_box(&dim, 8, &b).unwrap(),
            SaturationHistogram::of_box(&bright, 8, &b).unwrap(),
        );
        assert!(d.intersection(&br) > 0.95, "{}", d.intersection(&br));
    }

    #[test]
    fn the_template_keeps_its_handles_and_rejects_another_colour() {
        let b = PixelBox {
            u: 0.0,
            v: 0.0,
            width: 8.0,
            height: 8.0,
        };
        // Handles: a grey lever on a wooden leaf, in varying proportions.
        let handles: Vec<SaturationHistogram> = (2..7)
            .map(|split| {
                let img = image(
                    8,
                    8,
                    |u, _| if u < split { [150; 3] } else { [180, 130, 80] },
                );
                SaturationHistogram::of_box(&img, 8, &b).unwrap()
            })
            .collect();
        let t = SaturationTemplate::from_handles(&handles).unwrap();
        assert_eq!(t.handles, 5);
        let mid = image(8, 8, |u, _| if u < 4 { [150; 3] } else { [180, 130, 80] });
        assert!(t.accepts(&mid, 8, &b));
        let wall = image(8, 8, |_, _| [230, 225, 215]);
        let leaf = image(8, 8, |_, _| [180, 130, 80]);
        assert!(!t.accepts(&wall, 8, &b) && !t.accepts(&leaf, 8, &b));
        let empty = PixelBox { width: 0.0, ..b };
        assert!(!t.accepts(&mid, 8, &empty));
    }
}

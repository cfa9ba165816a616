//! Haar-like features: differences of rectangle means in a window, divided by the
//! window's standard deviation, so that a feature reads the same under any brightness,
//! contrast and scale.

use super::IntegralImage;
use serde::{Deserialize, Serialize};

/// One rectangle of a feature, base-window pixels, with its weight.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WeightedRect {
    /// Left column, top row, width, height.
    pub rect: [u8; 4],
    /// Weight of the rectangle's mean grey level.
    pub weight: i8,
}

/// The five kinds of Viola and Jones (edges, lines, the checkerboard).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum HaarKind {
    /// Left half minus right half.
    EdgeVertical,
    /// Top half minus bottom half.
    EdgeHorizontal,
    /// Outer thirds minus twice the middle third, side by side.
    LineVertical,
    /// Outer thirds minus twice the middle third, stacked.
    LineHorizontal,
    /// Diagonal quarters minus the other two.
    Checker,
}

/// A feature: up to four weighted rectangles.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HaarFeature {
    /// Its kind.
    pub kind: HaarKind,
    /// The rectangles; those of weight 0 are unused.
    pub rects: [WeightedRect; 4],
}

impl HaarFeature {
    /// The feature of `kind` over the cell grid at `(x, y)` with cells of `cw × ch` px.
    pub fn new(kind: HaarKind, x: u8, y: u8, cw: u8, ch: u8) -> Self {
        let r = |i: u8, j: u8, weight: i8| WeightedRect {
            rect: [x + i * cw, y + j * ch, cw, ch],
            weight,
        };
        let none = WeightedRect {
            rect: [0; 4],
            weight: 0,
        };
        let rects = match kind {
            HaarKind::EdgeVertical => [r(0, 0, 1), r(1, 0, -1), none, none],
            HaarKind::EdgeHorizontal => [r(0, 0, 1), r(0, 1, -1), none, none],
            HaarKind::LineVertical => [r(0, 0, 1), r(1, 0, -2), r(2, 0, 1), none],
            HaarKind::LineHorizontal => [r(0, 0, 1), r(0, 1, -2), r(0, 2, 1), none],
            HaarKind::Checker => [r(0, 0, 1), r(1, 0, -1), r(0, 1, -1), r(1, 1, 1)],
        };
        Self { kind, rects }
    }

    /// Cells across and down of `kind`.
    pub fn cells(kind: HaarKind) -> (u8, u8) {
        match kind {
            HaarKind::EdgeVertical => (2, 1),
            HaarKind::EdgeHorizontal => (1, 2),
            HaarKind::LineVertical => (3, 1),
            HaarKind::LineHorizontal => (1, 3),
            HaarKind::Checker => (2, 2),
        }
    }

    /// The value in the window at `(u, v)` scaled by `scale`, whose grey levels have
    /// standard deviation `sigma`: Σ weight · mean(rect) / σ.
    pub fn value(&self, image: &IntegralImage, u: usize, v: usize, scale: f64, sigma: f32) -> f32 {
        let mut total = 0.0f64;
        for wr in self.rects.iter().filter(|r| r.weight != 0) {
            let [x, y, w, h] = wr.rect.map(f64::from);
            let x0 = (x * scale).round() as usize;
            let y0 = (y * scale).round() as usize;
            let w = ((x + w) * scale).round() as usize - x0;
            let h = ((y + h) * scale).round() as usize - y0;
            let area = (w * h).max(1) as f64;
            total += f64::from(wr.weight) * image.rect_sum(u + x0, v + y0, w, h) as f64 / area;
        }
        (total / f64::from(sigma)) as f32
    }
}

/// Every feature of every kind in a `width × height` window whose cells are at least
/// `min_cell` pixels and that start on a `stride`-pixel grid.
pub fn all_features(width: u8, height: u8, min_cell: u8, stride: u8) -> Vec<HaarFeature> {
    let kinds = [
        HaarKind::EdgeVertical,
        HaarKind::EdgeHorizontal,
        HaarKind::LineVertical,
        HaarKind::LineHorizontal,
        HaarKind::Checker,
    ];
    let stride = stride.max(1);
    let mut out = Vec::new();
    for kind in kinds {
        let (nx, ny) = HaarFeature::cells(kind);
        for cw in (min_cell.max(1)..=width / nx).step_by(stride as usize) {
            for ch in (min_cell.max(1)..=height / ny).step_by(stride as usize) {
                for x in (0..=width - nx * cw).step_by(stride as usize) {
                    for y in (0..=height - ny * ch).step_by(stride as usize) {
                        out.push(HaarFeature::new(kind, x, y, cw, ch));
                    }
                }
            }
        }
    }
    out
}

//! The multiscale sliding window and the grouping of overlapping hits (as OpenCV's
//! `detectMultiScale` with `groupRectangles`).

use super::{Cascade, IntegralImage};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// An axis-aligned box in the image, pixels: left, top, width, height.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PixelBox {
    /// Left column.
    pub u: f64,
    /// Top row.
    pub v: f64,
    /// Width.
    pub width: f64,
    /// Height.
    pub height: f64,
}

impl PixelBox {
    /// Area of the intersection over the smaller area, 0 to 1.
    pub fn overlap(&self, other: &PixelBox) -> f64 {
        let w = (self.u + self.width).min(other.u + other.width) - self.u.max(other.u);
        let h = (self.v + self.height).min(other.v + other.height) - self.v.max(other.v);
        let smaller = (self.width * self.height).min(other.width * other.height);
        if w <= 0.0 || h <= 0.0 || smaller <= 0.0 {
            return 0.0;
        }
        w * h / smaller
    }

    /// The centre, pixels.
    pub fn centre(&self) -> [f64; 2] {
        [self.u + 0.5 * self.width, self.v + 0.5 * self.height]
    }
}

/// A detection: the grouped box, how many raw windows it gathered and their best margin.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Detection {
    /// The mean box of the group.
    pub bbox: PixelBox,
    /// Raw windows in the group.
    pub neighbours: usize,
    /// The best last-stage margin in the group.
    pub margin: f32,
}

/// Sliding-window settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DetectParams {
    /// Smallest and largest window scales.
    pub scales: [f64; 2],
    /// Ratio between successive scales (> 1).
    pub scale_step: f64,
    /// Window step at scale 1, pixels (scaled with the window).
    pub step_px: f64,
    /// Raw windows a group needs to count.
    pub min_neighbours: usize,
    /// Overlap (intersection over the smaller box) that joins two windows.
    pub join_overlap: f64,
}

impl Default for DetectParams {
    fn default() -> Self {
        Self {
            scales: [1.0, 8.0],
            scale_step: 1.15,
            step_px: 1.5,
            min_neighbours: 3,
            join_overlap: 0.6,
        }
    }
}

/// Runs `cascade` over `roi` (a box of `image`; the whole image if `None`) at every
/// scale of `params`, and groups the hits. Best-supported detections first.
pub fn detect(
    cascade: &Cascade,
    image: &IntegralImage,
    roi: Option<PixelBox>,
    params: &DetectParams,
) -> Vec<Detection> {
    let roi = roi.unwrap_or(PixelBox {
        u: 0.0,
        v: 0.0,
        width: image.width() as f64,
        height: image.height() as f64,
    });
    let u0 = roi.u.max(0.0) as usize;
    let v0 = roi.v.max(0.0) as usize;
    let u1 = ((roi.u + roi.width).min(image.width() as f64)).max(0.0) as usize;
    let v1 = ((roi.v + roi.height).min(image.height() as f64)).max(0.0) as usize;
    let mut scales = Vec::new();
    let mut s = params.scales[0].max(0.1);
    while s <= params.scales[1] && params.scale_step > 1.0 {
        scales.push(s);
        s *= params.scale_step;
    }
    let hits: Vec<(PixelBox, f32)> = scales
        .par_iter()
        .flat_map_iter(|&scale| windows_at(cascade, image, [u0, v0, u1, v1], scale, params))
        .collect();
    group(&hits, params)
}

/// The windows passing the cascade at one scale.
fn windows_at(
    cascade: &Cascade,
    image: &IntegralImage,
    [u0, v0, u1, v1]: [usize; 4],
    scale: f64,
    params: &DetectParams,
) -> Vec<(PixelBox, f32)> {
    let w = (f64::from(cascade.window[0]) * scale).round() as usize;
    let h = (f64::from(cascade.window[1]) * scale).round() as usize;
    let step = (params.step_px * scale).round().max(1.0) as usize;
    let mut out = Vec::new();
    if u0 + w > u1 || v0 + h > v1 {
        return out;
    }
    for v in (v0..=v1 - h).step_by(step) {
        for u in (u0..=u1 - w).step_by(step) {
            if let Some(margin) = cascade.classify(image, u, v, scale) {
                let bbox = PixelBox {
                    u: u as f64,
                    v: v as f64,
                    width: w as f64,
                    height: h as f64,
                };
                out.push((bbox, margin));
            }
        }
    }
    out
}

/// Groups raw windows that overlap by `join_overlap` (transitively), keeps groups of at
/// least `min_neighbours` as their mean box, most neighbours first (ties: best margin,
/// then position).
pub fn group(hits: &[(PixelBox, f32)], params: &DetectParams) -> Vec<Detection> {
    let mut parent: Vec<usize> = (0..hits.len()).collect();
    fn root(parent: &mut [usize], mut i: usize) -> usize {
        while parent[i] != i {
            parent[i] = parent[parent[i]];
            i = parent[i];
        }
        i
    }
    for i in 0..hits.len() {
        for j in i + 1..hits.len() {
            if hits[i].0.overlap(&hits[j].0) >= params.join_overlap {
                let (a, b) = (root(&mut parent, i), root(&mut parent, j));
                parent[a.max(b)] = a.min(b);
            }
        }
    }
    let mut groups: Vec<(usize, Vec<usize>)> = Vec::new();
    for i in 0..hits.len() {
        let r = root(&mut parent, i);
        match groups.iter_mut().find(|(g, _)| *g == r) {
            Some((_, members)) => members.push(i),
            None => groups.push((r, vec![i])),
        }
    }
    let mut out: Vec<Detection> = groups
        .into_iter()
        .filter(|(_, m)| m.len() >= params.min_neighbours.max(1))
        .map(|(_, m)| mean_detection(hits, &m))
        .collect();
    out.sort_by(|a, b| {
        b.neighbours
            .cmp(&a.neighbours)
            .then(b.margin.total_cmp(&a.margin))
            .then(a.bbox.u.total_cmp(&b.bbox.u))
            .then(a.bbox.v.total_cmp(&b.bbox.v))
    });
    out
}

fn mean_detection(hits: &[(PixelBox, f32)], members: &[usize]) -> Detection {
    let n = members.len() as f64;
    let mean = |f: fn(&PixelBox) -> f64| members.iter().map(|&i| f(&hits[i].0)).sum::<f64>() / n;
    Detection {
        bbox: PixelBox {
            u: mean(|b| b.u),
            v: mean(|b| b.v),
            width: mean(|b| b.width),
            height: mean(|b| b.height),
        },
        neighbours: members.len(),
        margin: members
            .iter()
            .map(|&i| hits[i].1)
            .fold(f32::NEG_INFINITY, f32::max),
    }
}

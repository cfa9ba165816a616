//! Seed 001 §3.3–3.4 in image coordinates: preselection of the extracted segments, the
//! indexing table over pairs of predicted upright edges, the assignment of extracted
//! pairs with its reliability (eq. 5) and accuracy (eq. 6), the object hypotheses
//! (eqs. 7–8) and their fusion and rejection.

use super::model::{Prediction, Verticals};
use super::segments::ImageSegment;

/// The tolerances and weights of §3.3–3.4.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IndexingConfig {
    /// Largest tilt difference of an extracted segment from every predicted edge's tilt
    /// (orientation preselection), radians.
    pub orientation_tol_rad: f64,
    /// Largest tilt difference of the two segments of a pair (near-parallel), radians.
    pub parallel_tol_rad: f64,
    /// Smallest common row range of the two segments of a pair, pixels.
    pub min_overlap_px: f64,
    /// Segments whose column lies further than this fraction of the predicted object's
    /// width outside the predicted region are rejected (region-of-interest preselection;
    /// only significant displacements).
    pub roi_margin_fraction: f64,
    /// The adaptive minimum length: this fraction of the predicted edges' median length
    /// (each whole edge, also where it runs out of the image: the part in the image
    /// instead lost more trials than it won, README seed 001), pixels …
    pub min_length_fraction: f64,
    /// … but never below this, pixels.
    pub min_length_px: f64,
    /// `c_n` of eq. 4: the extraction's noise, pixels.
    pub c_n_px: f64,
    /// `ε_par` of eq. 4 as a fraction of the distance to the door plane.
    pub eps_par_fraction: f64,
    /// `ε_φ` of eq. 4, radians.
    pub eps_phi_rad: f64,
    /// Cells of the indexing table per predicted object width.
    pub n_cells: usize,
    /// Assignments whose centres differ by more than this fraction of `w_obj^pred` are
    /// rejected (opposite sides of the frame, §3.3: 80 %).
    pub max_center_shift_fraction: f64,
    /// `None`: eq. 5's displacement as the paper has it. `Some(f)`: the displacement
    /// counts in full up to the fraction `f` of `w_obj^pred`, and beyond it, in a gate
    /// widened `k = max_center_shift_fraction / f` times, at `1/k` (eq. 5 with `c₂ = 0.5`
    /// is below zero past two object widths, which a widened gate lets in:
    /// `seed001_long_range` trial 26).
    pub shift_knee_fraction: Option<f64>,
    /// `c₁`, `c₂` of eq. 5 and `c₃` of eq. 6.
    pub c: [f64; 3],
    /// Hypotheses whose centres and widths differ by less than this fraction of their
    /// width are fused (§3.4).
    pub fuse_fraction: f64,
    /// Fused hypotheses below this `P(fin)` are rejected (§3.4, absolute).
    pub min_p_fin: f64,
    /// … or below this fraction of the best `P(fin)` (§3.4, relative).
    pub min_p_relative: f64,
    /// The most probable fused hypotheses verified per frame.
    pub max_verified: usize,
    /// A predicted edge matches a segment this close, pixels …
    pub verify_tolerance_px: f64,
    /// … plus this fraction of the hypothesis's width.
    pub verify_tolerance_fraction: f64,
    /// Fewest matched edges a verified hypothesis needs.
    pub min_verified_edges: usize,
    /// A segment matches a predicted edge only if it ends no lower in the image than the
    /// edge's floor point at the hypothesis's depth, plus this fraction of the edge's
    /// image length (beyond seed 001: the ground-plane constraint; see [`verify`]).
    pub floor_tolerance_fraction: f64,
}

impl Default for IndexingConfig {
    fn default() -> Self {
        Self {
            orientation_tol_rad: 6f64.to_radians(),
            parallel_tol_rad: 3f64.to_radians(),
            min_overlap_px: 20.0,
            roi_margin_fraction: 0.6,
            min_length_fraction: 0.2,
            min_length_px: 25.0,
            c_n_px: 3.0,
            eps_par_fraction: 0.3,
            eps_phi_rad: 15f64.to_radians(),
            n_cells: 32,
            max_center_shift_fraction: 0.8,
            shift_knee_fraction: None,
            c: [0.5, 0.5, 0.5],
            fuse_fraction: 0.04,
            min_p_fin: 1.0,
            min_p_relative: 0.3,
            max_verified: 8,
            verify_tolerance_px: 3.0,
            verify_tolerance_fraction: 0.01,
            min_verified_edges: 3,
            floor_tolerance_fraction: 0.1,
        }
    }
}

/// Where the camera stands against the door, for eq. 4.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ViewGeometry {
    /// Distance of the camera from the door plane (`D_par`, along the passage), metres.
    pub d_par_m: f64,
    /// Angle between the line of sight to the door centre and the door plane, radians
    /// in (0, π/2] (90° head-on). Seed 001's eqs. 1–4 name it φ; the apparent width of
    /// the door scales with sin φ.
    pub phi_rad: f64,
}

/// One pair of predicted edges in the indexing table (§3.3, Fig. 4).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IndexEntry {
    /// `w_key^pred`: the pair's horizontal displacement, pixels.
    pub w_key_px: f64,
    /// `x_key^pred`: the pair's centre, pixels.
    pub x_key_px: f64,
    /// `x_obj^pred − x_key^pred`, pixels.
    pub to_object_px: f64,
    /// `w_key^pred / w_obj^pred`.
    pub width_ratio: f64,
}

/// The indexing table: entries by cell `⌊n_cells · w_key / w_obj⌋`.
#[derive(Debug, Clone, PartialEq)]
pub struct IndexTable {
    cells: Vec<Vec<IndexEntry>>,
    n_cells: usize,
    object_w_px: f64,
    object_u_px: f64,
}

/// An extracted pair of near-parallel, overlapping segments.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExtractedPair {
    /// `w_key^extr`, pixels.
    pub w_key_px: f64,
    /// `x_key^extr`, pixels.
    pub x_key_px: f64,
    /// Indices of the two segments in the preselected list.
    pub segments: [usize; 2],
}

/// One object hypothesis in image coordinates (eqs. 5–8).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImageHypothesis {
    /// `x_hyp`: the object's centre, pixels.
    pub x_px: f64,
    /// `w_hyp`: the object's width, pixels.
    pub w_px: f64,
    /// Reliability P (eq. 5; for a fused hypothesis `P(fin) = Σ P`).
    pub p: f64,
    /// Accuracy A (eq. 6; for a fused hypothesis their sum).
    pub a: f64,
}

/// Eq. 4: the tolerance on `w_key` for a predicted key of `w_key_pred_px`.
pub fn delta_w(w_key_pred_px: f64, view: ViewGeometry, cfg: &IndexingConfig) -> f64 {
    let d_par = view.d_par_m.max(1e-3);
    let eps_par = (cfg.eps_par_fraction * d_par).min(0.9 * d_par);
    let phi = view.phi_rad.clamp(1e-3, std::f64::consts::FRAC_PI_2);
    let sin = phi.sin();
    let orientation = ((phi + cfg.eps_phi_rad).sin() / sin - 1.0)
        .abs()
        .max(((phi - cfg.eps_phi_rad).sin() / sin - 1.0).abs());
    cfg.c_n_px + w_key_pred_px * (d_par / (d_par - eps_par) - 1.0 + orientation)
}

/// Column of a segment at the principal row, pixels.
fn u_of(s: &ImageSegment, cy: f64) -> f64 {
    s.u_at(cy)
}

impl IndexTable {
    /// Builds the table of a prediction: every pair of near-parallel, overlapping,
    /// non-horizontal predicted edges (§3.3 "Indexing").
    pub fn build(prediction: &Prediction, cy: f64, cfg: &IndexingConfig) -> Self {
        let object_w_px = prediction.object_w_px.max(1.0);
        let mut cells = vec![Vec::new(); 2 * cfg.n_cells + 1];
        let edges = &prediction.edges;
        let leans: Vec<f64> = edges
            .iter()
            .map(|e| prediction.verticals.lean_rad(&e.segment))
            .collect();
        for (i, a) in edges.iter().enumerate() {
            for (j, b) in edges.iter().enumerate().skip(i + 1) {
                let parallel = (leans[i] - leans[j]).abs() < cfg.parallel_tol_rad;
                let w_key_px = (u_of(&a.segment, cy) - u_of(&b.segment, cy)).abs();
                if !parallel || a.segment.row_overlap(&b.segment) <= 0.0 || w_key_px < 2.0 {
                    continue;
                }
                let x_key_px = 0.5 * (a.u_px + b.u_px);
                let cell =
                    ((cfg.n_cells as f64 * w_key_px / object_w_px) as usize).min(cells.len() - 1);
                cells[cell].push(IndexEntry {
                    w_key_px,
                    x_key_px,
                    to_object_px: prediction.object_u_px - x_key_px,
                    width_ratio: w_key_px / object_w_px,
                });
            }
        }
        Self {
            cells,
            n_cells: cfg.n_cells,
            object_w_px,
            object_u_px: prediction.object_u_px,
        }
    }

    /// Number of entries.
    pub fn len(&self) -> usize {
        self.cells.iter().map(Vec::len).sum()
    }

    /// Whether the table is empty.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// `w_obj^pred`, pixels.
    pub fn object_w_px(&self) -> f64 {
        self.object_w_px
    }

    /// The hypotheses of one extracted pair: each entry in the cells `cell_min..=cell_max`
    /// whose key lies within `w_key^extr ± Δw` (eq. 4) and whose centre is near enough,
    /// scored by eqs. 5–6 and turned into an object hypothesis by eqs. 7–8.
    pub fn hypotheses(
        &self,
        pair: &ExtractedPair,
        view: ViewGeometry,
        cfg: &IndexingConfig,
        out: &mut Vec<ImageHypothesis>,
    ) {
        let w_obj = self.object_w_px;
        // The object itself may differ from its prediction only as much as the tolerated
        // pose error allows (eq. 4 applied to w_obj^pred): this keeps tiny keys, whose
        // ratio a pixel of noise doubles, from making hypotheses at any scale.
        let dw_object = delta_w(w_obj, view, cfg);
        let dw_probe = delta_w(pair.w_key_px, view, cfg);
        let cell = |w: f64| (self.n_cells as f64 * w.max(0.0) / w_obj) as usize;
        let lo = cell(pair.w_key_px - dw_probe).min(self.cells.len() - 1);
        let hi = cell(pair.w_key_px + dw_probe).min(self.cells.len() - 1);
        let [c1, c2, c3] = cfg.c;
        for entry in self.cells[lo..=hi].iter().flatten() {
            let dw = delta_w(entry.w_key_px, view, cfg);
            let w_err = (pair.w_key_px - entry.w_key_px).abs();
            let x_err = (pair.x_key_px - entry.x_key_px).abs();
            if w_err > dw || x_err > cfg.max_center_shift_fraction * w_obj {
                continue;
            }
            let p = (1.0 - c1 * w_err / dw) * (1.0 - c2 * displacement(x_err, w_obj, cfg));
            let a = entry.width_ratio * (1.0 - c3 * w_err / dw);
            let scale = pair.w_key_px / entry.w_key_px;
            if (scale * w_obj - w_obj).abs() > dw_object {
                continue;
            }
            out.push(ImageHypothesis {
                x_px: pair.x_key_px + scale * entry.to_object_px,
                w_px: scale * w_obj,
                p,
                a,
            });
        }
    }

    /// Centre of the predicted object, pixels.
    pub fn object_u_px(&self) -> f64 {
        self.object_u_px
    }
}

/// Eq. 5's displacement `|x_key^extr − x_key^pred| / w_obj^pred`, what lies beyond
/// [`IndexingConfig::shift_knee_fraction`] (where set) scaled down by the gate's widening.
fn displacement(x_err_px: f64, w_obj_px: f64, cfg: &IndexingConfig) -> f64 {
    let x = x_err_px / w_obj_px.max(1e-9);
    let Some(knee) = cfg.shift_knee_fraction.filter(|k| *k > 0.0) else {
        return x;
    };
    let widening = (cfg.max_center_shift_fraction / knee).max(1.0);
    x.min(knee) + (x - knee).max(0.0) / widening
}

/// §3.3's preselection: orientation against the predicted edges' (their lean from the
/// world's vertical, [`Verticals`], which for seed 001's level camera is their tilt),
/// region of interest around the predicted edges, and the adaptive minimum length.
/// Returns the kept segments.
pub fn preselect(
    segments: &[ImageSegment],
    prediction: &Prediction,
    cy: f64,
    cfg: &IndexingConfig,
) -> Vec<ImageSegment> {
    let leans: Vec<f64> = prediction
        .edges
        .iter()
        .map(|e| prediction.verticals.lean_rad(&e.segment))
        .collect();
    let (u_lo, u_hi) = prediction
        .edges
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), e| {
            (lo.min(e.u_px), hi.max(e.u_px))
        });
    let margin = cfg.roi_margin_fraction * prediction.object_w_px;
    let mut lengths: Vec<f64> = prediction
        .edges
        .iter()
        .map(|e| e.segment.length())
        .collect();
    lengths.sort_by(f64::total_cmp);
    let median = lengths.get(lengths.len() / 2).copied().unwrap_or(0.0);
    let min_length = (cfg.min_length_fraction * median).max(cfg.min_length_px);
    segments
        .iter()
        .filter(|s| {
            let lean = prediction.verticals.lean_rad(s);
            leans
                .iter()
                .any(|l| (lean - l).abs() < cfg.orientation_tol_rad)
        })
        .filter(|s| {
            let u = u_of(s, cy);
            u > u_lo - margin && u < u_hi + margin
        })
        .filter(|s| s.length() >= min_length)
        .copied()
        .collect()
}

/// The extracted pairs: near-parallel (in the world: their leans from the vertical
/// through each agree), overlapping segments (§3.3), with
/// `w_key^extr = ½·|(x_o₀ + x_o₁) − (x_l₀ + x_l₁)|` taken at the principal row.
pub fn extracted_pairs(
    segments: &[ImageSegment],
    verticals: &Verticals,
    cy: f64,
    cfg: &IndexingConfig,
) -> Vec<ExtractedPair> {
    let leans: Vec<f64> = segments.iter().map(|s| verticals.lean_rad(s)).collect();
    let mut pairs = Vec::new();
    for (i, a) in segments.iter().enumerate() {
        for (j, b) in segments.iter().enumerate().skip(i + 1) {
            let parallel = (leans[i] - leans[j]).abs() < cfg.parallel_tol_rad;
            if !parallel || a.row_overlap(b) < cfg.min_overlap_px {
                continue;
            }
            let (ua, ub) = (u_of(a, cy), u_of(b, cy));
            if (ua - ub).abs() < 2.0 {
                continue;
            }
            pairs.push(ExtractedPair {
                w_key_px: (ua - ub).abs(),
                x_key_px: 0.5 * (ua + ub),
                segments: [i, j],
            });
        }
    }
    pairs
}

/// §3.4: hypotheses with similar centre and width merged by their P-weighted average
/// (`P(fin) = Σ P`), then rejected below the absolute and the relative threshold. Sorted
/// by decreasing `P(fin)`.
pub fn fuse_image_hypotheses(
    hypotheses: &[ImageHypothesis],
    cfg: &IndexingConfig,
) -> Vec<ImageHypothesis> {
    let mut order: Vec<&ImageHypothesis> = hypotheses.iter().collect();
    order.sort_by(|a, b| b.p.total_cmp(&a.p));
    let mut fused: Vec<(ImageHypothesis, f64, f64)> = Vec::new();
    for h in order {
        let near = |f: &&mut (ImageHypothesis, f64, f64)| {
            let tol = cfg.fuse_fraction * f.0.w_px;
            (f.0.x_px - h.x_px).abs() < tol && (f.0.w_px - h.w_px).abs() < tol
        };
        let weight = h.p * h.a.max(1e-6);
        match fused.iter_mut().find(near) {
            Some((f, wx, ww)) => {
                *wx += weight;
                f.x_px += weight * (h.x_px - f.x_px) / *wx;
                f.w_px += weight * (h.w_px - f.w_px) / *wx;
                f.p += h.p;
                f.a += h.a;
                *ww += 1.0;
            }
            None => fused.push((*h, weight, 1.0)),
        }
    }
    let best = fused.iter().map(|f| f.0.p).fold(0.0, f64::max);
    let mut kept: Vec<ImageHypothesis> = fused
        .into_iter()
        .map(|f| f.0)
        .filter(|h| h.p >= cfg.min_p_fin && h.p >= cfg.min_p_relative * best)
        .collect();
    kept.sort_by(|a, b| b.p.total_cmp(&a.p));
    kept
}

/// The verification of a fused hypothesis against the whole prediction (seed 001 §1's
/// step ii, "verification of hypotheses"): the predicted edges mapped by the hypothesis's
/// scale and shift (`u' = x_hyp + (w_hyp / w_obj^pred)·(u − x_obj^pred)`) are matched to
/// the nearest preselected segment within a tolerance, and the hypothesis is refitted to
/// the matches by least squares (nalgebra), so that every edge of the door, not only one
/// pair, sets its centre and width.
///
/// Beyond seed 001, whose matching uses columns alone, a match must also respect the
/// ground plane: the hypothesis puts the door at the prediction's depth divided by its
/// scale `s`, where an upright edge's floor point lies on row `v' = c_y + s·(v − c_y)` for
/// a level camera ([`crate::vdt::model::FloorPoint::row_at_scale`] for a tilted one). A
/// segment reaching further down than that (by more than
/// [`IndexingConfig::floor_tolerance_fraction`] of the edge's length) would stand
/// beneath the floor: it belongs to something nearer than the door, such as a person whose
/// silhouette has the width of a door further away.
#[derive(Debug, Clone, PartialEq)]
pub struct Verified {
    /// The refitted hypothesis; its `p` is `P(fin)` times the fraction of predicted edges
    /// matched.
    pub hypothesis: ImageHypothesis,
    /// Predicted edges that found a segment.
    pub matched: usize,
    /// Root-mean-square distance of the matches after the refit, pixels.
    pub rms_px: f64,
    /// The matches: index into the prediction's edges and the matched segment's column
    /// at the principal row, pixels.
    pub matches: Vec<(usize, f64)>,
}

/// Verifies and refits one hypothesis; `tolerance_px` is the largest edge-to-segment
/// distance that counts as a match.
pub fn verify(
    h: &ImageHypothesis,
    prediction: &Prediction,
    preselected: &[ImageSegment],
    cy: f64,
    tolerance_px: f64,
    floor_tolerance_fraction: f64,
) -> Verified {
    let x_obj = prediction.object_u_px;
    let scale = h.w_px / prediction.object_w_px.max(1.0);
    let us: Vec<(f64, f64)> = preselected
        .iter()
        .map(|s| (u_of(s, cy), s.bottom[1]))
        .collect();
    let mut pairs: Vec<(f64, f64)> = Vec::new();
    let mut matches = Vec::new();
    for (i, e) in prediction.edges.iter().enumerate() {
        let mapped = h.x_px + scale * (e.u_px - x_obj);
        let lowest = e
            .floor
            .and_then(|f| f.row_at_scale(scale))
            .map_or(f64::INFINITY, |v| {
                v + floor_tolerance_fraction * scale * e.segment.length()
            });
        let nearest = us
            .iter()
            .filter(|(_, bottom)| *bottom <= lowest)
            .map(|(u, _)| *u)
            .min_by(|a, b| (a - mapped).abs().total_cmp(&(b - mapped).abs()));
        if let Some(u) = nearest.filter(|u| (u - mapped).abs() <= tolerance_px) {
            pairs.push((e.u_px - x_obj, u));
            matches.push((i, u));
        }
    }
    let (x_px, scale) = refit(&pairs).unwrap_or((h.x_px, scale));
    let rms_px = if pairs.is_empty() {
        0.0
    } else {
        (pairs
            .iter()
            .map(|(d, u)| (x_px + scale * d - u).powi(2))
            .sum::<f64>()
            / pairs.len() as f64)
            .sqrt()
    };
    let n = prediction.edges.len().max(1);
    Verified {
        hypothesis: ImageHypothesis {
            x_px,
            w_px: scale * prediction.object_w_px,
            p: h.p * pairs.len() as f64 / n as f64,
            a: h.a,
        },
        matched: pairs.len(),
        rms_px,
        matches,
    }
}

/// Least-squares `(x, s)` of `u = x + s·d` over `(d, u)` pairs; `None` unless at least
/// two distinct offsets constrain the scale.
fn refit(pairs: &[(f64, f64)]) -> Option<(f64, f64)> {
    if pairs.len() < 2 {
        return None;
    }
    let a =
        nalgebra::DMatrix::from_fn(pairs.len(), 2, |r, c| if c == 0 { 1.0 } else { pairs[r].0 });
    let b = nalgebra::DVector::from_iterator(pairs.len(), pairs.iter().map(|p| p.1));
    let normal = a.transpose() * &a;
    let solved = normal.lu().solve(&(a.transpose() * b))?;
    let (x, s) = (solved[0], solved[1]);
    (x.is_finite() && s.is_finite() && s > 0.0).then_some((x, s))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vdt::model::{FloorPoint, PredictedEdge};

    fn upright(u: f64) -> ImageSegment {
        ImageSegment::new([u, 50.0], [u, 400.0])
    }

    fn prediction(us: &[f64], object: [f64; 2]) -> Prediction {
        Prediction {
            edges: us
                .iter()
                .map(|&u| PredictedEdge {
                    segment: upright(u),
                    u_px: u,
                    model_point_in_door: doorsim_msgs::Point2::new(0.0, 0.0),
                    floor: None,
                })
                .collect(),
            object_u_px: 0.5 * (object[0] + object[1]),
            object_w_px: object[1] - object[0],
            camera_in_door: doorsim_msgs::Point2::new(0.0, -3.0),
            camera_heading_in_door_rad: std::f64::consts::FRAC_PI_2,
            verticals: Verticals::LEVEL,
        }
    }

    const HEAD_ON: ViewGeometry = ViewGeometry {
        d_par_m: 3.0,
        phi_rad: std::f64::consts::FRAC_PI_2,
    };

    #[test]
    fn delta_w_grows_with_the_key_and_with_the_tolerated_depth_error() {
        let cfg = IndexingConfig::default();
        let small = delta_w(50.0, HEAD_ON, &cfg);
        let large = delta_w(200.0, HEAD_ON, &cfg);
        assert!(small > cfg.c_n_px && large > small);
        // Head-on, eq. 4's orientation term is |sin(90° ± ε)/sin 90° − 1| = 1 − cos ε.
        let expected = cfg.c_n_px
            + 200.0 * (1.0 / (1.0 - cfg.eps_par_fraction) - 1.0 + 1.0 - cfg.eps_phi_rad.cos());
        assert!((large - expected).abs() < 1e-9);
    }

    #[test]
    fn a_scaled_and_shifted_view_of_the_prediction_gives_the_true_object() {
        // Predicted: edges at 200, 210, 400, 410; object from 210 to 400.
        let cfg = IndexingConfig::default();
        let pred = prediction(&[200.0, 210.0, 400.0, 410.0], [210.0, 400.0]);
        let table = IndexTable::build(&pred, 240.0, &cfg);
        assert_eq!(table.len(), 6);
        // Seen 10 % closer and 30 px to the right: everything scales by 1.1 about 305.
        let seen: Vec<ImageSegment> = [200.0, 210.0, 400.0, 410.0]
            .iter()
            .map(|u| upright(305.0 + 30.0 + 1.1 * (u - 305.0)))
            .collect();
        let pairs = extracted_pairs(&seen, &Verticals::LEVEL, 240.0, &cfg);
        let mut hyps = Vec::new();
        for pair in &pairs {
            table.hypotheses(pair, HEAD_ON, &cfg, &mut hyps);
        }
        let fused = fuse_image_hypotheses(&hyps, &cfg);
        let best = fused[0];
        assert!((best.x_px - 335.0).abs() < 1e-6, "{fused:?}");
        assert!((best.w_px - 1.1 * 190.0).abs() < 1e-6);
    }

    #[test]
    fn verification_prefers_the_scale_that_lines_up_every_edge_and_refits_it() {
        let pred = prediction(&[100.0, 110.0, 200.0, 210.0, 300.0, 310.0], [110.0, 300.0]);
        // Seen 10 % larger about the same centre (205), with a 1 px error on one edge.
        let seen: Vec<ImageSegment> = [100.0, 110.0, 200.0, 210.0, 300.0, 310.0]
            .iter()
            .enumerate()
            .map(|(i, u)| upright(205.0 + 1.1 * (u - 205.0) + if i == 2 { 1.0 } else { 0.0 }))
            .collect();
        let right = ImageHypothesis {
            x_px: 205.5,
            w_px: 1.1 * 190.0 + 2.0,
            p: 1.0,
            a: 1.0,
        };
        // A wrong scale that puts the two outer edges on outer segments only.
        let wrong = ImageHypothesis {
            x_px: 205.0,
            w_px: 190.0 * 1.1 * 210.0 / 200.0,
            p: 1.0,
            a: 1.0,
        };
        let v_right = verify(&right, &pred, &seen, 240.0, 4.0, 0.1);
        let v_wrong = verify(&wrong, &pred, &seen, 240.0, 4.0, 0.1);
        assert_eq!(v_right.matched, 6);
        assert!(v_wrong.matched < 6, "{v_wrong:?}");
        assert!((v_right.hypothesis.w_px - 209.0).abs() < 0.5, "{v_right:?}");
        assert!((v_right.hypothesis.x_px - 205.0).abs() < 0.5);
    }

    #[test]
    fn a_segment_reaching_below_the_floor_at_the_hypothesised_depth_does_not_match() {
        // Three edges whose floor points are on row 400; the hypothesis keeps the scale.
        let mut pred = prediction(&[200.0, 300.0, 400.0], [200.0, 400.0]);
        // Level, 1 m below a camera with f_y = 800 px, 5 m ahead: row 240 + 800 / 5.
        for e in &mut pred.edges {
            e.floor = Some(FloorPoint {
                along_floor: nalgebra::Vector3::new(0.0, 0.0, 5.0),
                vertical: nalgebra::Vector3::new(0.0, 1.0, 0.0),
                fy_px: 800.0,
                cy_px: 240.0,
            });
        }
        let h = ImageHypothesis {
            x_px: 300.0,
            w_px: 200.0,
            p: 1.0,
            a: 1.0,
        };
        // A nearer object's edge ends 100 px lower, a door edge 20 px lower (within 10 %
        // of its 350 px).
        let seen = [
            ImageSegment::new([200.0, 50.0], [200.0, 500.0]),
            ImageSegment::new([300.0, 50.0], [300.0, 420.0]),
            upright(400.0),
        ];
        let v = verify(&h, &pred, &seen, 240.0, 4.0, 0.1);
        let matched: Vec<f64> = v.matches.iter().map(|m| m.1).collect();
        assert_eq!(matched, vec![300.0, 400.0], "{v:?}");
        // Half the scale puts the door twice as far: its floor row moves up to 320, and
        // an edge ending at 380 no longer fits.
        let far = ImageHypothesis { w_px: 100.0, ..h };
        let seen_far = [
            ImageSegment::new([250.0, 100.0], [250.0, 380.0]),
            ImageSegment::new([300.0, 100.0], [300.0, 320.0]),
        ];
        let v = verify(&far, &pred, &seen_far, 240.0, 4.0, 0.1);
        let matched: Vec<f64> = v.matches.iter().map(|m| m.1).collect();
        assert_eq!(matched, vec![300.0], "{v:?}");
    }

    #[test]
    fn preselection_drops_slanted_short_and_far_away_segments() {
        let cfg = IndexingConfig::default();
        let pred = prediction(&[200.0, 400.0], [200.0, 400.0]);
        let segments = [
            upright(300.0),
            ImageSegment::new([300.0, 50.0], [400.0, 400.0]),
            ImageSegment::new([250.0, 100.0], [250.0, 110.0]),
            upright(40.0),
        ];
        let kept = preselect(&segments, &pred, 240.0, &cfg);
        assert_eq!(kept, vec![upright(300.0)]);
    }

    #[test]
    fn regression_eq5_stays_positive_two_widths_out_in_a_widened_gate_with_the_knee() {
        let mut cfg = IndexingConfig {
            max_center_shift_fraction: 2.4,
            ..IndexingConfig::default()
        };
        // The paper's eq. 5: below zero past two widths.
        assert!((displacement(240.0, 100.0, &cfg) - 2.4).abs() < 1e-12);
        cfg.shift_knee_fraction = Some(0.8);
        assert!((displacement(50.0, 100.0, &cfg) - 0.5).abs() < 1e-12);
        // 0.8 in full, the 1.2 beyond at a third.
        assert!((displacement(200.0, 100.0, &cfg) - 1.2).abs() < 1e-12);
        assert!(1.0 - cfg.c[1] * displacement(240.0, 100.0, &cfg) > 0.0);
    }

    #[test]
    fn a_lone_pair_from_the_other_side_of_the_frame_is_rejected() {
        let cfg = IndexingConfig::default();
        let pred = prediction(&[200.0, 210.0, 400.0, 410.0], [210.0, 400.0]);
        let table = IndexTable::build(&pred, 240.0, &cfg);
        // A 10 px pair far right of the predicted hinge-side pair matches only the
        // lock-side entry: its centre is within 80 % of w_obj only of that one.
        let pair = ExtractedPair {
            w_key_px: 10.0,
            x_key_px: 405.0,
            segments: [0, 1],
        };
        let mut hyps = Vec::new();
        table.hypotheses(&pair, HEAD_ON, &cfg, &mut hyps);
        assert!(
            hyps.iter().all(|h| (h.x_px - 305.0).abs() < 1.0),
            "{hyps:?}"
        );
    }
}

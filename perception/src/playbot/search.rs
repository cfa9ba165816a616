//! Seed 002 §3.3–3.4's multiscale hypothesize-and-test door search: hypotheses on the
//! detected beams, a coarse-to-fine rejection by the corner images `B_i^s`, and the line
//! score p(h) of eqs. 1–2 on the Canny images, evaluated in parallel (rayon).

use super::model::FrameModel;
use super::views::{Beam, View};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Where the door centre may be (§3.3): a box about a mean in the base frame
/// (WHEELCHAIR CENTER) and a yaw interval, metres and radians.
///
/// The paper's X (lateral), Y (vertical) and Z (forward) are the base frame's y, z and x.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SearchRegion {
    /// Door centre's mean, base frame (x forward, y left, z up), metres: Zmean, Xmean,
    /// Ymean.
    pub centre_mean_m: [f64; 3],
    /// Half-extent of the box about it, metres: Zvar, Xvar, Yvar.
    pub centre_var_m: [f64; 3],
    /// The door's yaw: the model's x axis turned from the base's −y about +z, radians
    /// (0: the door faces the base squarely); degreeMean.
    pub yaw_mean_rad: f64,
    /// Half-width of the yaw interval, radians: degreeVar.
    pub yaw_var_rad: f64,
}

impl SearchRegion {
    fn contains(&self, centre: &Point3<f64>) -> bool {
        (0..3).all(|i| (centre[i] - self.centre_mean_m[i]).abs() <= self.centre_var_m[i])
    }
}

/// The search's resolution (§3.4, §5).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SearchParams {
    /// grainSizeDist: spacing of the samples along a beam at scale 0, metres.
    pub grain_dist_m: f64,
    /// grainSizeAngle: spacing of the yaw samples, radians.
    pub grain_angle_rad: f64,
    /// Number of scales (`s_max`; the paper: up to 5).
    pub scales: u32,
    /// `radius` of the corner images at scale 0, pixels (the paper: 2–3).
    pub radius_px: u32,
    /// M′: corners a hypothesis must find in the corner images (of M = 4).
    pub min_corners: usize,
}

impl Default for SearchParams {
    /// Phase I's settings (§5): 1 cm, 1°, 5 scales, radius 2 px, M′ = M = 4.
    fn default() -> Self {
        Self {
            grain_dist_m: 0.01,
            grain_angle_rad: 1f64.to_radians(),
            scales: 5,
            radius_px: 2,
            min_corners: 4,
        }
    }
}

/// One door hypothesis: model corner `corner` on beam `beam` at `arclength_m` from the
/// camera, the model turned by `yaw_rad` about the vertical through it.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Hypothesis {
    beam: u32,
    corner: u8,
    arclength_m: f64,
    yaw_rad: f64,
}

/// The door the search found.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FrameHypothesis {
    /// Door centre (the mean of the four corners), base frame, metres.
    pub centre_in_base_m: [f64; 3],
    /// The door's yaw (see [`SearchRegion::yaw_mean_rad`]), radians.
    pub yaw_rad: f64,
    /// Its likelihood p(h) of eq. 2, in (0, 1].
    pub p: f64,
}

impl FrameHypothesis {
    /// The model frame in the base frame, for a model whose centre is `model_centre`.
    pub fn base_from_model(&self, model_centre: &Point3<f64>) -> Isometry3<f64> {
        let rotation = model_rotation(self.yaw_rad);
        let centre = Vector3::from(self.centre_in_base_m);
        Isometry3::from_parts(
            Translation3::from(centre - rotation * model_centre.coords),
            rotation,
        )
    }
}

/// What a search did, for reports and plots (Fig. 3(f)).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct SearchStats {
    /// Corners detected over all views (§5: about 8,000 in phase I).
    pub corners: usize,
    /// |H^s| from the coarsest scale down to scale 0.
    pub hypotheses_per_scale: Vec<usize>,
    /// Hypotheses scored by eq. 2 (H^0 less those rejected at scale 0).
    pub scored: usize,
}

/// The model's rotation into the base frame at `yaw_rad`: its x axis from −y turned
/// about +z.
fn model_rotation(yaw_rad: f64) -> UnitQuaternion<f64> {
    UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw_rad - std::f64::consts::FRAC_PI_2)
}

/// Seed 002's door search over a sweep of views (§3.3–3.4): the most likely door in
/// `region` and what the search did. `None` when no hypothesis survives the corner
/// test at scale 0.
pub fn search(
    views: &[View],
    model: &FrameModel,
    region: &SearchRegion,
    params: &SearchParams,
) -> (Option<FrameHypothesis>, SearchStats) {
    let beams: Vec<Beam> = views.iter().flat_map(View::beams).collect();
    let search = Search {
        views,
        beams: &beams,
        corners: model.corners(),
        centre: model.centre(),
        lines: model.lines(),
        region,
        params,
    };
    let mut stats = SearchStats {
        corners: beams.len(),
        ..SearchStats::default()
    };
    let top = params.scales.max(1) - 1;
    let mut hypotheses = search.generate(top);
    for scale in (0..=top).rev() {
        stats.hypotheses_per_scale.push(hypotheses.len());
        let radius = params.radius_px.max(1 << scale);
        hypotheses.retain(|h| search.corners_found(h, radius));
        if scale > 0 {
            hypotheses = search.refine(&hypotheses, scale);
        }
    }
    let hypotheses = search.distinct(hypotheses);
    stats.scored = hypotheses.len();
    let best = search.most_likely(&hypotheses);
    (best, stats)
}

/// One search's inputs.
struct Search<'a> {
    views: &'a [View],
    beams: &'a [Beam],
    corners: [Point3<f64>; 4],
    centre: Point3<f64>,
    lines: [[Point3<f64>; 2]; 6],
    region: &'a SearchRegion,
    params: &'a SearchParams,
}

impl Search<'_> {
    /// The model in the base frame under hypothesis `h`.
    fn base_from_model(&self, h: &Hypothesis) -> Isometry3<f64> {
        let beam = &self.beams[h.beam as usize];
        let at = beam.origin_m + beam.direction.into_inner() * h.arclength_m;
        let rotation = model_rotation(h.yaw_rad);
        let corner = self.corners[usize::from(h.corner)].coords;
        Isometry3::from_parts(Translation3::from(at.coords - rotation * corner), rotation)
    }

    /// The door centre under `h`, base frame.
    fn centre_of(&self, h: &Hypothesis) -> Point3<f64> {
        self.base_from_model(h) * self.centre
    }

    /// H^s at the coarsest scale: every corner on every beam, sampled every
    /// grainSizeDist · 2^s where its door centre can meet the region's height band,
    /// turned through the yaw interval, kept where the centre falls in the region.
    fn generate(&self, scale: u32) -> Vec<Hypothesis> {
        let step = self.params.grain_dist_m * f64::from(1u32 << scale);
        let yaws = self.yaws();
        (0..self.beams.len())
            .into_par_iter()
            .flat_map_iter(|b| {
                let mut out = Vec::new();
                for corner in 0..4u8 {
                    for t in self.arclengths(b, corner, step) {
                        for &yaw_rad in &yaws {
                            let h = Hypothesis {
                                beam: b as u32,
                                corner,
                                arclength_m: t,
                                yaw_rad,
                            };
                            if self.region.contains(&self.centre_of(&h)) {
                                out.push(h);
                            }
                        }
                    }
                }
                out
            })
            .collect()
    }

    /// The yaw samples: degreeMean ± degreeVar every grainSizeAngle, radians.
    fn yaws(&self) -> Vec<f64> {
        let (mean, var) = (self.region.yaw_mean_rad, self.region.yaw_var_rad);
        let step = self.params.grain_angle_rad.max(1e-6);
        let n = (2.0 * var / step).floor() as i64;
        (0..=n).map(|i| mean - var + i as f64 * step).collect()
    }

    /// Arclengths along beam `b` every `step` where model corner `corner` puts the door
    /// centre within the region's height band, metres; the band's middle when no grid
    /// point falls in it, so a short band is never skipped.
    fn arclengths(&self, b: usize, corner: u8, step: f64) -> Vec<f64> {
        let beam = &self.beams[b];
        let (o, d) = (beam.origin_m, beam.direction.into_inner());
        let rise = self.centre.z - self.corners[usize::from(corner)].z;
        let [zmean, xmean, ymean] = self.region.centre_mean_m;
        let [zvar, xvar, yvar] = self.region.centre_var_m;
        let reach = (zmean.abs() + zvar).hypot(xmean.abs() + xvar) + self.corners[3].x.abs();
        let (mut t0, mut t1): (f64, f64) = (0.2, reach + o.coords.xy().norm());
        if d.z.abs() > 1e-9 {
            let a = (ymean - yvar - rise - o.z) / d.z;
            let b = (ymean + yvar - rise - o.z) / d.z;
            t0 = t0.max(a.min(b));
            t1 = t1.min(a.max(b));
        } else if ((o.z + rise) - ymean).abs() > yvar {
            return Vec::new();
        }
        if t0 > t1 {
            return Vec::new();
        }
        let (first, last) = ((t0 / step).ceil() as i64, (t1 / step).floor() as i64);
        if first > last {
            return vec![0.5 * (t0 + t1)];
        }
        (first..=last).map(|i| i as f64 * step).collect()
    }

    /// Whether at least M′ of the hypothesis's corners reproject within `radius_px` of a
    /// detected corner in at least one view (a labelling of 1 in some `B_i^s`).
    fn corners_found(&self, h: &Hypothesis, radius_px: u32) -> bool {
        let base_from_model = self.base_from_model(h);
        let allowed_misses = 4usize.saturating_sub(self.params.min_corners);
        let mut misses = 0;
        for c in &self.corners {
            let p = base_from_model * c;
            let found = self
                .views
                .iter()
                .any(|v| v.project(&p).is_some_and(|uv| v.near_corner(uv, radius_px)));
            if !found {
                misses += 1;
                if misses > allowed_misses {
                    return false;
                }
            }
        }
        true
    }

    /// H^{s−1}: each survivor of scale `scale` shifted by ± grainSizeDist · 2^s / 3 along
    /// its beam.
    fn refine(&self, survivors: &[Hypothesis], scale: u32) -> Vec<Hypothesis> {
        let shift = self.params.grain_dist_m * f64::from(1u32 << scale) / 3.0;
        survivors
            .iter()
            .flat_map(|h| {
                [-shift, shift].map(|s| Hypothesis {
                    arclength_m: h.arclength_m + s,
                    ..*h
                })
            })
            .collect()
    }

    /// One hypothesis per door pose: hypotheses from different beams and corners that
    /// put the door centre in the same millimetre with the same yaw sample score alike,
    /// so only the first of each (in beam, corner, arclength order) is scored.
    fn distinct(&self, hypotheses: Vec<Hypothesis>) -> Vec<Hypothesis> {
        let key = |h: &Hypothesis| {
            let c = self.centre_of(h);
            let mm = |v: f64| (v * 1000.0).round() as i64;
            let yaw = (h.yaw_rad / self.params.grain_angle_rad.max(1e-9)).round() as i64;
            [mm(c.x), mm(c.y), mm(c.z), yaw]
        };
        let mut keyed: Vec<([i64; 4], usize)> = hypotheses
            .iter()
            .enumerate()
            .map(|(i, h)| (key(h), i))
            .collect();
        keyed.sort_unstable();
        keyed.dedup_by_key(|(k, _)| *k);
        let mut first: Vec<usize> = keyed.into_iter().map(|(_, i)| i).collect();
        first.sort_unstable();
        first.into_iter().map(|i| hypotheses[i]).collect()
    }

    /// The hypothesis of largest p(h), the earlier one on ties; in parallel.
    fn most_likely(&self, hypotheses: &[Hypothesis]) -> Option<FrameHypothesis> {
        let (index, p) = hypotheses
            .par_iter()
            .enumerate()
            .map(|(i, h)| (i, self.likelihood(h)))
            .reduce_with(|a, b| {
                if b.1 > a.1 || (b.1 == a.1 && b.0 < a.0) {
                    b
                } else {
                    a
                }
            })?;
        let h = &hypotheses[index];
        Some(FrameHypothesis {
            centre_in_base_m: self.centre_of(h).coords.into(),
            yaw_rad: h.yaw_rad,
            p,
        })
    }

    /// p(h) of eq. 2 with equal weights: exp(−mean over the six lines of V_i).
    fn likelihood(&self, h: &Hypothesis) -> f64 {
        let base_from_model = self.base_from_model(h);
        let total: f64 = self
            .lines
            .iter()
            .map(|[a, b]| self.line_score(&(base_from_model * a), &(base_from_model * b)))
            .sum();
        (-total / self.lines.len() as f64).exp()
    }

    /// V_i of eq. 1 for the model line a–b (base frame): the fraction of its 2-pixel
    /// samples with no Canny edge across it (a 3-pixel perpendicular), pooled over the
    /// views, weighted by the share q_i of the line in some view; the unseen share
    /// counts as missing.
    fn line_score(&self, a: &Point3<f64>, b: &Point3<f64>) -> f64 {
        let q = self.seen_share(a, b);
        let (mut missing, mut samples) = (0usize, 0usize);
        for view in self.views {
            let Some([pa, pb]) = view.clip_segment(a, b) else {
                continue;
            };
            let (du, dv) = (pb[0] - pa[0], pb[1] - pa[1]);
            let length = du.hypot(dv);
            let n = (length / 2.0).floor() as usize + 1;
            let normal = if length > 0.0 {
                [-dv / length, du / length]
            } else {
                [0.0, 0.0]
            };
            for k in 0..n {
                let t = if n > 1 {
                    k as f64 / (n - 1) as f64
                } else {
                    0.0
                };
                let p = [pa[0] + t * du, pa[1] + t * dv];
                let hit = (-1..=1).any(|o| {
                    let o = f64::from(o);
                    view.edge_at([p[0] + o * normal[0], p[1] + o * normal[1]])
                });
                samples += 1;
                missing += usize::from(!hit);
            }
        }
        if samples == 0 {
            return 1.0;
        }
        q * (missing as f64 / samples as f64) + (1.0 - q)
    }

    /// q_i: the share of the model line a–b (base frame) that falls in at least one
    /// view, from 64 points along it.
    fn seen_share(&self, a: &Point3<f64>, b: &Point3<f64>) -> f64 {
        const POINTS: usize = 64;
        let seen = (0..POINTS)
            .filter(|&k| {
                let t = (k as f64 + 0.5) / POINTS as f64;
                let p = a + (b - a) * t;
                self.views.iter().any(|v| v.project(&p).is_some())
            })
            .count();
        seen as f64 / POINTS as f64
    }
}

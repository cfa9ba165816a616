//! Training a cascade (Viola and Jones): each stage is AdaBoost on decision stumps over a
//! seeded random subset of the Haar features, grown until it keeps `min_hit_rate` of the
//! positives with at most `max_false_alarm` of the negatives; each stage's negatives are
//! windows of the negative images that every earlier stage still passes (bootstrapping).

use super::{Cascade, HaarFeature, IntegralImage, PixelBox, Stage, Stump, all_features};
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// An image to draw negative windows from, with the boxes no window may overlap (where the
/// object is).
#[derive(Debug, Clone, PartialEq)]
pub struct NegativeImage {
    /// Columns.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// Grey levels, row-major.
    pub grey: Vec<u8>,
    /// Boxes holding the object, pixels.
    pub exclude: Vec<PixelBox>,
}

/// Training settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrainParams {
    /// Stages at most.
    pub max_stages: usize,
    /// Weak classifiers per stage at most.
    pub max_stumps: usize,
    /// Positives each stage keeps, at least (Viola and Jones' d).
    pub min_hit_rate: f64,
    /// Negatives each stage passes, at most (their f).
    pub max_false_alarm: f64,
    /// Features drawn from all of the window's.
    pub features: usize,
    /// Negative windows per stage.
    pub negatives: usize,
    /// Random windows tried per negative wanted before the negatives count as exhausted.
    pub tries_per_negative: usize,
    /// Seed of the feature subset and the negative windows.
    pub seed: u64,
}

impl Default for TrainParams {
    fn default() -> Self {
        Self {
            max_stages: 12,
            max_stumps: 40,
            min_hit_rate: 0.995,
            max_false_alarm: 0.5,
            features: 4000,
            negatives: 3000,
            tries_per_negative: 2000,
            seed: 1,
        }
    }
}

/// What a stage reached on its training set.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct StageReport {
    /// The stage, from 1.
    pub stage: usize,
    /// Weak classifiers.
    pub stumps: usize,
    /// Positives kept.
    pub hit_rate: f64,
    /// Negatives passed.
    pub false_alarm: f64,
    /// Negatives it was trained on.
    pub negatives: usize,
    /// Random windows tried to find them.
    pub tried: usize,
}

/// What training reached.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrainReport {
    /// Per stage.
    pub stages: Vec<StageReport>,
    /// Why training stopped.
    pub stopped: String,
}

/// Why a cascade cannot be trained.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TrainError {
    /// Bad inputs, said why.
    #[error("cascade training: {0}")]
    Input(String),
}

/// One training window: an integral image, the window's top-left and scale.
#[derive(Debug, Clone, Copy)]
struct Window {
    image: usize,
    u: usize,
    v: usize,
    scale: f64,
}

/// The samples of one stage and their feature values.
struct StageSet<'a> {
    images: &'a [IntegralImage],
    window: [u32; 2],
    positives: Vec<Window>,
    negatives: Vec<Window>,
}

impl StageSet<'_> {
    fn windows(&self) -> impl Iterator<Item = &Window> {
        self.positives.iter().chain(&self.negatives)
    }

    /// values[f][i]: feature f on sample i (positives first).
    fn values(&self, features: &[HaarFeature]) -> Vec<Vec<f32>> {
        let sigmas: Vec<f32> = self.windows().map(|w| self.sigma(w)).collect();
        features
            .par_iter()
            .map(|f| {
                self.windows()
                    .zip(&sigmas)
                    .map(|(w, &s)| f.value(&self.images[w.image], w.u, w.v, w.scale, s))
                    .collect()
            })
            .collect()
    }

    /// The grey-level spread of the window, as [`Cascade::classify`] takes it.
    fn sigma(&self, w: &Window) -> f32 {
        let [ww, wh] = self
            .window
            .map(|x| (f64::from(x) * w.scale).round() as usize);
        self.images[w.image]
            .std_dev(w.u, w.v, ww, wh)
            .unwrap_or(1.0)
    }
}

/// Trains a cascade for `window`-pixel windows (width, height) from `positives` (each a
/// window-sized grey patch, row-major) and windows of `negatives`, reporting each stage
/// through `progress`.
pub fn train(
    object: &str,
    window: [u32; 2],
    positives: &[Vec<u8>],
    negatives: &[NegativeImage],
    params: &TrainParams,
    progress: impl Fn(&StageReport),
) -> Result<(Cascade, TrainReport), TrainError> {
    let [w, h] = window.map(|x| x as usize);
    check_inputs(window, positives, negatives)?;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(params.seed);
    let mut features = all_features(w as u8, h as u8, 1, 1);
    features.shuffle(&mut rng);
    features.truncate(params.features.max(1));
    let mut images: Vec<IntegralImage> = positives
        .iter()
        .map(|p| IntegralImage::new(w, h, p))
        .collect();
    let first_negative = images.len();
    images.extend(
        negatives
            .iter()
            .map(|n| IntegralImage::new(n.width, n.height, &n.grey)),
    );
    let mut cascade = Cascade {
        object: object.to_owned(),
        window,
        stages: Vec::new(),
    };
    let mut report = TrainReport {
        stages: Vec::new(),
        stopped: format!("reached {} stages", params.max_stages),
    };
    for _ in 0..params.max_stages {
        let kept: Vec<Window> = (0..positives.len())
            .map(|image| Window {
                image,
                u: 0,
                v: 0,
                scale: 1.0,
            })
            .filter(|p| {
                cascade
                    .classify(&images[p.image], p.u, p.v, p.scale)
                    .is_some()
            })
            .collect();
        let (found, tried) = sample_negatives(
            &cascade,
            &images,
            first_negative,
            negatives,
            params,
            &mut rng,
        );
        if found.len() < 10 {
            report.stopped = format!(
                "negatives exhausted: {} of {tried} windows pass",
                found.len()
            );
            break;
        }
        let set = StageSet {
            images: &images,
            window,
            positives: kept,
            negatives: found,
        };
        let (stage, mut stage_report) = train_stage(&set, &features, params, tried);
        stage_report.stage = cascade.stages.len() + 1;
        progress(&stage_report);
        report.stages.push(stage_report);
        cascade.stages.push(stage);
    }
    Ok((cascade, report))
}

fn check_inputs(
    window: [u32; 2],
    positives: &[Vec<u8>],
    negatives: &[NegativeImage],
) -> Result<(), TrainError> {
    let [w, h] = window.map(|x| x as usize);
    if !(2..=255).contains(&w) || !(2..=255).contains(&h) {
        return Err(TrainError::Input(format!(
            "window {w}×{h} px: each side must be 2 to 255"
        )));
    }
    if let Some(i) = positives.iter().position(|p| p.len() != w * h) {
        return Err(TrainError::Input(format!(
            "positive {i} has {} pixels, not {w}×{h}",
            positives[i].len()
        )));
    }
    if positives.is_empty() || negatives.is_empty() {
        return Err(TrainError::Input(
            "needs at least one positive and one negative image".into(),
        ));
    }
    if let Some(i) = negatives
        .iter()
        .position(|n| n.grey.len() != n.width * n.height)
    {
        return Err(TrainError::Input(format!(
            "negative image {i}: {} pixels for {}×{}",
            negatives[i].grey.len(),
            negatives[i].width,
            negatives[i].height
        )));
    }
    Ok(())
}

/// Up to `params.negatives` random windows of the negative images, off their excluded
/// boxes, that the cascade so far passes; and how many windows were tried.
fn sample_negatives(
    cascade: &Cascade,
    images: &[IntegralImage],
    first: usize,
    negatives: &[NegativeImage],
    params: &TrainParams,
    rng: &mut impl Rng,
) -> (Vec<Window>, usize) {
    let [w, h] = cascade.window.map(f64::from);
    let mut found = Vec::new();
    let budget = params.negatives * params.tries_per_negative.max(1);
    let mut tried = 0;
    while found.len() < params.negatives && tried < budget {
        tried += 1;
        let i = rng.random_range(0..negatives.len());
        let n = &negatives[i];
        let max_scale = (n.width as f64 / w).min(n.height as f64 / h);
        if max_scale < 1.0 {
            continue;
        }
        let scale = max_scale.powf(rng.random::<f64>());
        let (sw, sh) = ((w * scale).round(), (h * scale).round());
        let u = rng
            .random_range(0.0..=(n.width as f64 - sw).max(0.0))
            .floor();
        let v = rng
            .random_range(0.0..=(n.height as f64 - sh).max(0.0))
            .floor();
        let b = PixelBox {
            u,
            v,
            width: sw,
            height: sh,
        };
        if n.exclude.iter().any(|x| b.overlap(x) > 0.1) {
            continue;
        }
        let window = Window {
            image: first + i,
            u: u as usize,
            v: v as usize,
            scale,
        };
        if cascade
            .classify(&images[window.image], window.u, window.v, scale)
            .is_some()
        {
            found.push(window);
        }
    }
    (found, tried)
}

/// AdaBoost rounds until the stage keeps `min_hit_rate` of the positives with at most
/// `max_false_alarm` of the negatives, or `max_stumps`.
fn train_stage(
    set: &StageSet<'_>,
    features: &[HaarFeature],
    params: &TrainParams,
    tried: usize,
) -> (Stage, StageReport) {
    let values = set.values(features);
    let order: Vec<Vec<u32>> = values
        .par_iter()
        .map(|v| {
            let mut idx: Vec<u32> = (0..v.len() as u32).collect();
            idx.sort_by(|&a, &b| v[a as usize].total_cmp(&v[b as usize]).then(a.cmp(&b)));
            idx
        })
        .collect();
    let n_pos = set.positives.len();
    let n = n_pos + set.negatives.len();
    let is_pos = |i: usize| i < n_pos;
    let mut weights: Vec<f64> = (0..n)
        .map(|i| {
            if is_pos(i) {
                0.5 / n_pos.max(1) as f64
            } else {
                0.5 / set.negatives.len() as f64
            }
        })
        .collect();
    let mut stage = Stage {
        stumps: Vec::new(),
        threshold: 0.0,
    };
    let mut scores = vec![0.0f32; n];
    let mut report = StageReport {
        stage: 0,
        stumps: 0,
        hit_rate: 1.0,
        false_alarm: 1.0,
        negatives: set.negatives.len(),
        tried,
    };
    while stage.stumps.len() < params.max_stumps.max(1) {
        let total: f64 = weights.iter().sum();
        weights.iter_mut().for_each(|w| *w /= total);
        let (f, threshold, polarity, error) = best_stump(&values, &order, &weights, n_pos);
        let error = error.clamp(1e-10, 0.5 - 1e-10);
        let beta = error / (1.0 - error);
        let stump = Stump {
            feature: features[f],
            threshold,
            polarity,
            alpha: (1.0 / beta).ln() as f32,
        };
        for (i, w) in weights.iter_mut().enumerate() {
            let votes = stump.votes(values[f][i]);
            if votes {
                scores[i] += stump.alpha;
            }
            if votes == is_pos(i) {
                *w *= beta;
            }
        }
        stage.stumps.push(stump);
        let (threshold, hit, fa) = stage_threshold(&scores, n_pos, params.min_hit_rate);
        stage.threshold = threshold;
        report = StageReport {
            stumps: stage.stumps.len(),
            hit_rate: hit,
            false_alarm: fa,
            ..report
        };
        if fa <= params.max_false_alarm {
            break;
        }
    }
    (stage, report)
}

/// The stump of least weighted error: (feature, threshold, polarity, error); ties go to
/// the lower feature index.
fn best_stump(
    values: &[Vec<f32>],
    order: &[Vec<u32>],
    weights: &[f64],
    n_pos: usize,
) -> (usize, f32, i8, f64) {
    let total_pos: f64 = weights[..n_pos].iter().sum();
    let total_neg: f64 = weights[n_pos..].iter().sum();
    values
        .par_iter()
        .zip(order)
        .enumerate()
        .map(|(f, (v, idx))| {
            let (mut below_pos, mut below_neg) = (0.0, 0.0);
            let mut best = (f32::NEG_INFINITY, 1i8, f64::INFINITY);
            for (k, &i) in idx.iter().enumerate() {
                // A threshold just above sample k: everything up to k is below it.
                let i = i as usize;
                if i < n_pos {
                    below_pos += weights[i];
                } else {
                    below_neg += weights[i];
                }
                let next = idx.get(k + 1).map(|&j| v[j as usize]);
                if next == Some(v[i]) {
                    continue;
                }
                let threshold = next.map_or(v[i] + 1.0, |x| 0.5 * (v[i] + x));
                let below = below_neg + (total_pos - below_pos);
                let above = below_pos + (total_neg - below_neg);
                if below < best.2 {
                    best = (threshold, 1, below);
                }
                if above < best.2 {
                    best = (threshold, -1, above);
                }
            }
            (f, best.0, best.1, best.2)
        })
        .min_by(|a, b| a.3.total_cmp(&b.3).then(a.0.cmp(&b.0)))
        .unwrap_or((0, 0.0, 1, 0.5))
}

/// The highest threshold keeping `min_hit` of the positives' scores, and the hit and
/// false-alarm rates at it.
fn stage_threshold(scores: &[f32], n_pos: usize, min_hit: f64) -> (f32, f64, f64) {
    let mut pos: Vec<f32> = scores[..n_pos].to_vec();
    pos.sort_by(|a, b| a.total_cmp(b));
    let drop = ((1.0 - min_hit) * n_pos as f64).floor() as usize;
    let threshold = pos
        .get(drop.min(n_pos.saturating_sub(1)))
        .copied()
        .unwrap_or(0.0)
        - 1e-4;
    let rate =
        |s: &[f32]| s.iter().filter(|&&x| x >= threshold).count() as f64 / s.len().max(1) as f64;
    (threshold, rate(&scores[..n_pos]), rate(&scores[n_pos..]))
}

//! Seed 000 §5.3.4's unsupervised variant of the 1D-CNN: two keypoints with no given
//! meaning, learned from pairs of views of the same door. Each view's ground truth puts
//! its keypoints into door coordinates (origin at the hinge, +x towards the lock); the
//! *consistency loss* is the MSE between the two views' keypoints there — the projection
//! of Fig. 11 from one view into the other, both ways, which a rigid motion leaves the
//! same — and the *distance loss* of eq. 1, `ReLU(0.8 − |k₁ − k₂|)`, keeps the two
//! keypoints apart. §5.3.5 scores the result as the spread of each keypoint in door
//! coordinates over the views of one door (Table 4).

use crate::cnn::{CnnConfig, DoorCnn};
use crate::example::LaserExample;
use crate::model_file::LearnedNet;
use crate::train::{Batch, KeypointNet, Split, TrainConfig, adamw, cosine_lr};
use candle_core::{D, Device, Result, Tensor};
use candle_nn::Optimizer;
use doorsim_perception::laser::histogram::{AUX_INPUTS, HISTOGRAM_BINS, HISTOGRAM_CHANNELS};
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Eq. 1's margin, metres ("selected to match the average door width").
pub const DISTANCE_MARGIN_M: f32 = 0.8;

/// Outputs of the unsupervised network: x and y of two keypoints in the baseline frame.
pub const UNSUPERVISED_OUTPUTS: usize = 4;

/// The 1D-CNN of §5.3.2 with four outputs instead of six.
pub fn unsupervised_config() -> CnnConfig {
    CnnConfig {
        outputs: UNSUPERVISED_OUTPUTS,
        ..CnnConfig::default()
    }
}

/// A 1D-CNN trained without labels: its four outputs are two keypoints in the baseline
/// frame, metres.
#[derive(Debug, Clone)]
pub struct UnsupervisedCnn(pub DoorCnn);

impl KeypointNet for UnsupervisedCnn {
    fn forward_batch(&self, batch: &Batch) -> Result<Tensor> {
        self.0.forward(&batch.histogram, &batch.aux)
    }
    fn vars(&self) -> Vec<candle_core::Var> {
        self.0.vars()
    }
}

impl LearnedNet for UnsupervisedCnn {
    type Config = CnnConfig;
    const FAMILY: &'static str = "unsupervised";
    const COMMITTED: &'static [u8] =
        include_bytes!("../../../assets/models/laser_unsupervised.safetensors");
    fn config(&self) -> CnnConfig {
        self.0.config()
    }
    fn params(&self) -> &crate::params::Params {
        self.0.params()
    }
    fn from_params(config: CnnConfig, params: crate::params::Params) -> Result<Self> {
        DoorCnn::from_params(config, params).map(Self)
    }
    type Runner = crate::inference::CnnRunner;
    fn runner(&self) -> Result<crate::inference::CnnRunner> {
        crate::inference::CnnRunner::new(&self.0)
    }
}

/// Which views show the same door: examples with equal `door` are pairs for training.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub struct ViewGroup {
    /// The door instance (its type in the catalogue, and the side it is seen from).
    pub door: u32,
    /// Seen from the inside (the swing side).
    pub inside: bool,
    /// The leaf closed.
    pub closed: bool,
}

/// One epoch's figures.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PairEpochRecord {
    /// 1-based epoch.
    pub epoch: usize,
    /// Mean training loss (consistency + distance).
    pub train_loss: f64,
    /// Validation mean keypoint spread in door coordinates, metres (Table 4's "abs").
    pub validation_spread_m: f64,
    /// Wall time of the epoch, seconds.
    pub seconds: f64,
}

/// A batch of view pairs as tensors.
struct PairBatch {
    histogram: [Tensor; 2],
    aux: [Tensor; 2],
    /// Per view: hinge x, y and the hinge→lock unit vector, `[B, 4]`.
    door: [Tensor; 2],
}

impl PairBatch {
    fn of(examples: &[LaserExample], pairs: &[(usize, usize)]) -> Result<Self> {
        let view = |pick: fn(&(usize, usize)) -> usize| -> Result<(Tensor, Tensor, Tensor)> {
            let idx: Vec<usize> = pairs.iter().map(pick).collect();
            view_tensors(examples, &idx)
        };
        let (h0, a0, d0) = view(|p| p.0)?;
        let (h1, a1, d1) = view(|p| p.1)?;
        Ok(Self {
            histogram: [h0, h1],
            aux: [a0, a1],
            door: [d0, d1],
        })
    }
}

/// Histograms, door inputs and door frames of `idx`.
fn view_tensors(examples: &[LaserExample], idx: &[usize]) -> Result<(Tensor, Tensor, Tensor)> {
    let n = idx.len();
    let (mut h, mut a, mut d) = (Vec::new(), Vec::new(), Vec::new());
    for &i in idx {
        let e = &examples[i];
        h.extend_from_slice(&e.histogram);
        a.extend_from_slice(&e.aux);
        let (hinge, axis) = e.door_frame_in_baseline();
        d.extend_from_slice(&[hinge[0], hinge[1], axis[0], axis[1]]);
    }
    let dev = Device::Cpu;
    Ok((
        Tensor::from_vec(h, (n, HISTOGRAM_CHANNELS, HISTOGRAM_BINS), &dev)?,
        Tensor::from_vec(a, (n, AUX_INPUTS), &dev)?,
        Tensor::from_vec(d, (n, 4), &dev)?,
    ))
}

/// Outputs `[B, 4]` (two baseline-frame points) as door coordinates `[B, 2, 2]`
/// (keypoint, x/y), given each view's door frame `[B, 4]`.
fn in_door_frame(out: &Tensor, door: &Tensor) -> Result<Tensor> {
    let b = out.dim(0)?;
    let k = out.reshape((b, 2, 2))?;
    let hinge = door.narrow(1, 0, 2)?.reshape((b, 1, 2))?;
    let ux = door.narrow(1, 2, 1)?.reshape((b, 1, 1))?;
    let uy = door.narrow(1, 3, 1)?.reshape((b, 1, 1))?;
    let rel = k.broadcast_sub(&hinge)?;
    let (rx, ry) = (rel.narrow(2, 0, 1)?, rel.narrow(2, 1, 1)?);
    let along = (rx.broadcast_mul(&ux)? + ry.broadcast_mul(&uy)?)?;
    let across = (ry.broadcast_mul(&ux)? - rx.broadcast_mul(&uy)?)?;
    Tensor::cat(&[&along, &across], 2)
}

/// Eq. 1 averaged over the batch for outputs `[B, 4]`.
fn distance_loss(out: &Tensor) -> Result<Tensor> {
    let b = out.dim(0)?;
    let k = out.reshape((b, 2, 2))?;
    let d = (k.narrow(1, 0, 1)? - k.narrow(1, 1, 1)?)?
        .sqr()?
        .sum(D::Minus1)?
        .sqrt()?;
    (d.neg()? + f64::from(DISTANCE_MARGIN_M))?
        .relu()?
        .mean_all()
}

/// The consistency loss plus both views' distance losses.
fn pair_loss(net: &DoorCnn, batch: &PairBatch) -> Result<Tensor> {
    let out0 = net.forward(&batch.histogram[0], &batch.aux[0])?;
    let out1 = net.forward(&batch.histogram[1], &batch.aux[1])?;
    let k0 = in_door_frame(&out0, &batch.door[0])?;
    let k1 = in_door_frame(&out1, &batch.door[1])?;
    let consistency = (k0 - k1)?.sqr()?.mean_all()?;
    consistency + distance_loss(&out0)? + distance_loss(&out1)?
}

/// Pairs every index of `indices` with a random other view of its door (none when its
/// door has a single view there).
fn draw_pairs(
    indices: &[usize],
    groups: &[ViewGroup],
    rng: &mut ChaCha8Rng,
) -> Vec<(usize, usize)> {
    let mut by_door: BTreeMap<(u32, bool), Vec<usize>> = BTreeMap::new();
    for &i in indices {
        by_door
            .entry((groups[i].door, groups[i].inside))
            .or_default()
            .push(i);
    }
    indices
        .iter()
        .filter_map(|&i| {
            let views = by_door.get(&(groups[i].door, groups[i].inside))?;
            let at = views.iter().position(|&v| v == i)?;
            if views.len() < 2 {
                return None;
            }
            let j = rng.random_range(0..views.len() - 1);
            Some((i, views[if j >= at { j + 1 } else { j }]))
        })
        .collect()
}

/// Trains `net` (four outputs) on pairs from `split.train`, scoring the spread on
/// `split.validation` after every epoch.
pub fn train_unsupervised(
    net: &DoorCnn,
    examples: &[LaserExample],
    groups: &[ViewGroup],
    split: &Split,
    config: &TrainConfig,
    mut on_epoch: impl FnMut(&PairEpochRecord),
) -> Result<Vec<PairEpochRecord>> {
    let mut opt = adamw(net.vars(), config)?;
    let mut rng = ChaCha8Rng::seed_from_u64(config.seed ^ 0x0a1e_5000);
    let mut records = Vec::with_capacity(config.epochs);
    for epoch in 1..=config.epochs {
        let started = std::time::Instant::now();
        opt.set_learning_rate(cosine_lr(config, epoch));
        let mut pairs = draw_pairs(&split.train, groups, &mut rng);
        pairs.shuffle(&mut rng);
        let (mut loss_sum, mut batches) = (0.0, 0_u32);
        for chunk in pairs.chunks(config.batch_size.max(1)) {
            let loss = pair_loss(net, &PairBatch::of(examples, chunk)?)?;
            opt.backward_step(&loss)?;
            loss_sum += f64::from(loss.to_scalar::<f32>()?);
            batches += 1;
        }
        let spread = keypoint_spread(net, examples, groups, &split.validation)?;
        let record = PairEpochRecord {
            epoch,
            train_loss: loss_sum / f64::from(batches.max(1)),
            validation_spread_m: spread.mean_abs_m(),
            seconds: started.elapsed().as_secs_f64(),
        };
        on_epoch(&record);
        records.push(record);
    }
    Ok(records)
}

/// Table 4's figures for one set of views: per keypoint, the standard deviation of its
/// door-frame x (along the door) and y (across) over the views of each door, averaged
/// over the doors, metres.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct KeypointSpread {
    /// Keypoint 1: (along, across) standard deviation, metres.
    pub first_m: (f64, f64),
    /// Keypoint 2.
    pub second_m: (f64, f64),
    /// Doors with at least two views that were counted.
    pub doors: usize,
}

impl KeypointSpread {
    /// The mean of both keypoints' `|(σx, σy)|`, metres (§5.3.5's overall accuracy).
    pub fn mean_abs_m(&self) -> f64 {
        0.5 * (self.first_m.0.hypot(self.first_m.1) + self.second_m.0.hypot(self.second_m.1))
    }
}

/// The spread of `net`'s keypoints over the views of each door among `indices`.
pub fn keypoint_spread(
    net: &DoorCnn,
    examples: &[LaserExample],
    groups: &[ViewGroup],
    indices: &[usize],
) -> Result<KeypointSpread> {
    let mut by_door: BTreeMap<(u32, bool), Vec<[f32; 4]>> = BTreeMap::new();
    for chunk in indices.chunks(512) {
        let (h, a, d) = view_tensors(examples, chunk)?;
        let k = in_door_frame(&net.forward(&h, &a)?, &d)?.flatten_from(1)?;
        for (&i, row) in chunk.iter().zip(k.to_vec2::<f32>()?) {
            let key = (groups[i].door, groups[i].inside);
            by_door
                .entry(key)
                .or_default()
                .push([row[0], row[1], row[2], row[3]]);
        }
    }
    let mut sums = [0.0_f64; 4];
    let mut doors = 0;
    for views in by_door.values().filter(|v| v.len() >= 2) {
        for (c, sum) in sums.iter_mut().enumerate() {
            *sum += std_dev(views.iter().map(|v| f64::from(v[c])));
        }
        doors += 1;
    }
    let n = doors.max(1) as f64;
    Ok(KeypointSpread {
        first_m: (sums[0] / n, sums[1] / n),
        second_m: (sums[2] / n, sums[3] / n),
        doors,
    })
}

/// The sample standard deviation of `values` (at least two).
fn std_dev(values: impl Iterator<Item = f64> + Clone) -> f64 {
    let n = values.clone().count() as f64;
    let mean = values.clone().sum::<f64>() / n;
    (values.map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keypoints_go_into_door_coordinates_by_the_views_door_frame() {
        // Hinge at (−0.4, 0.1), door axis turned by 90°: a point 0.3 m from the hinge
        // along +y is 0.3 m along the door; one 0.2 m along −x is 0.2 m across it.
        let out = Tensor::new(&[[-0.4f32, 0.4, -0.6, 0.1]], &Device::Cpu).unwrap();
        let door = Tensor::new(&[[-0.4f32, 0.1, 0.0, 1.0]], &Device::Cpu).unwrap();
        let k = in_door_frame(&out, &door).unwrap().flatten_all().unwrap();
        let k = k.to_vec1::<f32>().unwrap();
        for (got, want) in k.iter().zip([0.3, 0.0, 0.0, 0.2]) {
            assert!((got - want).abs() < 1e-6, "{k:?}");
        }
    }

    #[test]
    fn the_distance_loss_is_zero_beyond_the_margin_and_linear_inside_it() {
        let far = Tensor::new(&[[0.0f32, 0.0, 0.9, 0.0]], &Device::Cpu).unwrap();
        let near = Tensor::new(&[[0.0f32, 0.0, 0.3, 0.4]], &Device::Cpu).unwrap();
        let l = |t: &Tensor| distance_loss(t).unwrap().to_scalar::<f32>().unwrap();
        assert_eq!(l(&far), 0.0);
        assert!((l(&near) - 0.3).abs() < 1e-6);
    }

    #[test]
    fn pairs_are_two_different_views_of_the_same_door_and_side() {
        let g = |door, inside| ViewGroup {
            door,
            inside,
            closed: false,
        };
        let groups = [
            g(0, false),
            g(0, false),
            g(0, true),
            g(1, false),
            g(1, false),
        ];
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let pairs = draw_pairs(&[0, 1, 2, 3, 4], &groups, &mut rng);
        assert!(pairs.iter().all(|&(a, b)| a != b
            && groups[a].door == groups[b].door
            && groups[a].inside == groups[b].inside));
        // Index 2 is the only inside view of door 0: it has no partner.
        assert!(pairs.iter().all(|&(a, _)| a != 2));
    }

    #[test]
    fn the_spread_is_the_mean_standard_deviation_over_doors() {
        let v = [1.0, 2.0, 3.0];
        assert!((std_dev(v.into_iter()) - 1.0).abs() < 1e-12);
        let s = KeypointSpread {
            first_m: (0.03, 0.04),
            second_m: (0.0, 0.01),
            doors: 2,
        };
        assert!((s.mean_abs_m() - 0.03).abs() < 1e-12);
    }
}

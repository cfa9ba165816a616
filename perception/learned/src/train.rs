//! Supervised training (§5.3.2–5.3.3): MSE to the labelled keypoints, AdamW, a 60/20/20
//! split drawn from the seed, mini-batches in a seeded order; the validation loss and the
//! mean keypoint distance after every epoch.

use crate::example::LaserExample;
use candle_core::{Device, Result, Tensor};
use candle_nn::{AdamW, Optimizer, ParamsAdamW};
use doorsim_perception::laser::histogram::{
    AUX_INPUTS, HISTOGRAM_BINS, HISTOGRAM_CHANNELS, KEYPOINT_OUTPUTS, POINT_SET_SIZE,
};
use rand::SeedableRng;
use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// A network trainable on [`LaserExample`]s.
pub trait KeypointNet {
    /// Outputs `[B, 6]` for a batch.
    fn forward_batch(&self, batch: &Batch) -> Result<Tensor>;
    /// The trainable variables.
    fn vars(&self) -> Vec<candle_core::Var>;
}

impl KeypointNet for crate::cnn::DoorCnn {
    fn forward_batch(&self, batch: &Batch) -> Result<Tensor> {
        self.forward(&batch.histogram, &batch.aux)
    }
    fn vars(&self) -> Vec<candle_core::Var> {
        crate::cnn::DoorCnn::vars(self)
    }
}

impl KeypointNet for crate::pointnet::DoorPointNet {
    fn forward_batch(&self, batch: &Batch) -> Result<Tensor> {
        self.forward(&batch.points, &batch.aux)
    }
    fn vars(&self) -> Vec<candle_core::Var> {
        crate::pointnet::DoorPointNet::vars(self)
    }
}

/// Training settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrainConfig {
    /// Passes over the training split (§5.3.3: 200 until convergence).
    pub epochs: usize,
    /// Examples per optimiser step.
    pub batch_size: usize,
    /// AdamW's initial step size; it decays on a cosine to a twentieth by the last epoch.
    pub learning_rate: f64,
    /// AdamW's decoupled weight decay.
    pub weight_decay: f64,
    /// Seeds the split and the batch order.
    pub seed: u64,
}

impl Default for TrainConfig {
    fn default() -> Self {
        Self {
            epochs: 30,
            batch_size: 64,
            learning_rate: 1e-3,
            weight_decay: 1e-4,
            seed: 0,
        }
    }
}

/// One epoch's figures.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EpochRecord {
    /// 1-based epoch.
    pub epoch: usize,
    /// Mean training MSE over the epoch's batches, m².
    pub train_loss: f64,
    /// Validation MSE, m².
    pub validation_loss: f64,
    /// Validation mean distance of hinge, lock and corner to the labels, metres.
    pub validation_error_m: f64,
    /// Wall time of the epoch, seconds (the only field not fixed by the seed).
    pub seconds: f64,
}

/// The 60/20/20 split of §5.2 and §5.3.3, drawn from the seed.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Split {
    /// Training indices.
    pub train: Vec<usize>,
    /// Validation indices.
    pub validation: Vec<usize>,
    /// Test indices.
    pub test: Vec<usize>,
}

impl Split {
    /// Shuffles `0..n` with `seed` and cuts it 60/20/20.
    pub fn new(n: usize, seed: u64) -> Self {
        let mut idx: Vec<usize> = (0..n).collect();
        idx.shuffle(&mut ChaCha8Rng::seed_from_u64(seed ^ 0x5917_0000));
        let (a, b) = (n * 6 / 10, n * 8 / 10);
        Self {
            train: idx[..a].to_vec(),
            validation: idx[a..b].to_vec(),
            test: idx[b..].to_vec(),
        }
    }
}

/// A mini-batch as tensors.
#[derive(Debug, Clone)]
pub struct Batch {
    /// `[B, 3, 150]`.
    pub histogram: Tensor,
    /// `[B, 2, 144]`.
    pub points: Tensor,
    /// `[B, 11]`.
    pub aux: Tensor,
    /// `[B, 6]`.
    pub target: Tensor,
}

impl Batch {
    /// The examples at `indices`.
    pub fn of(examples: &[LaserExample], indices: &[usize]) -> Result<Self> {
        let n = indices.len();
        let mut h = Vec::with_capacity(n * HISTOGRAM_CHANNELS * HISTOGRAM_BINS);
        let mut p = Vec::with_capacity(n * 2 * POINT_SET_SIZE);
        let mut a = Vec::with_capacity(n * AUX_INPUTS);
        let mut t = Vec::with_capacity(n * KEYPOINT_OUTPUTS);
        for &i in indices {
            let e = &examples[i];
            h.extend_from_slice(&e.histogram);
            p.extend_from_slice(&e.points);
            a.extend_from_slice(&e.aux);
            t.extend_from_slice(&e.target);
        }
        let d = Device::Cpu;
        Ok(Self {
            histogram: Tensor::from_vec(h, (n, HISTOGRAM_CHANNELS, HISTOGRAM_BINS), &d)?,
            points: Tensor::from_vec(p, (n, 2, POINT_SET_SIZE), &d)?,
            aux: Tensor::from_vec(a, (n, AUX_INPUTS), &d)?,
            target: Tensor::from_vec(t, (n, KEYPOINT_OUTPUTS), &d)?,
        })
    }
}

/// Mean distance of hinge, lock and corner between outputs and targets `[B, 6]`, summed
/// over the batch, metres.
fn distance_sum(out: &Tensor, target: &Tensor) -> Result<f64> {
    let d = (out - target)?.sqr()?;
    let n = d.dim(0)?;
    let per_point = d.reshape((n, 3, 2))?.sum(2)?.sqrt()?.mean(1)?;
    Ok(f64::from(per_point.sum_all()?.to_scalar::<f32>()?))
}

/// MSE (m²) and mean keypoint distance (m) of `net` on `indices`, in batches of `batch`.
pub fn evaluate(
    net: &impl KeypointNet,
    examples: &[LaserExample],
    indices: &[usize],
    batch: usize,
) -> Result<(f64, f64)> {
    let (mut sq, mut dist) = (0.0, 0.0);
    for chunk in indices.chunks(batch.max(1)) {
        let b = Batch::of(examples, chunk)?;
        let out = net.forward_batch(&b)?;
        let e = (&out - &b.target)?.sqr()?.sum_all()?.to_scalar::<f32>()?;
        sq += f64::from(e);
        dist += distance_sum(&out, &b.target)?;
    }
    let n = indices.len().max(1) as f64;
    Ok((sq / (n * KEYPOINT_OUTPUTS as f64), dist / n))
}

/// Trains `net` on `split.train`, validating on `split.validation` after every epoch;
/// `on_epoch` sees each epoch's record as it ends.
pub fn train(
    net: &impl KeypointNet,
    examples: &[LaserExample],
    split: &Split,
    config: &TrainConfig,
    on_epoch: impl FnMut(&EpochRecord),
) -> Result<Vec<EpochRecord>> {
    train_drawing(net, examples, split, config, |_| Ok(None), on_epoch)
}

/// [`train`], where `draw(epoch)` may hand an epoch (1-based) its own freshly drawn
/// training examples instead of `split.train` (`None`): a simulator's generator is free,
/// so every epoch can see new samples and the network cannot learn the training set by
/// heart. Validation stays on `split.validation`.
pub fn train_drawing<E: From<candle_core::Error>>(
    net: &impl KeypointNet,
    examples: &[LaserExample],
    split: &Split,
    config: &TrainConfig,
    mut draw: impl FnMut(usize) -> std::result::Result<Option<Vec<LaserExample>>, E>,
    mut on_epoch: impl FnMut(&EpochRecord),
) -> std::result::Result<Vec<EpochRecord>, E> {
    let mut opt = adamw(net.vars(), config)?;
    let mut split_order = split.train.clone();
    let mut rng = ChaCha8Rng::seed_from_u64(config.seed ^ 0xba7c_4000);
    let mut records = Vec::with_capacity(config.epochs);
    for epoch in 1..=config.epochs {
        let started = std::time::Instant::now();
        opt.set_learning_rate(cosine_lr(config, epoch));
        let fresh = draw(epoch)?;
        let mut fresh_order: Vec<usize>;
        let (set, order) = match &fresh {
            Some(v) => {
                fresh_order = (0..v.len()).collect();
                (v.as_slice(), &mut fresh_order)
            }
            None => (examples, &mut split_order),
        };
        order.shuffle(&mut rng);
        let train_loss = train_epoch(net, &mut opt, set, order, config.batch_size)?;
        let (validation_loss, validation_error_m) =
            evaluate(net, examples, &split.validation, 512)?;
        let record = EpochRecord {
            epoch,
            train_loss,
            validation_loss,
            validation_error_m,
            seconds: started.elapsed().as_secs_f64(),
        };
        on_epoch(&record);
        records.push(record);
    }
    Ok(records)
}

/// One pass over `examples` in `order`, in batches of `batch_size`: the mean batch MSE, m².
fn train_epoch(
    net: &impl KeypointNet,
    opt: &mut AdamW,
    examples: &[LaserExample],
    order: &[usize],
    batch_size: usize,
) -> Result<f64> {
    let mut loss_sum = 0.0;
    let mut batches = 0;
    for chunk in order.chunks(batch_size.max(1)) {
        let b = Batch::of(examples, chunk)?;
        let loss = net.forward_batch(&b)?.sub(&b.target)?.sqr()?.mean_all()?;
        opt.backward_step(&loss)?;
        loss_sum += f64::from(loss.to_scalar::<f32>()?);
        batches += 1;
    }
    Ok(loss_sum / f64::from(batches.max(1)))
}

/// AdamW over `vars` with `config`'s initial step size and weight decay.
pub(crate) fn adamw(vars: Vec<candle_core::Var>, config: &TrainConfig) -> Result<AdamW> {
    AdamW::new(
        vars,
        ParamsAdamW {
            lr: config.learning_rate,
            weight_decay: config.weight_decay,
            ..ParamsAdamW::default()
        },
    )
}

/// The step size of `epoch` (1-based): a cosine from the initial value to a twentieth.
pub(crate) fn cosine_lr(config: &TrainConfig, epoch: usize) -> f64 {
    let t = (epoch - 1) as f64 / (config.epochs.max(2) - 1) as f64;
    let floor = config.learning_rate / 20.0;
    floor + 0.5 * (config.learning_rate - floor) * (1.0 + (std::f64::consts::PI * t).cos())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_split_is_sixty_twenty_twenty_and_covers_every_index_once() {
        let s = Split::new(1000, 7);
        assert_eq!(
            (s.train.len(), s.validation.len(), s.test.len()),
            (600, 200, 200)
        );
        let mut all: Vec<usize> = [s.train, s.validation, s.test].concat();
        all.sort_unstable();
        assert_eq!(all, (0..1000).collect::<Vec<_>>());
        assert_ne!(Split::new(1000, 7).train, Split::new(1000, 8).train);
    }

    #[test]
    fn the_step_size_falls_from_the_initial_value_to_a_twentieth() {
        let c = TrainConfig {
            epochs: 11,
            ..TrainConfig::default()
        };
        assert!((cosine_lr(&c, 1) - 1e-3).abs() < 1e-12);
        assert!((cosine_lr(&c, 11) - 5e-5).abs() < 1e-12);
        assert!(cosine_lr(&c, 6) < cosine_lr(&c, 5));
    }
}

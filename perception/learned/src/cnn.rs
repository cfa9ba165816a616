//! Seed 000 §5.3.2's 1D-CNN (Fig. 9): six dilated convolutions over the histogram's
//! bins, the first from its three channels to 25 features, each later one added to its
//! input (ResNet-like) after a ReLU; flattened, the door-database inputs concatenated,
//! three fully connected ReLU layers of 100 and a linear layer of six outputs (x and y of
//! hinge, lock and corner in the baseline frame).

use crate::params::{Params, linear, uniform_init};
use candle_core::{DType, Device, Result, Tensor, Var};
use doorsim_perception::laser::histogram::{
    AUX_INPUTS, HISTOGRAM_BINS, HISTOGRAM_CHANNELS, KEYPOINT_OUTPUTS,
};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// The architecture's sizes (§5.3.2's values by default).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CnnConfig {
    /// Convolution layers (§5.3.2: 6); layer `i` has dilation `2^i`.
    pub conv_layers: usize,
    /// Features of the intermediate layers (§5.3.2: 25).
    pub features: usize,
    /// Kernel width, bins.
    pub kernel: usize,
    /// Fully connected hidden layers (§5.3.2: 3).
    pub hidden_layers: usize,
    /// Neurons per hidden layer (§5.3.2: 100).
    pub hidden: usize,
    /// Linear outputs: 6 for the supervised hinge, lock and corner (§5.3.2), 4 for the
    /// unsupervised variant's two keypoints (§5.3.4).
    #[serde(default = "supervised_outputs")]
    pub outputs: usize,
}

fn supervised_outputs() -> usize {
    KEYPOINT_OUTPUTS
}

impl Default for CnnConfig {
    fn default() -> Self {
        Self {
            conv_layers: 6,
            features: 25,
            kernel: 3,
            hidden_layers: 3,
            hidden: 100,
            outputs: KEYPOINT_OUTPUTS,
        }
    }
}

/// The network's weights.
#[derive(Debug, Clone)]
pub struct DoorCnn {
    config: CnnConfig,
    params: Params,
}

impl DoorCnn {
    /// Freshly initialised weights (PyTorch's default uniform ±1/√fan-in), drawn from `rng`.
    pub fn new(config: CnnConfig, rng: &mut ChaCha8Rng) -> Result<Self> {
        let mut params = Params::default();
        let mut c_in = HISTOGRAM_CHANNELS;
        for i in 0..config.conv_layers {
            let fan_in = c_in * config.kernel;
            params.insert(
                format!("conv{i}.weight"),
                uniform_init(&[config.features, c_in, config.kernel], fan_in, rng)?,
            );
            params.insert(
                format!("conv{i}.bias"),
                uniform_init(&[config.features], fan_in, rng)?,
            );
            c_in = config.features;
        }
        let mut n_in = config.features * HISTOGRAM_BINS + AUX_INPUTS;
        for i in 0..config.hidden_layers {
            params.insert_linear(&format!("fc{i}"), n_in, config.hidden, rng)?;
            n_in = config.hidden;
        }
        params.insert_linear("out", n_in, config.outputs, rng)?;
        Ok(Self { config, params })
    }

    /// Weights loaded from `params`, checked against `config`'s shapes.
    pub fn from_params(config: CnnConfig, params: Params) -> Result<Self> {
        let mut rng = rand::SeedableRng::seed_from_u64(0);
        let reference = Self::new(config, &mut rng)?;
        params.check_shapes(&reference.params)?;
        Ok(Self { config, params })
    }

    /// Its sizes.
    pub fn config(&self) -> CnnConfig {
        self.config
    }

    /// Its weights.
    pub fn params(&self) -> &Params {
        &self.params
    }

    /// The trainable variables.
    pub fn vars(&self) -> Vec<Var> {
        self.params.vars()
    }

    /// Outputs `[B, outputs]` for histograms `[B, 3, 150]` and door inputs `[B, 11]`.
    ///
    /// The convolutions run on the batch laid end to end bins-major, each sample between
    /// zero pads as wide as the widest tap reach ([`PaddedRows`]), so every tap is a
    /// contiguous slice and a layer is K matrix products; the flattened features are
    /// bins-major.
    pub fn forward(&self, histogram: &Tensor, aux: &Tensor) -> Result<Tensor> {
        let reach = (self.config.kernel / 2) << self.config.conv_layers.saturating_sub(1);
        let rows = PaddedRows::new(histogram, reach)?;
        let mut x = rows.x.clone();
        for i in 0..self.config.conv_layers {
            let w = self.params.get(&format!("conv{i}.weight"))?;
            let b = self.params.get(&format!("conv{i}.bias"))?;
            let y = rows.conv(&x, &w, &b, 1 << i)?;
            x = if i == 0 { y } else { (x + y)? };
        }
        let x = rows.unpad(&x)?;
        let mut h = Tensor::cat(&[&x.flatten_from(1)?, aux], 1)?;
        for i in 0..self.config.hidden_layers {
            h = linear(&self.params, &format!("fc{i}"), &h)?.relu()?;
        }
        linear(&self.params, "out", &h)
    }

    /// One sample's first six outputs (the supervised keypoints; an unsupervised
    /// network's four fill the first four).
    pub fn predict(&self, histogram: &[f32], aux: &[f32]) -> Result<[f32; KEYPOINT_OUTPUTS]> {
        let mut o = [0.0; KEYPOINT_OUTPUTS];
        for (dst, src) in o.iter_mut().zip(self.predict_all(histogram, aux)?) {
            *dst = src;
        }
        Ok(o)
    }

    /// One sample's outputs, all `config.outputs` of them.
    pub fn predict_all(&self, histogram: &[f32], aux: &[f32]) -> Result<Vec<f32>> {
        let device = Device::Cpu;
        let h = Tensor::from_slice(histogram, (1, HISTOGRAM_CHANNELS, HISTOGRAM_BINS), &device)?;
        let a = Tensor::from_slice(aux, (1, AUX_INPUTS), &device)?;
        self.forward(&h, &a)?
            .to_dtype(DType::F32)?
            .flatten_all()?
            .to_vec1::<f32>()
    }
}

/// A batch of sequences `[B, C, L]` laid end to end bins-major as rows `[B·(L + 2P), C]`,
/// each sample between `P` zero rows, so a "same"-padded dilated convolution with a reach
/// up to `P` is a sum of matrix products of contiguous row slices (candle's CPU `conv1d`
/// and concatenated taps are several times slower here, mostly in backward).
pub struct PaddedRows {
    /// The rows, `[B·(L + 2P), C]`.
    pub x: Tensor,
    /// 1 on the samples' rows, 0 on the pads, `[B·(L + 2P), 1]`.
    mask: Tensor,
    batch: usize,
    len: usize,
    pad: usize,
}

impl PaddedRows {
    /// `x` `[B, C, L]` with `pad` zero rows around each sample.
    pub fn new(x: &Tensor, pad: usize) -> Result<Self> {
        let (batch, c, len) = x.dims3()?;
        let seg = len + 2 * pad;
        let rows = x
            .transpose(1, 2)?
            .pad_with_zeros(1, pad, pad)?
            .reshape((batch * seg, c))?;
        let one: Vec<f32> = (0..seg)
            .map(|r| f32::from(u8::from((pad..pad + len).contains(&r))))
            .collect();
        let mask = Tensor::from_vec(one, (1, seg), x.device())?
            .repeat((batch, 1))?
            .reshape((batch * seg, 1))?;
        Ok(Self {
            x: rows,
            mask,
            batch,
            len,
            pad,
        })
    }

    /// The convolution of rows `x` `[N, C_in]` with `w` `[C_out, C_in, K]` (cross-correlation,
    /// as `Tensor::conv1d`), bias `[C_out]`, dilation `d` (reach `d·(K/2)` ≤ `P`), ReLU;
    /// the pads stay zero.
    pub fn conv(&self, x: &Tensor, w: &Tensor, bias: &Tensor, d: usize) -> Result<Tensor> {
        let n = x.dim(0)?;
        let k = w.dim(2)?;
        let reach = d * (k / 2);
        let inner = n - 2 * reach;
        let mut acc: Option<Tensor> = None;
        for j in 0..k {
            let tap = x
                .narrow(0, j * d, inner)?
                .matmul(&w.narrow(2, j, 1)?.squeeze(2)?.t()?)?;
            acc = Some(match acc {
                None => tap,
                Some(a) => (a + tap)?,
            });
        }
        let y = acc
            .ok_or_else(|| candle_core::Error::Msg("a convolution without taps".into()))?
            .broadcast_add(bias)?
            .relu()?
            .pad_with_zeros(0, reach, reach)?;
        y.broadcast_mul(&self.mask)
    }

    /// Rows back to `[B, L, C]` without the pads.
    pub fn unpad(&self, x: &Tensor) -> Result<Tensor> {
        let c = x.dim(1)?;
        x.reshape((self.batch, self.len + 2 * self.pad, c))?
            .narrow(1, self.pad, self.len)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn the_network_maps_a_batch_to_six_outputs_each() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let net = DoorCnn::new(CnnConfig::default(), &mut rng).unwrap();
        let h = Tensor::zeros((4, 3, 150), DType::F32, &Device::Cpu).unwrap();
        let a = Tensor::zeros((4, 11), DType::F32, &Device::Cpu).unwrap();
        assert_eq!(net.forward(&h, &a).unwrap().dims(), &[4, 6]);
        // §5.3.2's sizes: 6 convolutions, 3 hidden layers and the output, each with a bias.
        assert_eq!(net.params().len(), 2 * (6 + 3 + 1));
    }

    /// The padded-rows convolution against candle's own, with ReLU, for each dilation.
    #[test]
    fn the_padded_rows_convolution_equals_conv1d() {
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        let x = crate::params::uniform_init(&[2, 4, 17], 1, &mut rng).unwrap();
        let w = crate::params::uniform_init(&[5, 4, 3], 1, &mut rng).unwrap();
        let b = crate::params::uniform_init(&[5], 1, &mut rng).unwrap();
        let rows = PaddedRows::new(&x, 4).unwrap();
        for dilation in [1, 2, 4] {
            let want = x
                .conv1d(&w, dilation, 1, dilation, 1)
                .unwrap()
                .broadcast_add(&b.reshape((1, 5, 1)).unwrap())
                .unwrap()
                .relu()
                .unwrap();
            let got = rows
                .unpad(&rows.conv(&rows.x, &w, &b, dilation).unwrap())
                .unwrap();
            let diff = (got.transpose(1, 2).unwrap() - want)
                .unwrap()
                .abs()
                .unwrap();
            let max = diff
                .flatten_all()
                .unwrap()
                .max(0)
                .unwrap()
                .to_scalar::<f32>()
                .unwrap();
            assert!(max < 1e-5, "dilation {dilation}: {max}");
        }
    }

    #[test]
    fn the_same_seed_gives_the_same_weights() {
        let make = |seed| {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let net = DoorCnn::new(CnnConfig::default(), &mut rng).unwrap();
            net.predict(&[0.1; 450], &[0.2; 11]).unwrap()
        };
        assert_eq!(make(3), make(3));
        assert_ne!(make(3), make(4));
    }
}

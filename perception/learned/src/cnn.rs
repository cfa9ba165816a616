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
    pub fn forward(&self, histogram: &Tensor, aux: &Tensor) -> Result<Tensor> {
        let mut x = histogram.clone();
        for i in 0..self.config.conv_layers {
            let w = self.params.get(&format!("conv{i}.weight"))?;
            let b = self.params.get(&format!("conv{i}.bias"))?;
            let dilation = 1 << i;
            let padding = dilation * (self.config.kernel / 2);
            let y = x
                .conv1d(&w, padding, 1, dilation, 1)?
                .broadcast_add(&b.reshape((1, self.config.features, 1))?)?
                .relu()?;
            x = if i == 0 { y } else { (x + y)? };
        }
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
        self.forward(&h, &a)?.to_dtype(DType::F32)?.flatten_all()?.to_vec1::<f32>()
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

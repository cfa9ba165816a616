//! Seed 000 §5.2's DoorPointNet (Fig. 7): the crop's points in the baseline frame, a
//! transformation network that predicts a 2×2 rotation (an angle, so the matrix is a
//! rotation by construction), three shared per-point layers (PointNet's 1D convolutions
//! of width one), max pooling over the points, the door-database inputs concatenated,
//! and fully connected layers regressing hinge, lock and corner (six outputs, as the
//! 1D-CNN's).
//!
//! The per-point layers run as one matrix product over all points of the batch
//! (`[B·N, C]`), which is the same arithmetic as a width-one convolution.

use crate::params::{Params, linear};
use candle_core::{D, Device, Result, Tensor, Var};
use doorsim_perception::laser::histogram::{AUX_INPUTS, KEYPOINT_OUTPUTS, POINT_SET_SIZE};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// The architecture's sizes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PointNetConfig {
    /// Widths of the T-Net's two per-point layers.
    pub tnet: [usize; 2],
    /// Widths of the encoder's three per-point layers; the last is the pooled feature
    /// (§5.2: 1024).
    pub encoder: [usize; 3],
    /// Widths of the regression head's hidden layers.
    pub head: [usize; 2],
}

impl PointNetConfig {
    /// §5.2's encoder (64, 128, 1024) with PointNet's usual head (512, 256).
    pub const PAPER: Self = Self {
        tnet: [64, 128],
        encoder: [64, 128, 1024],
        head: [512, 256],
    };
}

impl Default for PointNetConfig {
    /// Narrowed for a 2-core CPU: 256 pooled features instead of 1024 (≈ 6 M multiply-adds
    /// per scan forward instead of ≈ 20 M) and a T-Net of (32, 64).
    fn default() -> Self {
        Self {
            tnet: [32, 64],
            encoder: [64, 128, 256],
            head: [256, 128],
        }
    }
}

/// The network's weights.
#[derive(Debug, Clone)]
pub struct DoorPointNet {
    config: PointNetConfig,
    params: Params,
}

impl DoorPointNet {
    /// Freshly initialised weights drawn from `rng`; the T-Net's angle output starts at
    /// zero, so training starts from the identity.
    pub fn new(config: PointNetConfig, rng: &mut ChaCha8Rng) -> Result<Self> {
        let mut params = Params::default();
        let mut n_in = 2;
        for (i, &w) in config.tnet.iter().enumerate() {
            params.insert_linear(&format!("tnet.point{i}"), n_in, w, rng)?;
            n_in = w;
        }
        params.insert_linear("tnet.fc", n_in, n_in / 2, rng)?;
        params.insert(
            "tnet.angle.weight".into(),
            Tensor::zeros((1, n_in / 2), candle_core::DType::F32, &Device::Cpu)?,
        );
        params.insert(
            "tnet.angle.bias".into(),
            Tensor::zeros(1, candle_core::DType::F32, &Device::Cpu)?,
        );
        let mut n_in = 2;
        for (i, &w) in config.encoder.iter().enumerate() {
            params.insert_linear(&format!("point{i}"), n_in, w, rng)?;
            n_in = w;
        }
        n_in += AUX_INPUTS;
        for (i, &w) in config.head.iter().enumerate() {
            params.insert_linear(&format!("fc{i}"), n_in, w, rng)?;
            n_in = w;
        }
        params.insert_linear("out", n_in, KEYPOINT_OUTPUTS, rng)?;
        Ok(Self { config, params })
    }

    /// Weights loaded from `params`, checked against `config`'s shapes.
    pub fn from_params(config: PointNetConfig, params: Params) -> Result<Self> {
        let mut rng = rand::SeedableRng::seed_from_u64(0);
        params.check_shapes(&Self::new(config, &mut rng)?.params)?;
        Ok(Self { config, params })
    }

    /// Its sizes.
    pub fn config(&self) -> PointNetConfig {
        self.config
    }

    /// Its weights.
    pub fn params(&self) -> &Params {
        &self.params
    }

    /// Outputs `[B, 6]` for point sets `[B, 2, N]` (x then y, baseline frame, metres)
    /// and door inputs `[B, 11]`.
    pub fn forward(&self, points: &Tensor, aux: &Tensor) -> Result<Tensor> {
        let (b, _, n) = points.dims3()?;
        let p = points.transpose(1, 2)?.contiguous()?; // [B, N, 2]
        let p = p.matmul(&self.rotation(&p, b, n)?)?;
        let f = self.per_point(&p, "point", self.config.encoder.len(), b, n)?;
        let mut h = Tensor::cat(&[&f.max(1)?, aux], 1)?;
        for i in 0..self.config.head.len() {
            h = linear(&self.params, &format!("fc{i}"), &h)?.relu()?;
        }
        linear(&self.params, "out", &h)
    }

    /// The T-Net's rotation as the matrix that right-multiplies row points, `[B, 2, 2]`.
    fn rotation(&self, p: &Tensor, b: usize, n: usize) -> Result<Tensor> {
        let f = self.per_point(p, "tnet.point", self.config.tnet.len(), b, n)?;
        let h = linear(&self.params, "tnet.fc", &f.max(1)?)?.relu()?;
        let angle = linear(&self.params, "tnet.angle", &h)?; // [B, 1]
        let (c, s) = (angle.cos()?, angle.sin()?);
        // Row points times Rᵀ = [[c, s], [−s, c]] rotate by +angle.
        Tensor::cat(&[&c, &s, &s.neg()?, &c], 1)?.reshape((b, 2, 2))
    }

    /// `layers` shared per-point layers `{prefix}{i}` with ReLU over `[B, N, C]`, giving
    /// `[B, N, C_out]`.
    fn per_point(
        &self,
        p: &Tensor,
        prefix: &str,
        layers: usize,
        b: usize,
        n: usize,
    ) -> Result<Tensor> {
        let mut x = p.reshape((b * n, p.dim(D::Minus1)?))?;
        for i in 0..layers {
            x = linear(&self.params, &format!("{prefix}{i}"), &x)?.relu()?;
        }
        let c = x.dim(1)?;
        x.reshape((b, n, c))
    }

    /// The trainable variables.
    pub fn vars(&self) -> Vec<Var> {
        self.params.vars()
    }

    /// One scan's outputs.
    pub fn predict(&self, points: &[f32], aux: &[f32]) -> Result<[f32; KEYPOINT_OUTPUTS]> {
        let device = Device::Cpu;
        let p = Tensor::from_slice(points, (1, 2, POINT_SET_SIZE), &device)?;
        let a = Tensor::from_slice(aux, (1, AUX_INPUTS), &device)?;
        let v = self.forward(&p, &a)?.flatten_all()?.to_vec1::<f32>()?;
        let mut o = [0.0; KEYPOINT_OUTPUTS];
        for (dst, src) in o.iter_mut().zip(v) {
            *dst = src;
        }
        Ok(o)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use candle_core::DType;
    use rand::SeedableRng;

    fn net(seed: u64) -> DoorPointNet {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        DoorPointNet::new(PointNetConfig::default(), &mut rng).unwrap()
    }

    #[test]
    fn the_network_maps_a_batch_of_point_sets_to_six_outputs_each() {
        let p = Tensor::zeros((4, 2, POINT_SET_SIZE), DType::F32, &Device::Cpu).unwrap();
        let a = Tensor::zeros((4, AUX_INPUTS), DType::F32, &Device::Cpu).unwrap();
        assert_eq!(net(1).forward(&p, &a).unwrap().dims(), &[4, 6]);
    }

    /// PointNet's defining property: max pooling makes the output blind to point order.
    #[test]
    fn the_output_does_not_depend_on_the_order_of_the_points() {
        let n = POINT_SET_SIZE;
        let xs: Vec<f32> = (0..n).map(|i| (i as f32 * 0.37).sin() * 0.7).collect();
        let ys: Vec<f32> = (0..n).map(|i| (i as f32 * 0.11).cos() * 0.3).collect();
        let reversed: Vec<f32> = xs.iter().rev().chain(ys.iter().rev()).copied().collect();
        let forward: Vec<f32> = xs.iter().chain(ys.iter()).copied().collect();
        let aux = [0.3; AUX_INPUTS];
        let m = net(2);
        let (a, b) = (
            m.predict(&forward, &aux).unwrap(),
            m.predict(&reversed, &aux).unwrap(),
        );
        for (x, y) in a.iter().zip(b) {
            assert!((x - y).abs() < 1e-5, "{a:?} vs {b:?}");
        }
    }

    #[test]
    fn the_paper_sizes_pool_1024_features() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let m = DoorPointNet::new(PointNetConfig::PAPER, &mut rng).unwrap();
        assert_eq!(
            m.params().get("point2.weight").unwrap().dims(),
            &[1024, 128]
        );
        assert_ne!(
            net(3).predict(&[0.1; 288], &[0.2; 11]).unwrap(),
            net(4).predict(&[0.1; 288], &[0.2; 11]).unwrap()
        );
    }
}

//! The trained networks for one scan at a time, as plain matrices (nalgebra, whose
//! dynamic products above 5 × 5 run on `matrixmultiply`'s vectorised kernels): the same
//! arithmetic as the candle graphs of [`crate::cnn`] and [`crate::pointnet`], without a
//! graph's per-operation cost, which dominates at batch one (seed 000 §6 runs the
//! detector on every scan). Weights are copied once; the candle forms stay the reference
//! (tests compare both) and the training path.

use crate::cnn::{CnnConfig, DoorCnn};
use crate::example::NetInputs;
use crate::params::Params;
use crate::pointnet::DoorPointNet;
use candle_core::Result;
use doorsim_perception::laser::histogram::{
    HISTOGRAM_BINS, HISTOGRAM_CHANNELS, KEYPOINT_OUTPUTS, POINT_SET_SIZE,
};
use nalgebra::{DMatrix, DVector};

/// A network's one-scan form.
pub trait ScanRunner: std::fmt::Debug + Send + Sync + 'static {
    /// The first six outputs for one scan's inputs (hinge, lock and corner offsets in the
    /// baseline frame, metres, for the supervised networks; an unsupervised network's
    /// four keypoint coordinates fill the first four).
    fn run(&self, inputs: &NetInputs) -> [f32; KEYPOINT_OUTPUTS];
}

/// A fully connected layer: `y = W x + b`.
#[derive(Debug, Clone)]
struct Dense {
    /// `[n_out, n_in]`.
    weight: DMatrix<f32>,
    /// `[n_out]`.
    bias: DVector<f32>,
}

impl Dense {
    /// `{prefix}.weight` and `{prefix}.bias` of `params`.
    fn of(params: &Params, prefix: &str) -> Result<Self> {
        let w = params.get(&format!("{prefix}.weight"))?;
        let (n_out, n_in) = w.dims2()?;
        let values = w.flatten_all()?.to_vec1::<f32>()?;
        Ok(Self {
            weight: DMatrix::from_row_slice(n_out, n_in, &values),
            bias: DVector::from_vec(
                params
                    .get(&format!("{prefix}.bias"))?
                    .flatten_all()?
                    .to_vec1()?,
            ),
        })
    }

    /// `W x + b`, then ReLU where `relu`.
    fn apply(&self, x: &DVector<f32>, relu: bool) -> DVector<f32> {
        let mut y = self.bias.clone();
        y.gemv(1.0, &self.weight, x, 1.0);
        if relu {
            y.apply(|v| *v = v.max(0.0));
        }
        y
    }
}

/// A shared per-point layer (PointNet's width-one convolution): `y = x Wᵀ + b` per row.
#[derive(Debug, Clone)]
struct PointLayer {
    /// `[n_in, n_out]`.
    weight_t: DMatrix<f32>,
    /// `[n_out]`.
    bias: DVector<f32>,
}

impl PointLayer {
    /// `{prefix}.weight` and `{prefix}.bias` of `params`.
    fn of(params: &Params, prefix: &str) -> Result<Self> {
        let d = Dense::of(params, prefix)?;
        Ok(Self {
            weight_t: d.weight.transpose(),
            bias: d.bias,
        })
    }

    /// The layer on every row of `x` `[N, n_in]`, with ReLU: `[N, n_out]`.
    fn rows_relu(&self, x: &DMatrix<f32>) -> DMatrix<f32> {
        let mut y = DMatrix::from_fn(x.nrows(), self.bias.len(), |_, o| self.bias[o]);
        y.gemm(1.0, x, &self.weight_t, 1.0);
        y.apply(|v| *v = v.max(0.0));
        y
    }
}

/// Column-wise maximum of `x` `[N, C]`: PointNet's max pooling, `[C]`.
fn max_pool(x: &DMatrix<f32>) -> DVector<f32> {
    DVector::from_iterator(x.ncols(), x.column_iter().map(|c| c.max()))
}

/// The 1D-CNN of §5.3.2 for one histogram.
#[derive(Debug, Clone)]
pub struct CnnRunner {
    config: CnnConfig,
    /// Per layer, per tap `j`: `W_j[c_in, c_out] = weight[c_out, c_in, j]`.
    taps: Vec<Vec<DMatrix<f32>>>,
    /// Per layer: the bias, `[c_out]`.
    conv_bias: Vec<DVector<f32>>,
    /// The first fully connected layer with its inputs reordered channel-major (the
    /// candle form flattens bins-major), so the features feed it straight from columns.
    hidden: Vec<Dense>,
    out: Dense,
}

impl CnnRunner {
    /// `net`'s weights as matrices.
    pub fn new(net: &DoorCnn) -> Result<Self> {
        let config = net.config();
        let params = net.params();
        let mut taps = Vec::new();
        let mut conv_bias = Vec::new();
        for i in 0..config.conv_layers {
            let w = params.get(&format!("conv{i}.weight"))?;
            let (c_out, c_in, k) = w.dims3()?;
            let v = w.flatten_all()?.to_vec1::<f32>()?;
            taps.push(
                (0..k)
                    .map(|j| DMatrix::from_fn(c_in, c_out, |c, o| v[(o * c_in + c) * k + j]))
                    .collect(),
            );
            let b = params.get(&format!("conv{i}.bias"))?;
            conv_bias.push(DVector::from_vec(b.to_vec1()?));
        }
        let mut hidden: Vec<Dense> = (0..config.hidden_layers)
            .map(|i| Dense::of(params, &format!("fc{i}")))
            .collect::<Result<_>>()?;
        if let Some(first) = hidden.first_mut() {
            first.weight = channel_major_inputs(&first.weight, config.features);
        }
        Ok(Self {
            config,
            taps,
            conv_bias,
            hidden,
            out: Dense::of(params, "out")?,
        })
    }

    /// All `config.outputs` outputs for a channel-major histogram `[3 × 150]` and the
    /// door inputs `[11]`.
    pub fn run_all(&self, histogram: &[f32], aux: &[f32]) -> Vec<f32> {
        let bins = HISTOGRAM_BINS;
        let reach = (self.config.kernel / 2) << self.config.conv_layers.saturating_sub(1);
        // Bins × channels, each column between `reach` zero rows.
        let mut x = DMatrix::<f32>::zeros(bins + 2 * reach, HISTOGRAM_CHANNELS);
        for c in 0..HISTOGRAM_CHANNELS {
            let src = histogram.get(c * bins..(c + 1) * bins).unwrap_or(&[]);
            x.view_mut((reach, c), (src.len(), 1)).copy_from_slice(src);
        }
        for (i, (taps, bias)) in self.taps.iter().zip(&self.conv_bias).enumerate() {
            let y = self.conv(&x, taps, bias, 1 << i, reach);
            if i == 0 {
                x = DMatrix::zeros(bins + 2 * reach, y.ncols());
            }
            let mut inner = x.rows_mut(reach, bins);
            inner += &y;
        }
        let features = self.config.features;
        let mut h = DVector::<f32>::zeros(features * bins + aux.len());
        for c in 0..features {
            h.rows_mut(c * bins, bins)
                .copy_from(&x.view((reach, c), (bins, 1)));
        }
        h.rows_mut(features * bins, aux.len()).copy_from_slice(aux);
        for layer in &self.hidden {
            h = layer.apply(&h, true);
        }
        self.out.apply(&h, false).as_slice().to_vec()
    }

    /// One "same"-padded dilated convolution with ReLU of the padded `x`
    /// `[L + 2·reach, C_in]`: `[L, C_out]`.
    fn conv(
        &self,
        x: &DMatrix<f32>,
        taps: &[DMatrix<f32>],
        bias: &DVector<f32>,
        dilation: usize,
        reach: usize,
    ) -> DMatrix<f32> {
        let bins = HISTOGRAM_BINS;
        let half = taps.len() / 2;
        let mut y = DMatrix::from_fn(bins, bias.len(), |_, o| bias[o]);
        for (j, w) in taps.iter().enumerate() {
            let start = reach + j * dilation - half * dilation;
            y.gemm(1.0, &x.rows(start, bins), w, 1.0);
        }
        y.apply(|v| *v = v.max(0.0));
        y
    }
}

/// `weight` `[n_out, L·C + A]` with inputs in bins-major order (`l·C + c`) reordered to
/// channel-major (`c·L + l`); the trailing `A` inputs stay.
fn channel_major_inputs(weight: &DMatrix<f32>, channels: usize) -> DMatrix<f32> {
    let bins = HISTOGRAM_BINS;
    let grid = channels * bins;
    DMatrix::from_fn(weight.nrows(), weight.ncols(), |o, k| {
        let source = if k < grid {
            let (c, l) = (k / bins, k % bins);
            l * channels + c
        } else {
            k
        };
        weight[(o, source)]
    })
}

impl ScanRunner for CnnRunner {
    fn run(&self, inputs: &NetInputs) -> [f32; KEYPOINT_OUTPUTS] {
        first_six(&self.run_all(&inputs.histogram.values, &inputs.aux.to_vec()))
    }
}

/// DoorPointNet of §5.2 for one point set.
#[derive(Debug, Clone)]
pub struct PointNetRunner {
    tnet: Vec<PointLayer>,
    tnet_fc: Dense,
    tnet_angle: Dense,
    encoder: Vec<PointLayer>,
    head: Vec<Dense>,
    out: Dense,
}

impl PointNetRunner {
    /// `net`'s weights as matrices.
    pub fn new(net: &DoorPointNet) -> Result<Self> {
        let c = net.config();
        let p = net.params();
        let points = |prefix: &str, n: usize| -> Result<Vec<PointLayer>> {
            (0..n)
                .map(|i| PointLayer::of(p, &format!("{prefix}{i}")))
                .collect()
        };
        Ok(Self {
            tnet: points("tnet.point", c.tnet.len())?,
            tnet_fc: Dense::of(p, "tnet.fc")?,
            tnet_angle: Dense::of(p, "tnet.angle")?,
            encoder: points("point", c.encoder.len())?,
            head: (0..c.head.len())
                .map(|i| Dense::of(p, &format!("fc{i}")))
                .collect::<Result<_>>()?,
            out: Dense::of(p, "out")?,
        })
    }

    /// The six outputs for a channel-major point set `[2 × 144]` (x then y, baseline
    /// frame, metres) and the door inputs `[11]`.
    pub fn run_all(&self, points: &[f32], aux: &[f32]) -> Vec<f32> {
        let n = POINT_SET_SIZE;
        let p = DMatrix::from_fn(n, 2, |i, c| points.get(c * n + i).copied().unwrap_or(0.0));
        let angle = {
            let f = self.tnet.iter().fold(p.clone(), |x, l| l.rows_relu(&x));
            let h = self.tnet_fc.apply(&max_pool(&f), true);
            self.tnet_angle.apply(&h, false)[0]
        };
        let (c, s) = (angle.cos(), angle.sin());
        // Row points times [[c, s], [−s, c]]: each point turned by +angle.
        let turned = DMatrix::from_fn(n, 2, |i, k| {
            let (x, y) = (p[(i, 0)], p[(i, 1)]);
            if k == 0 { x * c - y * s } else { x * s + y * c }
        });
        let f = self.encoder.iter().fold(turned, |x, l| l.rows_relu(&x));
        let pooled = max_pool(&f);
        let mut h = DVector::<f32>::zeros(pooled.len() + aux.len());
        h.rows_mut(0, pooled.len()).copy_from(&pooled);
        h.rows_mut(pooled.len(), aux.len()).copy_from_slice(aux);
        for layer in &self.head {
            h = layer.apply(&h, true);
        }
        self.out.apply(&h, false).as_slice().to_vec()
    }
}

impl ScanRunner for PointNetRunner {
    fn run(&self, inputs: &NetInputs) -> [f32; KEYPOINT_OUTPUTS] {
        first_six(&self.run_all(&inputs.points.values, &inputs.aux.to_vec()))
    }
}

/// The first six of `v`, zeros after its end.
fn first_six(v: &[f32]) -> [f32; KEYPOINT_OUTPUTS] {
    let mut o = [0.0; KEYPOINT_OUTPUTS];
    for (dst, src) in o.iter_mut().zip(v) {
        *dst = *src;
    }
    o
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pointnet::PointNetConfig;
    use doorsim_perception::laser::histogram::AUX_INPUTS;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    /// A smooth, sample-like input of `n` values in ±0.8.
    fn wave(n: usize, k: f32) -> Vec<f32> {
        (0..n).map(|i| 0.8 * (i as f32 * k).sin()).collect()
    }

    fn assert_close(a: &[f32], b: &[f32]) {
        assert_eq!(a.len(), b.len());
        for (x, y) in a.iter().zip(b) {
            assert!((x - y).abs() < 1e-4 * (1.0 + y.abs()), "{a:?} vs {b:?}");
        }
    }

    #[test]
    fn the_cnn_runner_gives_the_candle_forward_s_outputs() {
        for (seed, outputs) in [(1, KEYPOINT_OUTPUTS), (2, 4)] {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let config = CnnConfig {
                outputs,
                ..CnnConfig::default()
            };
            let net = DoorCnn::new(config, &mut rng).unwrap();
            let (h, a) = (wave(450, 0.13), wave(AUX_INPUTS, 0.7));
            let runner = CnnRunner::new(&net).unwrap();
            assert_close(&runner.run_all(&h, &a), &net.predict_all(&h, &a).unwrap());
        }
    }

    #[test]
    fn the_committed_cnn_runs_the_same_in_both_forms() {
        let model = crate::CnnModel::committed().unwrap();
        let (h, a) = (wave(450, 0.05), wave(AUX_INPUTS, 0.3));
        let runner = CnnRunner::new(&model.net).unwrap();
        assert_close(
            &runner.run_all(&h, &a),
            &model.net.predict_all(&h, &a).unwrap(),
        );
    }

    #[test]
    fn the_pointnet_runner_gives_the_candle_forward_s_outputs() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let net = DoorPointNet::new(PointNetConfig::default(), &mut rng).unwrap();
        let (p, a) = (wave(2 * POINT_SET_SIZE, 0.21), wave(AUX_INPUTS, 0.4));
        let runner = PointNetRunner::new(&net).unwrap();
        assert_close(&runner.run_all(&p, &a), &net.predict(&p, &a).unwrap());
        let model = crate::PointNetModel::committed().unwrap();
        let runner = PointNetRunner::new(&model.net).unwrap();
        assert_close(&runner.run_all(&p, &a), &model.net.predict(&p, &a).unwrap());
    }
}

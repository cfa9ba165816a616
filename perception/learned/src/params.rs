//! Named weights in a fixed (sorted) order, their seeded initialisation and their
//! safetensors form. candle's own initialisers draw from a thread RNG that cannot be
//! seeded on the CPU, so every weight is drawn here from the caller's seeded stream.

use candle_core::{Device, Result, Tensor, Var};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use std::collections::{BTreeMap, HashMap};

/// Trainable tensors by name.
#[derive(Debug, Clone, Default)]
pub struct Params {
    vars: BTreeMap<String, Var>,
}

impl Params {
    /// Adds (or replaces) `name`.
    pub fn insert(&mut self, name: String, value: Tensor) {
        // A `Var` of an existing tensor cannot fail on the CPU; `from_tensor` copies.
        if let Ok(var) = Var::from_tensor(&value) {
            self.vars.insert(name, var);
        }
    }

    /// Adds `{prefix}.weight` `[n_out, n_in]` and `{prefix}.bias` `[n_out]`.
    pub fn insert_linear(
        &mut self,
        prefix: &str,
        n_in: usize,
        n_out: usize,
        rng: &mut ChaCha8Rng,
    ) -> Result<()> {
        self.insert(
            format!("{prefix}.weight"),
            uniform_init(&[n_out, n_in], n_in, rng)?,
        );
        self.insert(format!("{prefix}.bias"), uniform_init(&[n_out], n_in, rng)?);
        Ok(())
    }

    /// The tensor called `name`.
    pub fn get(&self, name: &str) -> Result<Tensor> {
        self.vars
            .get(name)
            .map(|v| v.as_tensor().clone())
            .ok_or_else(|| candle_core::Error::Msg(format!("no weight '{name}'")))
    }

    /// Number of tensors.
    pub fn len(&self) -> usize {
        self.vars.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.vars.is_empty()
    }

    /// Number of scalar weights.
    pub fn scalars(&self) -> usize {
        self.vars.values().map(|v| v.elem_count()).sum()
    }

    /// The variables, in name order.
    pub fn vars(&self) -> Vec<Var> {
        self.vars.values().cloned().collect()
    }

    /// Fails unless `self` has exactly `reference`'s names and shapes.
    pub fn check_shapes(&self, reference: &Params) -> Result<()> {
        for (name, var) in &reference.vars {
            let ours = self.get(name)?;
            if ours.dims() != var.dims() {
                return Err(candle_core::Error::Msg(format!(
                    "weight '{name}' has shape {:?}, the architecture needs {:?}",
                    ours.dims(),
                    var.dims()
                )));
            }
        }
        if let Some(extra) = self.vars.keys().find(|k| !reference.vars.contains_key(*k)) {
            return Err(candle_core::Error::Msg(format!(
                "weight '{extra}' is not part of the architecture"
            )));
        }
        Ok(())
    }

    /// The weights in safetensors form, with `metadata` in its header.
    pub fn to_safetensors(&self, metadata: HashMap<String, String>) -> Result<Vec<u8>> {
        let tensors = self.vars.iter().map(|(k, v)| (k.as_str(), v.as_tensor()));
        safetensors::tensor::serialize(tensors, Some(metadata))
            .map_err(|e| candle_core::Error::Msg(format!("serialising the weights: {e}")))
    }

    /// Weights read from safetensors bytes, and the header's metadata.
    pub fn from_safetensors(bytes: &[u8]) -> Result<(Self, HashMap<String, String>)> {
        let (_, header) = safetensors::SafeTensors::read_metadata(bytes)
            .map_err(|e| candle_core::Error::Msg(format!("reading the weights' header: {e}")))?;
        let metadata = header.metadata().clone().unwrap_or_default();
        let map = candle_core::safetensors::load_buffer(bytes, &Device::Cpu)?;
        let mut params = Params::default();
        for (name, tensor) in map {
            params.insert(name, tensor);
        }
        Ok((params, metadata))
    }
}

/// A `shape` tensor uniform in ±1/√`fan_in` (PyTorch's default for convolutions and
/// linear layers), drawn from `rng`.
pub fn uniform_init(shape: &[usize], fan_in: usize, rng: &mut ChaCha8Rng) -> Result<Tensor> {
    let bound = 1.0 / (fan_in.max(1) as f32).sqrt();
    let n: usize = shape.iter().product();
    let values: Vec<f32> = (0..n).map(|_| rng.random_range(-bound..bound)).collect();
    Tensor::from_vec(values, shape, &Device::Cpu)
}

/// `x W^T + b` for `{prefix}.weight` `[n_out, n_in]` and `{prefix}.bias`.
pub fn linear(params: &Params, prefix: &str, x: &Tensor) -> Result<Tensor> {
    let w = params.get(&format!("{prefix}.weight"))?;
    let b = params.get(&format!("{prefix}.bias"))?;
    x.matmul(&w.t()?)?.broadcast_add(&b)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn weights_survive_a_safetensors_round_trip() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let mut p = Params::default();
        p.insert_linear("fc", 4, 3, &mut rng).unwrap();
        let meta = HashMap::from([("k".to_owned(), "v".to_owned())]);
        let (back, read) =
            Params::from_safetensors(&p.to_safetensors(meta.clone()).unwrap()).unwrap();
        assert_eq!(read, meta);
        back.check_shapes(&p).unwrap();
        for name in ["fc.weight", "fc.bias"] {
            let a = p.get(name).unwrap().flatten_all().unwrap().to_vec1::<f32>();
            let b = back
                .get(name)
                .unwrap()
                .flatten_all()
                .unwrap()
                .to_vec1::<f32>();
            assert_eq!(a.unwrap(), b.unwrap());
        }
    }

    #[test]
    fn a_shape_mismatch_names_the_weight() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let (mut a, mut b) = (Params::default(), Params::default());
        a.insert_linear("fc", 4, 3, &mut rng).unwrap();
        b.insert_linear("fc", 5, 3, &mut rng).unwrap();
        let e = b.check_shapes(&a).unwrap_err().to_string();
        assert!(e.contains("fc.weight"), "{e}");
    }
}

//! A trained network as one safetensors file: the weights, and in the header the
//! architecture and the training record (what it was trained on, for how long, the
//! validation error it reached), so a loaded model can be checked against its record.

use crate::cnn::DoorCnn;
use crate::inference::{CnnRunner, PointNetRunner, ScanRunner};
use crate::params::Params;
use crate::pointnet::DoorPointNet;
use crate::train::KeypointNet;
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use std::collections::HashMap;

/// A keypoint network that can be stored, loaded and run on one scan.
pub trait LearnedNet: KeypointNet + Clone + Sized + Send + Sync + 'static {
    /// Its sizes, stored in the file's header.
    type Config: Copy + Serialize + DeserializeOwned;
    /// The family's name in records and on the command line (`cnn`, `pointnet`).
    const FAMILY: &'static str;
    /// The committed model file's bytes.
    const COMMITTED: &'static [u8];
    /// Its sizes.
    fn config(&self) -> Self::Config;
    /// Its weights.
    fn params(&self) -> &Params;
    /// Weights checked against `config`'s shapes.
    fn from_params(config: Self::Config, params: Params) -> candle_core::Result<Self>;
    /// Its one-scan form (plain matrices, for the detector).
    type Runner: ScanRunner;
    /// Its weights copied into [`Self::Runner`].
    fn runner(&self) -> candle_core::Result<Self::Runner>;
}

impl LearnedNet for DoorCnn {
    type Config = crate::cnn::CnnConfig;
    const FAMILY: &'static str = "cnn";
    const COMMITTED: &'static [u8] = include_bytes!("../../../assets/models/laser_cnn.safetensors");
    fn config(&self) -> Self::Config {
        DoorCnn::config(self)
    }
    fn params(&self) -> &Params {
        DoorCnn::params(self)
    }
    fn from_params(config: Self::Config, params: Params) -> candle_core::Result<Self> {
        DoorCnn::from_params(config, params)
    }
    type Runner = CnnRunner;
    fn runner(&self) -> candle_core::Result<CnnRunner> {
        CnnRunner::new(self)
    }
}

impl LearnedNet for DoorPointNet {
    type Config = crate::pointnet::PointNetConfig;
    const FAMILY: &'static str = "pointnet";
    const COMMITTED: &'static [u8] =
        include_bytes!("../../../assets/models/laser_pointnet.safetensors");
    fn config(&self) -> Self::Config {
        DoorPointNet::config(self)
    }
    fn params(&self) -> &Params {
        DoorPointNet::params(self)
    }
    fn from_params(config: Self::Config, params: Params) -> candle_core::Result<Self> {
        DoorPointNet::from_params(config, params)
    }
    type Runner = PointNetRunner;
    fn runner(&self) -> candle_core::Result<PointNetRunner> {
        PointNetRunner::new(self)
    }
}

/// Header key of the architecture (JSON).
const ARCHITECTURE_KEY: &str = "doorsim.architecture";
/// Header key of the training record (JSON).
const RECORD_KEY: &str = "doorsim.record";

/// How a model was trained and what it reached.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrainingRecord {
    /// The network family (`cnn`, `pointnet`).
    pub model: String,
    /// Examples trained, validated and tested on, all splits.
    pub examples: usize,
    /// Where they came from, in words.
    pub source: String,
    /// Samples drawn from the generator (before any family was left out).
    pub data_samples: usize,
    /// Seed of the drawn samples.
    pub data_seed: u64,
    /// The door family left out, if any.
    pub excluded_family: Option<String>,
    /// Whether every epoch after the first trained on its own fresh draw of as many
    /// samples as the training split, from index `data_samples` on (validation and test
    /// stay in `0..data_samples`).
    #[serde(default)]
    pub fresh_draws: bool,
    /// The data set file trained on, when not the generator.
    #[serde(default)]
    pub data_file: Option<String>,
    /// The generator's suite file, when not the built-in one (relative to the
    /// repository root for the committed models).
    #[serde(default)]
    pub suite: Option<String>,
    /// The model file training started from, when not fresh weights.
    #[serde(default)]
    pub initial_model: Option<String>,
    /// The training settings.
    pub train: crate::train::TrainConfig,
    /// The split is `Split::new(examples, train.seed)`.
    /// Validation MSE after the last epoch, m².
    pub validation_loss: f64,
    /// Validation mean keypoint distance after the last epoch, metres.
    pub validation_error_m: f64,
    /// Test-split mean keypoint distance, metres.
    pub test_error_m: f64,
    /// Training wall time, seconds.
    pub train_seconds: f64,
}

/// Why a model file could not be used.
#[derive(Debug, thiserror::Error)]
pub enum ModelFileError {
    /// The tensors or header could not be read.
    #[error("{0}")]
    Candle(#[from] candle_core::Error),
    /// A header entry is missing or malformed.
    #[error("model header '{key}': {message}")]
    Header {
        /// The header key.
        key: &'static str,
        /// What is wrong.
        message: String,
    },
}

/// A trained network with its record.
#[derive(Debug, Clone)]
pub struct LearnedModel<N> {
    /// The network.
    pub net: N,
    /// How it was trained.
    pub record: TrainingRecord,
}

/// A trained 1D-CNN.
pub type CnnModel = LearnedModel<DoorCnn>;
/// A trained DoorPointNet.
pub type PointNetModel = LearnedModel<DoorPointNet>;

impl<N: LearnedNet> LearnedModel<N> {
    /// The model committed to the repository (`assets/models/laser_{family}.safetensors`).
    pub fn committed() -> Result<Self, ModelFileError> {
        Self::from_bytes(N::COMMITTED)
    }

    /// A model from safetensors bytes.
    pub fn from_bytes(bytes: &[u8]) -> Result<Self, ModelFileError> {
        let (params, header) = Params::from_safetensors(bytes)?;
        let record: TrainingRecord = header_json(&header, RECORD_KEY)?;
        if record.model != N::FAMILY {
            return Err(ModelFileError::Header {
                key: RECORD_KEY,
                message: format!("a '{}' model, not '{}'", record.model, N::FAMILY),
            });
        }
        let config: N::Config = header_json(&header, ARCHITECTURE_KEY)?;
        Ok(Self {
            net: N::from_params(config, params)?,
            record,
        })
    }

    /// The model as safetensors bytes.
    pub fn to_bytes(&self) -> Result<Vec<u8>, ModelFileError> {
        let json = |key: &'static str, v: Result<String, serde_json::Error>| {
            v.map_err(|e| ModelFileError::Header {
                key,
                message: e.to_string(),
            })
        };
        let header = HashMap::from([
            (
                ARCHITECTURE_KEY.to_owned(),
                json(ARCHITECTURE_KEY, serde_json::to_string(&self.net.config()))?,
            ),
            (
                RECORD_KEY.to_owned(),
                json(RECORD_KEY, serde_json::to_string(&self.record))?,
            ),
        ]);
        Ok(self.net.params().to_safetensors(header)?)
    }
}

fn header_json<T: serde::de::DeserializeOwned>(
    header: &HashMap<String, String>,
    key: &'static str,
) -> Result<T, ModelFileError> {
    let text = header.get(key).ok_or(ModelFileError::Header {
        key,
        message: "missing".into(),
    })?;
    serde_json::from_str(text).map_err(|e| ModelFileError::Header {
        key,
        message: e.to_string(),
    })
}

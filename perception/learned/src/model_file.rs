//! A trained 1D-CNN as one safetensors file: the weights, and in the header the
//! architecture and the training record (what it was trained on, for how long, the
//! validation error it reached), so a loaded model can be checked against its record.

use crate::cnn::{CnnConfig, DoorCnn};
use crate::params::Params;
use serde::{Deserialize, Serialize};
use std::collections::HashMap;

/// The committed model (`assets/models/laser_cnn.safetensors`).
const COMMITTED_CNN: &[u8] = include_bytes!("../../../assets/models/laser_cnn.safetensors");

/// Header key of the architecture (JSON).
const ARCHITECTURE_KEY: &str = "doorsim.architecture";
/// Header key of the training record (JSON).
const RECORD_KEY: &str = "doorsim.record";

/// How a model was trained and what it reached.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrainingRecord {
    /// The network family (`cnn`).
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

/// A trained 1D-CNN with its record.
#[derive(Debug, Clone)]
pub struct CnnModel {
    /// The network.
    pub net: DoorCnn,
    /// How it was trained.
    pub record: TrainingRecord,
}

impl CnnModel {
    /// The model committed to the repository.
    pub fn committed() -> Result<Self, ModelFileError> {
        Self::from_bytes(COMMITTED_CNN)
    }

    /// A model from safetensors bytes.
    pub fn from_bytes(bytes: &[u8]) -> Result<Self, ModelFileError> {
        let (params, header) = Params::from_safetensors(bytes)?;
        let config: CnnConfig = header_json(&header, ARCHITECTURE_KEY)?;
        let record: TrainingRecord = header_json(&header, RECORD_KEY)?;
        Ok(Self {
            net: DoorCnn::from_params(config, params)?,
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

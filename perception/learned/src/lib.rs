//! Seed 000's learned laser door detectors on candle (CPU): the 1D-CNN on histogram
//! features (§5.3.1–5.3.3), its supervised training, the model file, and the detector
//! that puts a trained network behind `doorsim_perception::laser::DoorKeypointDetector`.
//!
//! Nothing here touches a simulator: the inputs are a `LaserScan`, the believed
//! `map_from_laser` and a door-database entry, as on a robot.

mod cnn;
mod detector;
mod example;
mod model_file;
mod params;
mod train;

pub use cnn::{CnnConfig, DoorCnn};
pub use detector::CnnDoorDetector;
pub use example::{LaserExample, NetInputs};
pub use model_file::{CnnModel, ModelFileError, TrainingRecord};
pub use params::{Params, linear, uniform_init};
pub use train::{Batch, EpochRecord, KeypointNet, Split, TrainConfig, evaluate, train};

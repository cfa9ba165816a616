//! Seed 000's learned laser door detectors on candle (CPU): the 1D-CNN on histogram
//! features (§5.3.1–5.3.3), DoorPointNet on the point set (§5.2), their supervised
//! training, §5.3.4's unsupervised two-view training of the 1D-CNN, the model file, and the detector that puts a trained network behind
//! `doorsim_perception::laser::DoorKeypointDetector`.
//!
//! Nothing here touches a simulator: the inputs are a `LaserScan`, the believed
//! `map_from_laser` and a door-database entry, as on a robot.

mod cnn;
mod detector;
mod example;
mod inference;
mod model_file;
mod params;
mod pointnet;
mod train;
mod unsupervised;

pub use cnn::{CnnConfig, DoorCnn};
pub use detector::{CnnDoorDetector, LIVE_CNN, LearnedDoorDetector, PointNetDoorDetector};
pub use example::{LaserExample, NetInputs};
pub use inference::{CnnRunner, PointNetRunner, ScanRunner};
pub use model_file::{
    CnnModel, LearnedModel, LearnedNet, ModelFileError, PointNetModel, TrainingRecord,
};
pub use params::{Params, linear, uniform_init};
pub use pointnet::{DoorPointNet, PointNetConfig};
pub use train::{
    Batch, EpochRecord, KeypointNet, Split, TrainConfig, evaluate, train, train_drawing,
};
pub use unsupervised::{
    DISTANCE_MARGIN_M, KeypointSpread, PairEpochRecord, UNSUPERVISED_OUTPUTS, UnsupervisedCnn,
    ViewGroup, keypoint_spread, train_unsupervised, unsupervised_config,
};

//! A learned keypoint network as a seed 000 door detector: it always answers (§6), given
//! at least one return near the door.

use crate::cnn::DoorCnn;
use crate::example::NetInputs;
use crate::model_file::{LearnedModel, LearnedNet};
use crate::pointnet::DoorPointNet;
use doorsim_msgs::{DoorEntry, LaserScan, Pose2};
use doorsim_perception::laser::histogram::decode_keypoints;
use doorsim_perception::laser::{
    DoorKeypointDetector, LaserDoorDetection, LaserNotFound, detection_from_keypoints,
};
use rand::RngCore;
use std::sync::OnceLock;

/// A trained network behind the detector interface.
#[derive(Debug, Clone)]
pub struct LearnedDoorDetector<N> {
    /// The network, or `None` when the committed model could not be loaded (every
    /// detection then fails as [`LaserNotFound::ModelFailed`]; `LearnedModel::committed`
    /// names the cause, and a test keeps each committed file loadable).
    net: Option<N>,
}

/// The 1D-CNN of §5.3 as a detector.
pub type CnnDoorDetector = LearnedDoorDetector<DoorCnn>;
/// DoorPointNet of §5.2 as a detector.
pub type PointNetDoorDetector = LearnedDoorDetector<DoorPointNet>;

impl<N: LearnedNet> LearnedDoorDetector<N> {
    /// A detector running `net`.
    pub fn new(net: N) -> Self {
        Self { net: Some(net) }
    }
}

impl CnnDoorDetector {
    /// A detector running the committed 1D-CNN, loaded once per process.
    pub fn committed() -> Self {
        static MODEL: OnceLock<Option<DoorCnn>> = OnceLock::new();
        let net = MODEL.get_or_init(|| LearnedModel::committed().ok().map(|m| m.net));
        Self { net: net.clone() }
    }
}

impl PointNetDoorDetector {
    /// A detector running the committed DoorPointNet, loaded once per process.
    pub fn committed() -> Self {
        static MODEL: OnceLock<Option<DoorPointNet>> = OnceLock::new();
        let net = MODEL.get_or_init(|| LearnedModel::committed().ok().map(|m| m.net));
        Self { net: net.clone() }
    }
}

impl<N: LearnedNet> DoorKeypointDetector for LearnedDoorDetector<N> {
    fn detect_door(
        &mut self,
        scan: &LaserScan,
        door: &DoorEntry,
        map_from_laser: Pose2,
        _rng: &mut dyn RngCore,
    ) -> Result<LaserDoorDetection, LaserNotFound> {
        let net = self.net.as_ref().ok_or(LaserNotFound::ModelFailed)?;
        let inputs = NetInputs::new(scan, door, map_from_laser);
        if inputs.histogram.points == 0 {
            return Err(LaserNotFound::TooFewPoints { points: 0 });
        }
        let out = net
            .predict_one(&inputs)
            .map_err(|_| LaserNotFound::ModelFailed)?;
        let keypoints = decode_keypoints(&out, &inputs.frame);
        Ok(detection_from_keypoints(
            keypoints,
            &inputs.frame,
            inputs.histogram.points,
        ))
    }
}

//! A learned keypoint network as a seed 000 door detector: it always answers (§6), given
//! at least one return near the door.

use crate::cnn::DoorCnn;
use crate::example::NetInputs;
use crate::model_file::CnnModel;
use doorsim_msgs::{DoorEntry, LaserScan, Pose2};
use doorsim_perception::laser::histogram::decode_keypoints;
use doorsim_perception::laser::{
    DoorKeypointDetector, LaserDoorDetection, LaserNotFound, detection_from_keypoints,
};
use rand::RngCore;
use std::sync::OnceLock;

/// The 1D-CNN of §5.3 behind the detector interface.
#[derive(Debug, Clone)]
pub struct CnnDoorDetector {
    /// The network, or `None` when the committed model could not be loaded (every
    /// detection then fails as [`LaserNotFound::ModelFailed`]; `CnnModel::committed`
    /// names the cause, and a test keeps the committed file loadable).
    net: Option<DoorCnn>,
}

impl CnnDoorDetector {
    /// A detector running `net`.
    pub fn new(net: DoorCnn) -> Self {
        Self { net: Some(net) }
    }

    /// A detector running the committed model, loaded once per process.
    pub fn committed() -> Self {
        static MODEL: OnceLock<Option<DoorCnn>> = OnceLock::new();
        let net = MODEL.get_or_init(|| CnnModel::committed().ok().map(|m| m.net));
        Self { net: net.clone() }
    }
}

impl DoorKeypointDetector for CnnDoorDetector {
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
            .predict(&inputs.histogram.values, &inputs.aux.to_vec())
            .map_err(|_| LaserNotFound::ModelFailed)?;
        let keypoints = decode_keypoints(&out, &inputs.frame);
        Ok(detection_from_keypoints(
            keypoints,
            &inputs.frame,
            inputs.histogram.points,
        ))
    }
}

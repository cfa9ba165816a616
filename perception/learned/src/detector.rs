//! A learned keypoint network as a seed 000 door detector: it always answers (§6), given
//! at least one return near the door.

use crate::cnn::DoorCnn;
use crate::example::NetInputs;
use crate::inference::ScanRunner;
use crate::model_file::{LearnedModel, LearnedNet};
use crate::pointnet::DoorPointNet;
use doorsim_msgs::{DoorEntry, LaserScan, Pose2};
use doorsim_perception::laser::histogram::decode_keypoints;
use doorsim_perception::laser::{
    DoorKeypointDetector, LaserDoorDetection, LaserNotFound, detection_from_keypoints,
};
use rand::RngCore;
use std::sync::{Arc, OnceLock};

/// A trained network behind the detector interface, run in its one-scan form.
#[derive(Debug)]
pub struct LearnedDoorDetector<N: LearnedNet> {
    /// The network, or `None` when the committed model could not be loaded (every
    /// detection then fails as [`LaserNotFound::ModelFailed`]; `LearnedModel::committed`
    /// names the cause, and a test keeps each committed file loadable).
    net: Option<Arc<N::Runner>>,
}

impl<N: LearnedNet> Clone for LearnedDoorDetector<N> {
    fn clone(&self) -> Self {
        Self {
            net: self.net.clone(),
        }
    }
}

/// The 1D-CNN of §5.3 as a detector.
pub type CnnDoorDetector = LearnedDoorDetector<DoorCnn>;
/// DoorPointNet of §5.2 as a detector.
pub type PointNetDoorDetector = LearnedDoorDetector<DoorPointNet>;

impl<N: LearnedNet> LearnedDoorDetector<N> {
    /// A detector running `net`.
    pub fn new(net: &N) -> candle_core::Result<Self> {
        Ok(Self {
            net: Some(Arc::new(net.runner()?)),
        })
    }

    /// The runner of the model file `bytes`, or `None` when it cannot be loaded.
    fn load(bytes: &[u8]) -> Option<Arc<N::Runner>> {
        let model = LearnedModel::<N>::from_bytes(bytes).ok()?;
        model.net.runner().ok().map(Arc::new)
    }
}

impl CnnDoorDetector {
    /// A detector running the committed 1D-CNN, loaded once per process.
    pub fn committed() -> Self {
        static MODEL: OnceLock<Option<Arc<crate::CnnRunner>>> = OnceLock::new();
        Self {
            net: MODEL.get_or_init(|| Self::load(DoorCnn::COMMITTED)).clone(),
        }
    }
}

impl CnnDoorDetector {
    /// A detector running the committed 1D-CNN trained for the loop
    /// (`assets/models/laser_cnn_live.safetensors`: approach views 0.8–3.5 m out and
    /// door priors off by up to 0.25 m and 15°, as a robot on its way believes them),
    /// loaded once per process. [`Self::committed`] is trained on seed 000 §4's protocol
    /// and is the one Table 5 scores.
    pub fn committed_live() -> Self {
        static MODEL: OnceLock<Option<Arc<crate::CnnRunner>>> = OnceLock::new();
        Self {
            net: MODEL.get_or_init(|| Self::load(LIVE_CNN)).clone(),
        }
    }
}

/// The committed 1D-CNN for the loop.
pub const LIVE_CNN: &[u8] = include_bytes!("../../../assets/models/laser_cnn_live.safetensors");

impl PointNetDoorDetector {
    /// A detector running the committed DoorPointNet, loaded once per process.
    pub fn committed() -> Self {
        static MODEL: OnceLock<Option<Arc<crate::PointNetRunner>>> = OnceLock::new();
        Self {
            net: MODEL
                .get_or_init(|| Self::load(DoorPointNet::COMMITTED))
                .clone(),
        }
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
        let out = net.run(&inputs);
        let keypoints = decode_keypoints(&out, &inputs.frame);
        Ok(detection_from_keypoints(
            keypoints,
            &inputs.frame,
            inputs.histogram.points,
        ))
    }
}

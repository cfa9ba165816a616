//! One labelled training example: the network's inputs for a scan and a door prior, and
//! the keypoint targets in the baseline frame.

use doorsim_msgs::{DoorEntry, DoorKeypoints, LaserScan, Pose2};
use doorsim_perception::laser::histogram::{
    AUX_INPUTS, AuxInputs, BaselineFrame, HistogramFeatures, KEYPOINT_OUTPUTS, encode_keypoints,
    histogram_features,
};

/// The network's view of one scan: the baseline frame, the §5.3.1 histogram and the
/// door-database inputs.
#[derive(Debug, Clone, PartialEq)]
pub struct NetInputs {
    /// The prior's baseline frame seen from the laser.
    pub frame: BaselineFrame,
    /// The histogram features.
    pub histogram: HistogramFeatures,
    /// The door-database inputs.
    pub aux: AuxInputs,
}

impl NetInputs {
    /// The inputs for `prior` (the door-database entry) in `scan`, seen from the believed
    /// `map_from_laser`.
    pub fn new(scan: &LaserScan, prior: &DoorEntry, map_from_laser: Pose2) -> Self {
        let frame = BaselineFrame::new(prior, map_from_laser);
        Self {
            histogram: histogram_features(scan, &frame),
            aux: AuxInputs::new(prior, &frame),
            frame,
        }
    }
}

/// A labelled example.
#[derive(Debug, Clone, PartialEq)]
pub struct LaserExample {
    /// Histogram, channel-major `[3 × 150]`, metres.
    pub histogram: Vec<f32>,
    /// Door-database inputs.
    pub aux: [f32; AUX_INPUTS],
    /// Targets: keypoints in the baseline frame relative to the prior's (see
    /// `encode_keypoints`), metres.
    pub target: [f32; KEYPOINT_OUTPUTS],
}

impl LaserExample {
    /// The example of `scan` with the true `keypoints_in_laser`.
    pub fn new(
        scan: &LaserScan,
        prior: &DoorEntry,
        map_from_laser: Pose2,
        keypoints_in_laser: &DoorKeypoints,
    ) -> Self {
        let inputs = NetInputs::new(scan, prior, map_from_laser);
        Self {
            target: encode_keypoints(keypoints_in_laser, &inputs.frame),
            histogram: inputs.histogram.values,
            aux: inputs.aux.to_vec(),
        }
    }
}

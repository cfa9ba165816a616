//! One labelled training example: the network's inputs for a scan and a door prior, and
//! the keypoint targets in the baseline frame.

use doorsim_msgs::{DoorEntry, DoorKeypoints, LaserScan, Pose2};
use doorsim_perception::laser::histogram::{
    AUX_INPUTS, AuxInputs, BaselineFrame, HistogramFeatures, KEYPOINT_OUTPUTS, PointSetFeatures,
    encode_keypoints, histogram_features, point_set_features,
};

/// The networks' view of one scan: the baseline frame, the §5.3.1 histogram (the
/// 1D-CNN's input), the §5.2 point set (DoorPointNet's) and the door-database inputs.
#[derive(Debug, Clone, PartialEq)]
pub struct NetInputs {
    /// The prior's baseline frame seen from the laser.
    pub frame: BaselineFrame,
    /// The histogram features.
    pub histogram: HistogramFeatures,
    /// The point set.
    pub points: PointSetFeatures,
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
            points: point_set_features(scan, &frame),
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
    /// Point set, channel-major `[2 × 144]`, metres.
    pub points: Vec<f32>,
    /// Door-database inputs.
    pub aux: [f32; AUX_INPUTS],
    /// Targets: keypoints in the baseline frame relative to the prior's (see
    /// `encode_keypoints`), metres.
    pub target: [f32; KEYPOINT_OUTPUTS],
    /// The prior's hinge→lock width, metres (the targets' offsets are relative to its
    /// hinge and lock at ∓width/2 on the baseline).
    pub prior_width_m: f32,
}

impl LaserExample {
    /// The true door frame in the baseline frame: its hinge and the unit vector from
    /// hinge to lock, metres.
    pub fn door_frame_in_baseline(&self) -> ([f32; 2], [f32; 2]) {
        let t = &self.target;
        let half = 0.5 * self.prior_width_m;
        let hinge = [t[0] - half, t[1]];
        let (dx, dy) = (t[2] + half - hinge[0], t[3] - hinge[1]);
        let n = dx.hypot(dy).max(f32::EPSILON);
        (hinge, [dx / n, dy / n])
    }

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
            points: inputs.points.values,
            aux: inputs.aux.to_vec(),
            prior_width_m: inputs.frame.width_m() as f32,
        }
    }
}

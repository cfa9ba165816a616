//! A boosted cascade of Haar-like features (Viola and Jones), the detector seed 002 §4.1
//! trains on 1,500 synthesised handle instances: integral images, rectangle features
//! normalised by the window's contrast, AdaBoost on decision stumps, stages that each keep
//! nearly every positive and reject about half of what is left, a multiscale sliding
//! window and the grouping of overlapping detections.
//!
//! The detector runs on grey images in pixel coordinates (u right, v down); a trained
//! [`Cascade`] is plain data (serde), small enough to commit.

mod detect;
mod features;
mod integral;
mod train;

pub use detect::{DetectParams, Detection, PixelBox, detect, group};
pub use features::{HaarFeature, HaarKind, WeightedRect, all_features};
pub use integral::IntegralImage;
pub use train::{NegativeImage, StageReport, TrainError, TrainParams, TrainReport, train};

use serde::{Deserialize, Serialize};

/// A weak classifier: one feature against a threshold.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Stump {
    /// The feature, in base-window pixels.
    pub feature: HaarFeature,
    /// Threshold on the normalised feature value.
    pub threshold: f32,
    /// +1: a value below the threshold votes "object"; −1: above it does.
    pub polarity: i8,
    /// The vote's weight, ln(1/β).
    pub alpha: f32,
}

impl Stump {
    /// Whether the stump votes "object" for the normalised value `f`.
    pub fn votes(&self, f: f32) -> bool {
        f32::from(self.polarity) * f < f32::from(self.polarity) * self.threshold
    }
}

/// A strong classifier: a window passes when the summed votes reach the threshold.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Stage {
    /// The weak classifiers.
    pub stumps: Vec<Stump>,
    /// The vote sum a window needs.
    pub threshold: f32,
}

/// A trained cascade for windows of `window` pixels (width, height) at scale 1.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Cascade {
    /// What it detects, e.g. "lever handle with key plate".
    pub object: String,
    /// Base window, pixels: width, height.
    pub window: [u32; 2],
    /// Stages, cheapest first.
    pub stages: Vec<Stage>,
}

impl Cascade {
    /// Whether the window at `(u, v)` (top-left, pixels) of size `window · scale` passes
    /// every stage, and its last stage's vote sum minus threshold (a confidence).
    pub fn classify(&self, image: &IntegralImage, u: usize, v: usize, scale: f64) -> Option<f32> {
        let w = (f64::from(self.window[0]) * scale).round() as usize;
        let h = (f64::from(self.window[1]) * scale).round() as usize;
        let sigma = image.std_dev(u, v, w, h)?;
        let mut margin = 0.0;
        for stage in &self.stages {
            let sum: f32 = stage
                .stumps
                .iter()
                .filter(|s| s.votes(s.feature.value(image, u, v, scale, sigma)))
                .map(|s| s.alpha)
                .sum();
            if sum < stage.threshold {
                return None;
            }
            margin = sum - stage.threshold;
        }
        Some(margin)
    }

    /// Weak classifiers over all stages.
    pub fn stump_count(&self) -> usize {
        self.stages.iter().map(|s| s.stumps.len()).sum()
    }
}

#[cfg(test)]
mod tests;

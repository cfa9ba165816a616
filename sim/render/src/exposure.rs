//! Automatic exposure: the gain a camera's controller settles on so that the mean grey
//! level of its image sits at a target, as consumer cameras do. A bright window in view
//! darkens everything else and flattens the door/wall contrast (seed 001 §2.3).

use crate::frame::Frame;
use serde::{Deserialize, Serialize};

/// An exposure controller, updated once per frame from the frame it produced.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct AutoExposure {
    /// Mean grey level it aims at, 0 to 1.
    pub target_mean: f32,
    /// The current gain (multiplies the scene radiance).
    pub gain: f32,
    /// Lowest and highest gain it may set.
    pub gain_range: [f32; 2],
}

impl Default for AutoExposure {
    fn default() -> Self {
        Self {
            target_mean: 0.45,
            gain: 1.0,
            gain_range: [0.05, 8.0],
        }
    }
}

impl AutoExposure {
    /// Adjusts the gain after `frame` (taken at the current gain) and returns the new one.
    /// The step is at most a factor 2 per frame; a black frame leaves the gain as it is.
    pub fn update(&mut self, frame: &Frame) -> f32 {
        if frame.grey.is_empty() {
            return self.gain;
        }
        let sum: u64 = frame.grey.iter().map(|g| u64::from(*g)).sum();
        let mean = sum as f32 / (255.0 * frame.grey.len() as f32);
        if mean > 0.0 {
            // Saturated pixels hide how much too bright the scene is: the factor-2 cap keeps
            // the loop stable and it converges in a few frames.
            let step = (self.target_mean / mean).clamp(0.5, 2.0);
            self.gain = (self.gain * step).clamp(self.gain_range[0], self.gain_range[1]);
        }
        self.gain
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(grey: u8) -> Frame {
        Frame {
            width: 2,
            height: 2,
            grey: vec![grey; 4],
            depth_m: vec![1.0; 4],
            rgb: Vec::new(),
        }
    }

    #[test]
    fn a_dark_frame_raises_the_gain_and_a_bright_one_lowers_it() {
        let mut ae = AutoExposure::default();
        assert!(ae.update(&frame(50)) > 1.0);
        let mut ae = AutoExposure::default();
        assert!(ae.update(&frame(250)) < 1.0);
        let mut ae = AutoExposure::default();
        let g = ae.update(&frame(115));
        assert!((g - 1.0).abs() < 0.01, "{g}");
        assert_eq!(AutoExposure::default().update(&frame(0)), 1.0);
    }
}

//! A camera's validated configuration: intrinsics and noise presets by name, rate, head,
//! calibration error and exposure.

use doorsim_render::Intrinsics;

/// Camera presets by name.
pub fn intrinsics_preset(name: &str) -> Result<Intrinsics, String> {
    CAMERA_PRESETS
        .iter()
        .find(|(n, _, _)| *n == name)
        .map(|(_, k, _)| *k)
        .ok_or_else(|| {
            let known: Vec<&str> = CAMERA_PRESETS.iter().map(|(n, _, _)| *n).collect();
            format!("unknown camera '{name}' (known: {})", known.join(", "))
        })
}

/// Every camera preset: name, intrinsics, what it is.
pub const CAMERA_PRESETS: &[(&str, Intrinsics, &str)] = &[
    (
        "kinect_v1",
        Intrinsics::KINECT_V1,
        "Kinect-v1-like RGB-D camera, 640×480, about 62° × 48° (seed 003)",
    ),
    (
        "bumblebee",
        Intrinsics::BUMBLEBEE,
        "Bumblebee-like 640×480 camera, 3.8 mm lens, 66° wide (seed 002)",
    ),
    (
        "lens_6mm",
        Intrinsics::LENS_6MM,
        "640×480 camera with seed 001's 6 mm lens on 7.4 µm pixels (f = 811 px)",
    ),
    (
        "azure_kinect_wfov",
        Intrinsics::AZURE_KINECT_WFOV,
        "Azure Kinect wide depth mode as a pinhole, 1024×1024, 120° × 120° (seed 000 §6)",
    ),
];

/// Camera noise models by name.
pub fn noise_preset(name: &str) -> Result<doorsim_render::CameraNoise, String> {
    match name {
        "none" => Ok(doorsim_render::CameraNoise::NONE),
        "kinect_v1" => Ok(doorsim_render::CameraNoise::KINECT_V1),
        other => Err(format!(
            "unknown noise model '{other}' (known: none, kinect_v1)"
        )),
    }
}

/// A validated camera: what it sees through and how often.
#[derive(Debug, Clone)]
pub struct CameraConfig {
    /// Intrinsics.
    pub intrinsics: doorsim_render::Intrinsics,
    /// Time between frames, seconds.
    pub period_s: f64,
    /// Pan and tilt, radians.
    pub pan_tilt_rad: [f64; 2],
    /// Noise model.
    pub noise: doorsim_render::CameraNoise,
    /// Nominal and actual intrinsics and the lens distortion.
    pub calibration: doorsim_render::Calibration,
    /// Exposure control.
    pub exposure: Exposure,
    /// The pan-tilt head.
    pub head: doorsim_render::PanTiltSpec,
    /// The arm's waist angle, radians (heads on a waist).
    pub waist_rad: f64,
    /// A rectified stereo pair: the right camera this far along the optical +x, metres.
    pub stereo_baseline_m: Option<f64>,
    /// Whether the camera gives a colour image (of the left camera of a pair).
    pub colour: bool,
}

/// How a camera sets its exposure.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Exposure {
    /// A fixed gain.
    Fixed(f32),
    /// Automatic exposure (a mean grey level of 0.45), settling over the first frames.
    Auto,
}

impl Exposure {
    /// A fixed gain, if it is a valid one: finite, in (0, 100].
    pub fn fixed(gain: f32) -> Option<Self> {
        (gain.is_finite() && gain > 0.0 && gain <= 100.0).then_some(Self::Fixed(gain))
    }
}

/// Checks a pan or tilt angle in degrees.
pub fn check_head_angle_deg(value: f64) -> Result<(), String> {
    if value.is_finite() && value.abs() <= 360.0 {
        Ok(())
    } else {
        Err(format!("must be a finite angle within ±360°, got {value}"))
    }
}

//! One frame: rendered by the actual camera, given sensor noise, distorted by its lens;
//! the exposure loop between frames.

use crate::config::Exposure;
use doorsim_msgs::Pose2;
use doorsim_render::{
    AutoExposure, Calibration, CameraNoise, Frame, LensRemap, Lighting, RenderError, Renderer,
};
use glam::{DAffine3, DVec3};
use rand_chacha::ChaCha8Rng;

/// A camera's exposure as it runs: a fixed gain or an automatic-exposure loop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ExposureState {
    /// A fixed gain.
    Fixed(f32),
    /// Automatic exposure.
    Auto(AutoExposure),
}

impl ExposureState {
    /// The state a camera with `exposure` starts in.
    pub fn new(exposure: Exposure) -> Self {
        match exposure {
            Exposure::Fixed(g) => Self::Fixed(g),
            Exposure::Auto => Self::Auto(AutoExposure::default()),
        }
    }

    /// The gain of the next frame.
    pub fn gain(&self) -> f32 {
        match self {
            Self::Fixed(g) => *g,
            Self::Auto(ae) => ae.gain,
        }
    }
}

/// A camera's state between frames: exposure, the colour image's noise stream, and the
/// last frame as rendered and as sensed, whose buffers are reused.
#[derive(Debug, Clone)]
pub struct CameraState {
    /// Exposure.
    pub exposure: ExposureState,
    /// For a camera that gives colour, the noise stream of its colour image (apart from
    /// the grey and depth one, which stays the same with colour on or off).
    pub colour_rng: Option<ChaCha8Rng>,
    /// The last frame as rendered, before distortion and noise.
    pub clean: Frame,
    /// The last frame with sensor noise, before the lens remap.
    noisy: Frame,
    /// The last image: distorted and with sensor noise.
    pub image: Frame,
    /// The lens's pixel remap, built at the first frame
    /// ([`doorsim_render::RadialDistortion::apply_remapped`]).
    remap: Option<LensRemap>,
}

impl CameraState {
    /// A camera that has taken no frame yet.
    pub fn new(exposure: Exposure) -> Self {
        Self {
            exposure: ExposureState::new(exposure),
            colour_rng: None,
            clean: Frame::default(),
            noisy: Frame::default(),
            image: Frame::default(),
            remap: None,
        }
    }
}

/// Takes one image with the mesh `renderer` holds: rendered by the actual camera of
/// `calibration` (intrinsics and mount) whose nominal pose is `world_from_optical`, at
/// the current exposure (kept in
/// `state.clean`), given sensor `noise` drawn from `rng`, then distorted by its lens.
/// With `state.colour_rng` the frame has its colour image too, its noise drawn from that
/// stream. Automatic exposure then adjusts for the next frame.
pub fn capture<'s, R: rand::Rng + ?Sized>(
    renderer: &mut Renderer,
    world_from_optical: DAffine3,
    calibration: &Calibration,
    lighting: &Lighting,
    noise: &CameraNoise,
    state: &'s mut CameraState,
    rng: &mut R,
) -> Result<&'s Frame, RenderError> {
    renderer.render_into_with(
        calibration.actual_world_from_optical(world_from_optical),
        &calibration.actual,
        lighting,
        state.exposure.gain(),
        state.colour_rng.is_some(),
        &mut state.clean,
    )?;
    if let ExposureState::Auto(ae) = &mut state.exposure {
        ae.update(&state.clean);
    }
    // Noise first, on the frame as rendered: its depth model (grazing incidence, mixed
    // pixels) reads each pixel's neighbours along the pinhole rays, which the lens remap
    // no longer keeps (a remap that skips a source row made dropout arcs across floors).
    state.noisy.clone_from(&state.clean);
    noise.apply(&mut state.noisy, &calibration.actual, rng);
    if let Some(colour_rng) = &mut state.colour_rng {
        noise.apply_colour(&mut state.noisy, colour_rng);
    }
    calibration.distortion.apply_remapped(
        &state.noisy,
        &calibration.actual,
        &mut state.remap,
        &mut state.image,
    );
    Ok(&state.image)
}

/// `world_from_base` in 3D (z up) for a planar `map_from_base`.
pub fn world_from_base(map_from_base: Pose2) -> DAffine3 {
    DAffine3::from_translation(DVec3::new(map_from_base.x, map_from_base.y, 0.0))
        * DAffine3::from_rotation_z(map_from_base.theta)
}

//! The camera sensor on the live simulation: the physics world extruded into the
//! renderer's 3D scene, frames rendered by the actual (miscalibrated) camera with lens
//! distortion, sensor noise and exposure control, the pan-tilt head as sensor and
//! actuator, and snapshot ground truth. `doorsim-render` knows no physics; this crate is
//! where the two meet.

mod capture;
mod config;
mod live;
mod scene;
mod truth;

pub use capture::{CameraState, ExposureState, capture, world_from_base};
pub use config::{
    CAMERA_PRESETS, CameraConfig, Exposure, check_head_angle_deg, intrinsics_preset, noise_preset,
};
pub use live::{Deliver, LiveCamera, SimCamera, pose3};
pub use scene::{SceneConfig, moving_scene_mesh, scene_mesh, static_scene_mesh};
pub use truth::{
    CameraRequest, CameraTruth, ImagePoint, ImageWriteError, frame_corners, shoot, write_images,
};

//! Headless rendering of the doorsim world for camera sensors: the 2D physics world
//! extruded into 3D (walls, frames with heads, leaves at their angle, lever handles,
//! furniture, floor and ceiling), shaded grey levels and metric depth, through pinhole
//! cameras on a pan-tilt head.
//!
//! Rendering is offscreen with wgpu: on a machine without a GPU the GL backend runs on
//! Mesa llvmpipe through EGL, Vulkan on lavapipe. Nothing here knows about physics: the
//! caller hands over 2D outlines and door entries.

mod camera;
mod device;
mod distortion;
mod exposure;
mod fixtures;
mod frame;
mod furniture;
mod gpu;
mod lighting;
mod noise;
mod projection;
mod scene;
mod thread;

pub use camera::{Intrinsics, PanTilt, PanTiltSpec, WaistMount, camera_from_optical};
pub use distortion::{Calibration, LensRemap, MountError, RadialDistortion};
pub use doorsim_msgs::image::INVALID_DEPTH_M;
pub use exposure::AutoExposure;
pub use fixtures::{Fixtures, PointLight, Stairs, Window};
pub use frame::Frame;
pub use furniture::furnish_office;
pub use gpu::{Backend, RenderError};
pub use lighting::{Lighting, MAX_POINT_LIGHTS};
pub use noise::CameraNoise;
pub use projection::clip_from_optical;
pub use scene::{
    Heights, Material, Materials, Mesh, Part, ShapeKind, Vertex, build_mesh, build_moving_mesh,
    build_static_mesh, luma,
};
pub use thread::Renderer;

//! The robot stack: [`doorsim_msgs::Observations`] in, [`doorsim_msgs::Commands`] (base
//! twist, head and arm targets) out.
//!
//! Each registered [`Pipeline`] builds one [`RobotStack`] from a door estimator and the
//! traversal stage machine. Nothing here knows the simulator (no rapier, wgpu or rerun):
//! the same stack runs in a trial, on a robot's drivers and on a replayed observation log
//! ([`log`], [`replay`]), as copper-rs runs the same tasks everywhere and swaps only
//! sensing and actuation.

mod door_stack;
pub mod log;
mod pipeline;
mod playbot_handle;
mod playbot_stack;
mod python_stack;
pub mod replay;
mod rgbd_stack;
mod sonar_fusion;
mod stack;
mod vdt_stack;

pub use door_stack::DoorStack;
pub use pipeline::{CameraNeeds, Pipeline, Rate, SensorNeeds};
pub use playbot_stack::PlaybotStack;
pub use python_stack::{
    PYTHON_MAX_SPEED_MPS, PYTHON_MAX_YAW_RATE_RADPS, PythonController, PythonStack,
};
pub use rgbd_stack::{RgbdStack, StairsGuard};
pub use stack::{RobotStack, StackConfig, StackStatus};
pub use vdt_stack::VdtStack;

//! ROS 2 bags of trials: each trial as an MCAP file (`ros2` profile, zstd chunks) whose
//! messages are CDR-encoded standard ROS 2 types, so that `ros2 bag`, Foxglove and the
//! `mcap` tools read what doorsim's stack saw and did.
//!
//! [`ros2`] holds the message types and their `ros2msg` definitions, [`cdr`] the wire
//! encoding, [`writer`] the MCAP file and [`observer`] the trial observer that fills it.

pub mod cdr;
pub mod observer;
pub mod ros2;
pub mod writer;

pub use observer::{TrialBagger, bag_path, frames};
pub use writer::{BagError, BagWriter};

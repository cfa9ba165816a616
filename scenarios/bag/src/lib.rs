//! ROS 2 bags of trials: each trial as an MCAP file (`ros2` profile, zstd chunks) whose
//! messages are CDR-encoded standard ROS 2 types, so that `ros2 bag`, Foxglove and the
//! `mcap` tools read what doorsim's stack saw and did.
//!
//! [`ros2`] holds the message types and their `ros2msg` definitions, [`cdr`] the wire
//! encoding, [`writer`] the MCAP file, [`observer`] the trial observer that fills it, [`meta`] what
//! doorsim adds beyond ROS messages and [`reader`] a bag (doorsim's or a robot's) as an
//! observation source for `doorsim replay`.

pub mod cdr;
pub mod meta;
pub mod observer;
pub mod reader;
pub mod ros2;
pub mod writer;

pub use observer::{TrialBagger, bag_path, frames};
pub use reader::{BagReadError, BagSource, Topics};
pub use writer::{BagError, BagWriter};

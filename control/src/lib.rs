//! Controllers for a differential-drive robot passing through doors.
//!
//! Nothing here knows about the simulator: controllers take estimates (poses in named
//! frames, metres and radians) and return [`doorsim_msgs::Twist2`] or
//! [`doorsim_msgs::WheelSpeeds`] commands, so the same code runs on a real base.

mod go_to_pose;
mod kinematics;
mod opening;
mod playbot;
mod sonar_traverser;
mod stages;
mod vdt;

pub use go_to_pose::{GoToPose, GoToPoseGains};
pub use kinematics::{DiffDriveKinematics, WheelRateLimiter};
pub use opening::{HandleBearing, LeafInBase, OpeningGains, Press};
pub use playbot::{
    DoorInOdom, PLAYBOT_TIMEOUTS, PlaybotBehaviour, PlaybotGains, PlaybotInput, PlaybotOutput,
    PlaybotRequest,
};
pub use sonar_traverser::{SonarAdvice, SonarDoorTraverser, SonarTraverserGains, near_door_weight};
pub use stages::{
    DoorView, StageFailure, StageName, StageOutput, StageStatus, StageTimeouts, TrackedTargets,
    TraversalGains, TraversalMachine,
};
pub use vdt::{VDT_TIMEOUTS, VdtBehaviour, VdtGains, VdtInput, VdtOutput, VisionUse};

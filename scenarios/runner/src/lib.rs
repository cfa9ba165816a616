//! The trial runner: a scenario's simulated robot wired to a registered robot stack on
//! an integer-tick schedule, scored step by step; observers (recorders, observation
//! logs) watch without changing anything; snapshots stop a trial at a time.

mod faults;
mod observer;
mod obslog;
mod result;
mod schedule;
mod score;
mod sensors;
pub mod snapshot;
mod trial;

pub use faults::FaultEvent;
pub use observer::{ObserverError, SceneView, TickView, TrialObserver};
pub use obslog::{ObservationLogger, log_path};
pub use result::{
    CENTERING_TOLERANCE_M, CollisionReport, EstimateError, FailureReason, Outcome,
    SAFETY_DISTANCE_M, StageTime, TrialResult,
};
pub use schedule::{Every, steps_until};
pub use score::{Scorer, Verdict};
pub use sensors::{DiffDriveBase, SimArm, SimBase, SimLidar, SimOdometry, SimSonarRing};
pub use trial::{ObserverFactory, Trial, run_trial, run_trial_observed, stack_config};

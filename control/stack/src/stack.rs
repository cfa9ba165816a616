//! The robot-stack interface: observations in, commands out.

use crate::pipeline::{Pipeline, SensorNeeds};
use doorsim_control::{StageName, StageStatus, StageTimeouts, TraversalGains};
use doorsim_msgs::draw::Canvas;
use doorsim_msgs::{Commands, Observations};
use doorsim_perception::DoorEstimate;
use serde::{Deserialize, Serialize};

/// Everything needed to build a stack, so that a log replays through the same one.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StackConfig {
    /// Which registered pipeline.
    pub pipeline: Pipeline,
    /// Seed of the stack's own random stream (RANSAC).
    pub perception_seed: u64,
    /// Whether the base may push the leaf (then it aims for a fully open leaf's passage).
    pub allow_leaf_contact: bool,
    /// Radius of the circle about the base origin that holds the footprint, metres.
    pub robot_radius_m: f64,
    /// Whether the robot has an arm (then closed doors are unlatched and pushed).
    pub has_arm: bool,
    /// Whether the robot has a sonar ring (then the VDT stack fuses the sonar door
    /// traverser in near the door, seed 001 §4). Absent in older log headers: none.
    #[serde(default)]
    pub has_sonar: bool,
    /// The arm's kinematics, when it has one (absent in older log headers).
    #[serde(default)]
    pub arm: Option<doorsim_msgs::ArmSpec>,
    /// Traversal gains.
    pub gains: TraversalGains,
    /// Per-stage timeouts.
    pub timeouts: StageTimeouts,
}

/// Where a stack stands after its latest tick.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct StackStatus {
    /// The traversal stage it is in.
    pub stage: StageName,
    /// Running, done or failed.
    pub status: StageStatus,
    /// The door estimate it acted on, if any.
    pub estimate: Option<DoorEstimate>,
    /// Retries of a failed stage so far (an unlatch that slipped, a leaf still latched
    /// or swung back shut).
    #[serde(default)]
    pub retries: u32,
}

/// A robot stack: the same code on the simulator, on a robot and on a replayed log.
pub trait RobotStack {
    /// Its pipeline name, as in `--pipeline`.
    fn name(&self) -> &'static str;

    /// The sensors it reads, and how often.
    fn sensors(&self) -> SensorNeeds;

    /// One control tick: what to do given what is observed now.
    fn tick(&mut self, observations: &Observations) -> Commands;

    /// Where it stands after the latest tick.
    fn status(&self) -> StackStatus;

    /// Hands what it wants seen in a recording to `canvas` (after [`Self::tick`]).
    fn draw(&self, canvas: &mut dyn Canvas);
}

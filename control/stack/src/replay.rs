//! Replaying a log through a stack, offline.

use crate::log::{LogError, ObservationSource};
use crate::stack::{RobotStack, StackStatus};
use doorsim_msgs::Commands;
use serde::Serialize;

/// One replayed tick.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReplayedTick {
    /// Time of the tick, seconds.
    pub stamp_s: f64,
    /// What the stack answered now.
    pub commands: Commands,
    /// Its stage, status and estimate after the tick.
    pub status: StackStatus,
    /// Whether the commands equal the logged ones bit for bit (those the log holds).
    pub matches_log: bool,
}

/// What a replay found.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReplaySummary {
    /// Ticks replayed.
    pub ticks: u64,
    /// Ticks whose commands differ from the logged ones.
    pub mismatches: u64,
    /// The first tick that differs, if any.
    pub first_mismatch_s: Option<f64>,
    /// The largest difference of the base command from the logged one over all ticks:
    /// forward speed (m/s) and yaw rate (rad/s).
    pub max_base_difference: [f64; 2],
}

/// Runs `stack` on every tick of `source`, handing each replayed tick to `each`.
pub fn replay(
    source: &mut dyn ObservationSource,
    stack: &mut dyn RobotStack,
    mut each: impl FnMut(&ReplayedTick),
) -> Result<ReplaySummary, LogError> {
    let mut summary = ReplaySummary {
        ticks: 0,
        mismatches: 0,
        first_mismatch_s: None,
        max_base_difference: [0.0; 2],
    };
    let logged = source.logged_commands();
    while let Some(record) = source.next_record() {
        let record = record?;
        let commands = stack.tick(&record.observations);
        let tick = ReplayedTick {
            stamp_s: record.observations.stamp_s,
            matches_log: logged.equal(&commands, &record.commands),
            commands,
            status: stack.status(),
        };
        summary.ticks += 1;
        let [dv, dw] = &mut summary.max_base_difference;
        *dv = dv.max((tick.commands.base.v_mps - record.commands.base.v_mps).abs());
        *dw = dw.max((tick.commands.base.omega_radps - record.commands.base.omega_radps).abs());
        if !tick.matches_log {
            summary.mismatches += 1;
            summary.first_mismatch_s.get_or_insert(tick.stamp_s);
        }
        each(&tick);
    }
    Ok(summary)
}

//! Scoring a trial step by step: contacts, clearance, centring, success, stuck, timeout.

use crate::result::{CollisionReport, FailureReason};
use doorsim_msgs::{DoorEntry, Point2, Pose2};
use doorsim_scenario::Task;
use doorsim_sim::{Contact, Sim, SurfaceKind};

/// Clearance is measured while the robot centre is this close to the door plane, metres.
const PASSAGE_HALF_LENGTH_M: f64 = 1.0;
/// A robot that moves less than this in the stuck window is stuck, metres.
const STUCK_DISTANCE_M: f64 = 0.02;

/// How a trial ended, as the scorer saw it.
#[derive(Debug, Clone, PartialEq)]
pub enum Verdict {
    /// Through the door and in the goal region.
    Success,
    /// Failed.
    Failure(FailureReason, Option<CollisionReport>),
}

/// The running score of one trial.
#[derive(Debug, Clone)]
pub struct Scorer {
    task: Task,
    door: DoorEntry,
    door_from_map: Pose2,
    footprint_in_base: Vec<Point2>,
    goal_side: f64,
    /// Length of the true path, metres.
    pub path_length_m: f64,
    /// Smallest footprint-to-frame distance while passing, metres.
    pub min_clearance_m: Option<f64>,
    /// |x − x_centre| where the centre crossed the door plane, metres.
    pub lateral_deviation_m: Option<f64>,
    /// Contacts that began.
    pub contacts: u32,
    stuck_anchor: (f64, Point2),
}

impl Scorer {
    /// Scores `task` through `door` for a robot of `footprint_in_base` starting at `start`.
    pub fn new(
        task: &Task,
        door: &DoorEntry,
        footprint_in_base: Vec<Point2>,
        start: Pose2,
    ) -> Self {
        let door_from_map = door.map_from_door().inverse();
        let goal_in_door = door_from_map.transform_point(task.goal);
        Self {
            task: task.clone(),
            door: door.clone(),
            door_from_map,
            footprint_in_base,
            goal_side: goal_in_door.y.signum(),
            path_length_m: 0.0,
            min_clearance_m: None,
            lateral_deviation_m: None,
            contacts: 0,
            stuck_anchor: (0.0, start.translation()),
        }
    }

    /// Scores the step from `before` to `after` (true `map_from_base`) with the contacts
    /// that began in it; `stack_done` says whether the stack believes it is at the goal.
    pub fn step(
        &mut self,
        sim: &Sim,
        (before, after): (Pose2, Pose2),
        contacts: &[Contact],
        stack_done: bool,
    ) -> Option<Verdict> {
        self.path_length_m += before.translation().distance(after.translation());
        if let Some(v) = self.contacts(contacts) {
            return Some(v);
        }
        self.passage(sim, before, after);
        if self.succeeded(after) {
            return Some(Verdict::Success);
        }
        self.stuck(sim.time_s(), after, stack_done)
    }

    fn contacts(&mut self, contacts: &[Contact]) -> Option<Verdict> {
        for contact in contacts {
            self.contacts += 1;
            let kind = contact.surface.kind;
            if self.task.allow_leaf_contact && kind == SurfaceKind::DoorLeaf {
                continue;
            }
            let report = CollisionReport {
                time_s: contact.time_s,
                point_in_map: contact.point_in_map,
                surface: kind,
                index: contact.surface.index,
            };
            return Some(Verdict::Failure(
                FailureReason::Collision(kind),
                Some(report),
            ));
        }
        None
    }

    /// Clearance near the door plane and the lateral deviation where the centre crosses it.
    fn passage(&mut self, sim: &Sim, before: Pose2, after: Pose2) {
        let before_in_door = self.door_from_map.transform_point(before.translation());
        let after_in_door = self.door_from_map.transform_point(after.translation());
        if after_in_door.y.abs() < PASSAGE_HALF_LENGTH_M {
            let clearance = sim.clearance_to_frame(self.task.door_index);
            self.min_clearance_m = match (self.min_clearance_m, clearance) {
                (Some(a), Some(b)) => Some(a.min(b)),
                (a, b) => a.or(b),
            };
        }
        if self.lateral_deviation_m.is_none()
            && before_in_door.y * after_in_door.y <= 0.0
            && before_in_door.y != after_in_door.y
        {
            let t = before_in_door.y / (before_in_door.y - after_in_door.y);
            let x = before_in_door.x + t * (after_in_door.x - before_in_door.x);
            self.lateral_deviation_m = Some((x - 0.5 * self.door.width()).abs());
        }
    }

    fn succeeded(&self, after: Pose2) -> bool {
        let past_plane = self.footprint_in_base.iter().all(|p| {
            self.door_from_map
                .transform_point(after.transform_point(*p))
                .y
                * self.goal_side
                > 0.0
        });
        past_plane && after.translation().distance(self.task.goal) <= self.task.goal_radius_m
    }

    fn stuck(&mut self, now_s: f64, after: Pose2, stack_done: bool) -> Option<Verdict> {
        if now_s - self.stuck_anchor.0 < self.task.stuck_time_s {
            return None;
        }
        if after.translation().distance(self.stuck_anchor.1) < STUCK_DISTANCE_M {
            let reason = if stack_done {
                FailureReason::GoalMissed
            } else {
                FailureReason::Stuck
            };
            return Some(Verdict::Failure(reason, None));
        }
        self.stuck_anchor = (now_s, after.translation());
        None
    }
}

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
    /// +1 or −1: the side of the door plane (door-frame y) opposite the start.
    far_side: f64,
    /// Whether the robot centre's last crossing of the door plane went to the far side
    /// inside the opening (0 ≤ x ≤ width in the door frame).
    crossed_inside: bool,
    /// Length of the true path, metres.
    pub path_length_m: f64,
    /// Smallest footprint-to-frame distance while passing, metres.
    pub min_clearance_m: Option<f64>,
    /// |x − x_centre| where the centre first crossed the door plane, metres: `x_centre` is
    /// the middle of the clear passage at that moment (jambs or stops to the opened leaf),
    /// not the door's centre, which a partly open leaf narrows to one side.
    pub lateral_deviation_m: Option<f64>,
    /// Contacts that began.
    pub contacts: u32,
    /// Whether the centre has crossed the door plane inside the opening, away from the start.
    pub passed_door: bool,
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
        let start_in_door = door_from_map.transform_point(start.translation());
        Self {
            task: task.clone(),
            door: door.clone(),
            door_from_map,
            footprint_in_base,
            far_side: if start_in_door.y > 0.0 { -1.0 } else { 1.0 },
            crossed_inside: false,
            path_length_m: 0.0,
            min_clearance_m: None,
            lateral_deviation_m: None,
            contacts: 0,
            passed_door: false,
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

    /// Canonical x of the middle of the clear passage now (between the jambs or stops and
    /// the opened leaf), metres; the opening's middle when nothing is clear. A robot that
    /// may push the leaf moves it as it passes, so there the frame's opening (stop to
    /// stop) is the passage.
    fn passage_centre_x(&self, sim: &Sim) -> f64 {
        let [lo, hi] = if self.task.allow_leaf_contact {
            self.door.outside_edges_x()
        } else {
            let angle = sim
                .door_truth(self.task.door_index)
                .map_or(0.0, |d| d.opening_angle_rad);
            self.door.clear_passage_x(angle)
        };
        if hi > lo {
            0.5 * (lo + hi)
        } else {
            0.5 * self.door.width()
        }
    }

    /// Clearance near the door plane, the lateral deviation where the centre crosses it and
    /// whether that crossing went through the opening.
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
        let side = |p: Point2| p.y * self.far_side > 0.0;
        if side(before_in_door) == side(after_in_door) {
            return;
        }
        let t = before_in_door.y / (before_in_door.y - after_in_door.y);
        let x = before_in_door.x + t * (after_in_door.x - before_in_door.x);
        self.crossed_inside = side(after_in_door) && (0.0..=self.door.width()).contains(&x);
        self.passed_door |= self.crossed_inside;
        if self.lateral_deviation_m.is_none() {
            self.lateral_deviation_m = Some((x - self.passage_centre_x(sim)).abs());
        }
    }

    /// Through the door — the centre crossed its plane inside the opening and the whole
    /// footprint is beyond it — and in the goal region.
    fn succeeded(&self, after: Pose2) -> bool {
        let beyond = self.footprint_in_base.iter().all(|p| {
            self.door_from_map
                .transform_point(after.transform_point(*p))
                .y
                * self.far_side
                > 0.0
        });
        self.crossed_inside
            && beyond
            && after.translation().distance(self.task.goal) <= self.task.goal_radius_m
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

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use doorsim_msgs::{DoorGeometry, OpeningDirection};
    use doorsim_sim::{DoorDynamics, DoorSpec, Footprint, RobotSpec, WallSpec, WorldSpec};

    /// A 0.9 m door from (0, 0) to (0.9, 0) in a wall along the x axis; the robot is a
    /// 0.3 m disc.
    fn door() -> DoorEntry {
        DoorEntry {
            id: "d".into(),
            hinge: Point2::new(0.0, 0.0),
            lock: Point2::new(0.9, 0.0),
            direction: OpeningDirection::Left,
            geometry: DoorGeometry {
                width_inside: 0.86,
                width_outside: 0.82,
                hinge_offset: 0.01,
                depth_inside: 0.0,
                depth_outside: 0.03,
                leaf_thickness: 0.04,
                jamb_width: 0.05,
                casing_width: 0.0,
                casing_thickness: 0.0,
                frame_wall_gap: 0.0,
                handle_offset: 0.06,
                handle_height: 1.05,
            },
        }
    }

    fn sim() -> Sim {
        let world = WorldSpec {
            walls: vec![WallSpec {
                points: vec![Point2::new(-3.0, 0.0), Point2::new(4.0, 0.0)],
                thickness_m: 0.1,
                closed: false,
            }],
            doors: vec![DoorSpec {
                entry: door(),
                dynamics: DoorDynamics {
                    leaf_mass_kg: 20.0,
                    hinge_damping_nms_per_rad: 0.0,
                    hinge_friction_nm: 0.0,
                    closer_stiffness_nm_per_rad: 0.0,
                    max_opening_deg: 100.0,
                    has_latch: true,
                    handle: Default::default(),
                },
                opening_angle_rad: 90f64.to_radians(),
                latched: false,
            }],
            obstacles: vec![],
        };
        let robot = RobotSpec {
            footprint: Footprint::Circle { radius_m: 0.3 },
            mass_kg: 50.0,
            track_m: 0.5,
            max_wheel_speed_mps: 0.6,
            max_wheel_accel_mps2: 1.0,
            traction: 0.8,
        };
        Sim::new(&world, &robot, Pose2::new(0.45, 2.0, 0.0), 0.01).unwrap()
    }

    fn task(goal: Point2) -> Task {
        Task {
            door_index: 0,
            goal,
            goal_radius_m: 0.4,
            allow_leaf_contact: false,
            stuck_time_s: 100.0,
            stage_timeouts_s: Default::default(),
        }
    }

    fn footprint() -> Vec<Point2> {
        (0..16)
            .map(|i| Point2::from_angle(f64::from(i) * std::f64::consts::TAU / 16.0).scale(0.3))
            .collect()
    }

    /// Scores a straight path through `points` (true robot positions) step by step.
    fn score(goal: Point2, points: &[Point2]) -> (Option<Verdict>, Scorer) {
        let sim = sim();
        let pose = |p: Point2| Pose2::new(p.x, p.y, 0.0);
        let mut scorer = Scorer::new(&task(goal), &door(), footprint(), pose(points[0]));
        let verdict = points
            .windows(2)
            .find_map(|w| scorer.step(&sim, (pose(w[0]), pose(w[1])), &[], false));
        (verdict, scorer)
    }

    fn line(from: Point2, to: Point2, steps: usize) -> Vec<Point2> {
        (0..=steps)
            .map(|i| from + (to - from).scale(i as f64 / steps as f64))
            .collect()
    }

    #[test]
    fn passing_through_the_opening_to_the_goal_is_a_success() {
        let path = line(Point2::new(0.45, 2.0), Point2::new(0.45, -2.0), 400);
        let (verdict, scorer) = score(Point2::new(0.45, -2.0), &path);
        assert_eq!(verdict, Some(Verdict::Success));
        assert!(scorer.passed_door);
    }

    #[test]
    fn regression_deviation_was_measured_from_the_door_centre_not_the_clear_passage() {
        // The leaf open at 90° takes its thickness off the hinge side of the passage.
        let [lo, hi] = door().clear_passage_x(90f64.to_radians());
        let middle = 0.5 * (lo + hi);
        let x_in_map = |x: f64| door().to_map(Point2::new(x, 0.0)).x;
        let through = |x: f64| {
            let p = line(
                Point2::new(x_in_map(x), 2.0),
                Point2::new(x_in_map(x), -2.0),
                400,
            );
            score(Point2::new(x_in_map(x), -2.0), &p).1
        };
        assert!(through(middle).lateral_deviation_m.unwrap() < 1e-6);
        let at_door_centre = through(0.5 * door().width()).lateral_deviation_m.unwrap();
        assert!((at_door_centre - (middle - 0.5 * door().width()).abs()).abs() < 1e-6);
        assert!(at_door_centre > 0.005, "{at_door_centre}");
    }

    #[test]
    fn regression_goal_on_the_start_side_is_never_a_success() {
        let goal = Point2::new(2.0, 2.0);
        let path = line(Point2::new(0.45, 2.0), goal, 200);
        let (verdict, scorer) = score(goal, &path);
        assert_eq!(verdict, None);
        assert!(!scorer.passed_door);
    }

    #[test]
    fn crossing_the_plane_outside_the_opening_is_not_passing_the_door() {
        // Around the end of the wall (x = 5), not through the door.
        let mut path = line(Point2::new(0.45, 2.0), Point2::new(5.0, 2.0), 100);
        path.extend(line(Point2::new(5.0, 2.0), Point2::new(5.0, -2.0), 100));
        let goal = Point2::new(5.0, -2.0);
        let (verdict, scorer) = score(goal, &path);
        assert_eq!(verdict, None);
        assert!(!scorer.passed_door);
    }

    #[test]
    fn going_back_through_the_door_undoes_the_passage() {
        let mut path = line(Point2::new(0.45, 2.0), Point2::new(0.45, -0.5), 100);
        path.extend(line(Point2::new(0.45, -0.5), Point2::new(5.0, 3.0), 100));
        path.extend(line(Point2::new(5.0, 3.0), Point2::new(5.0, -1.0), 100));
        let (verdict, _) = score(Point2::new(5.0, -1.0), &path);
        assert_eq!(verdict, None);
    }
}

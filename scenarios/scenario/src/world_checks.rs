//! Whole-world checks that no single section can make: doors that overlap, starts and
//! goals outside every room or inside a wall, and a push task on a door that swings
//! towards the robot. Each refusal names the field; the last is a warning.

use crate::error::InputError;
use crate::faults::Faults;
use crate::scenario::DoorTemplate;
use crate::schema::ScenarioFile;
use doorsim_msgs::{DoorEntry, Point2, Pose2};
use doorsim_sim::WallSpec;

/// Depth of a door's frame footprint either side of its baseline for the overlap test,
/// metres (a frame with its stops and casings is about a wall thick).
const FRAME_HALF_DEPTH_M: f64 = 0.1;

/// Refuses doors whose frames overlap, and a goal outside every room or inside a wall.
pub(crate) fn check_world(
    o: &str,
    file: &ScenarioFile,
    doors: &[DoorTemplate],
    walls: &[WallSpec],
) -> Result<(), InputError> {
    for (j, b) in doors.iter().enumerate() {
        for (i, a) in doors.iter().enumerate().take(j) {
            if rectangles_overlap(&frame_footprint(a), &frame_footprint(b)) {
                return Err(InputError::field(
                    o,
                    &format!("doors[{j}]"),
                    format!(
                        "door '{}' overlaps door '{}' (doors[{i}]): their frames share wall; move one along its wall",
                        b.entry.id, a.entry.id
                    ),
                ));
            }
        }
    }
    let goal = file.task.goal;
    if let Some(message) = outside_rooms(file, goal).or_else(|| inside_wall(walls, goal)) {
        return Err(InputError::field(o, "task.goal", message));
    }
    for start in start_corners(file) {
        if let Some(message) = outside_rooms(file, start) {
            return Err(InputError::field(o, "robot", format!("start {message}")));
        }
    }
    Ok(())
}

/// Refuses a person whose walk (for any start) leaves every room or ends in a wall.
pub(crate) fn check_person(
    o: &str,
    file: &ScenarioFile,
    walls: &[WallSpec],
    faults: &Faults,
    door: &DoorEntry,
) -> Result<(), InputError> {
    for start in start_corners(file) {
        let start = Pose2::from_parts(start, 0.0);
        for p in faults.person_path_points(door, start) {
            if let Some(message) = outside_rooms(file, p).or_else(|| inside_wall(walls, p)) {
                return Err(InputError::field(
                    o,
                    "faults.person",
                    format!("the person's path at {message}: lower wait_m or depth_m"),
                ));
            }
        }
    }
    Ok(())
}

/// Warnings: settings that validate but cannot do what they seem to ask.
pub(crate) fn warnings(o: &str, file: &ScenarioFile, door: &DoorTemplate) -> Vec<InputError> {
    let towards = start_corners(file).any(|p| door.entry.from_map(p).y > 0.0);
    if file.task.allow_leaf_contact && towards {
        vec![InputError::field(
            o,
            "task.allow_leaf_contact",
            format!(
                "door '{}' swings towards the robot's start: a push cannot open it, so a closed or ajar leaf ends the trial as `stuck`",
                door.entry.id
            ),
        )]
    } else {
        Vec::new()
    }
}

/// The corners of the start distribution's (x, y) support.
pub(crate) fn start_corners(file: &ScenarioFile) -> impl Iterator<Item = Point2> + '_ {
    let ys = file.robot.y_m.support_points();
    file.robot
        .x_m
        .support_points()
        .into_iter()
        .flat_map(move |x| ys.clone().into_iter().map(move |y| Point2::new(x, y)))
}

/// Why `p` lies in no room, when the file has rooms.
fn outside_rooms(file: &ScenarioFile, p: Point2) -> Option<String> {
    let inside = |r: &crate::schema::RoomFile| {
        let half = 0.5 * r.wall_thickness_m;
        (r.min.x + half..=r.max.x - half).contains(&p.x)
            && (r.min.y + half..=r.max.y - half).contains(&p.y)
    };
    (!file.rooms.is_empty() && !file.rooms.iter().any(inside)).then(|| {
        format!(
            "({:.3} m, {:.3} m) lies outside every room (inside their walls)",
            p.x, p.y
        )
    })
}

/// Why `p` lies inside a wall.
fn inside_wall(walls: &[WallSpec], p: Point2) -> Option<String> {
    walls.iter().enumerate().find_map(|(i, w)| {
        let n = w.points.len();
        let segments = if w.closed { n } else { n.saturating_sub(1) };
        (0..segments)
            .any(|k| {
                distance_to_segment(p, w.points[k], w.points[(k + 1) % n]) < 0.5 * w.thickness_m
            })
            .then(|| format!("({:.3} m, {:.3} m) lies inside wall {i}", p.x, p.y))
    })
}

fn distance_to_segment(p: Point2, a: Point2, b: Point2) -> f64 {
    let ab = b - a;
    let length_sq = ab.dot(ab);
    let t = if length_sq > 0.0 {
        ((p - a).dot(ab) / length_sq).clamp(0.0, 1.0)
    } else {
        0.0
    };
    p.distance(a + ab.scale(t))
}

/// The door's frame footprint in the map: hinge jamb to lock jamb along the baseline,
/// [`FRAME_HALF_DEPTH_M`] either side; corners counter-clockwise.
fn frame_footprint(door: &DoorTemplate) -> [Point2; 4] {
    let e = &door.entry;
    let (along, across) = (e.axis(), e.axis().perp());
    let jamb = e.geometry.jamb_width + e.geometry.casing_width;
    let (start, end) = (e.hinge - along.scale(jamb), e.lock + along.scale(jamb));
    let d = across.scale(FRAME_HALF_DEPTH_M);
    [start - d, end - d, end + d, start + d]
}

/// Whether two convex quadrilaterals overlap (separating-axis test on their edge normals);
/// touching edges do not count.
fn rectangles_overlap(a: &[Point2; 4], b: &[Point2; 4]) -> bool {
    let axes = a
        .iter()
        .zip(a.iter().cycle().skip(1))
        .chain(b.iter().zip(b.iter().cycle().skip(1)))
        .map(|(p, q)| (*q - *p).perp());
    let project = |poly: &[Point2; 4], axis: Point2| {
        poly.iter()
            .map(|p| p.dot(axis))
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
                (lo.min(v), hi.max(v))
            })
    };
    for axis in axes {
        let ((a_lo, a_hi), (b_lo, b_hi)) = (project(a, axis), project(b, axis));
        if a_hi <= b_lo + 1e-9 || b_hi <= a_lo + 1e-9 {
            return false;
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square(x: f64, y: f64) -> [Point2; 4] {
        [
            Point2::new(x, y),
            Point2::new(x + 1.0, y),
            Point2::new(x + 1.0, y + 1.0),
            Point2::new(x, y + 1.0),
        ]
    }

    #[test]
    fn separating_axes_tell_overlap_from_touching_and_apart() {
        assert!(rectangles_overlap(&square(0.0, 0.0), &square(0.5, 0.5)));
        assert!(!rectangles_overlap(&square(0.0, 0.0), &square(1.0, 0.0)));
        assert!(!rectangles_overlap(&square(0.0, 0.0), &square(3.0, 0.2)));
    }

    #[test]
    fn distance_to_a_segment_uses_its_ends_beyond_them() {
        let (a, b) = (Point2::new(0.0, 0.0), Point2::new(2.0, 0.0));
        assert!((distance_to_segment(Point2::new(1.0, 0.5), a, b) - 0.5).abs() < 1e-12);
        assert!((distance_to_segment(Point2::new(3.0, 0.0), a, b) - 1.0).abs() < 1e-12);
    }
}

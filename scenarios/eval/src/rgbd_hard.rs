//! The hard cases seed 003 names, each its own row of `doorsim eval rgbd`, whatever the
//! result: two doors separated by a pillar, a corridor whose end looks as straight as a
//! closed door, and double doors (§4: "the only two exceptions for doors are double doors
//! and sliding doors, which will be treated in future works"). Frames are rendered as in
//! [`crate::rgbd`] (a Kinect v1 0.45 m up, its noise model on, seen square on) and are a
//! pure function of (seed, case, index). A fourth row is the view the main table avoids:
//! a semi-open leaf hidden behind its own wall.

use crate::rgbd::{
    RenderedFrame, RgbdEvalError, Scene, door_spec, recessed_door, render_each, render_scene,
    sensor_mount, uniform, walls_about,
};
use doorsim_msgs::Point2;
use doorsim_perception::rgbd::{Landmark, RgbdConfig, recognise_depth};
use doorsim_render::{Backend, Frame, Renderer};
use doorsim_sim::{WallSpec, WorldSpec};
use glam::DVec3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;
use std::fmt::Write as _;

/// A hard case.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum HardCase {
    /// Two open doors 0.75–0.90 m wide with a 0.25–0.40 m pillar between them; the camera
    /// faces the first one. Right: the first door, open, at its centroid.
    TwoDoorsAndPillar,
    /// A corridor 1.0–1.2 m wide ending in a wall 2.5–3.5 m ahead: the end's two creases are
    /// a door's width apart in one upright plane. Right: no landmark.
    StraightCorridor,
    /// Closed double doors, 1.40–1.80 m between the outer jambs (each leaf's frame has its
    /// lock-side jamb, so a 10 cm mullion stands between the leaves). Right: a closed door
    /// at the middle.
    DoubleDoors,
    /// A semi-open door 0.75–1.0 m wide, its leaf swung away 50–60°, seen at 45° from the
    /// hinge side: the leaf lies behind the hinge side's wall, out of view (the main table
    /// takes such views from the lock side). Right: a semi-open door.
    HiddenLeaf,
}

impl HardCase {
    /// Every case, in report order.
    pub const ALL: [HardCase; 4] = [
        HardCase::TwoDoorsAndPillar,
        HardCase::StraightCorridor,
        HardCase::DoubleDoors,
        HardCase::HiddenLeaf,
    ];

    /// The row's name.
    pub fn name(self) -> &'static str {
        match self {
            HardCase::TwoDoorsAndPillar => "two doors and a pillar",
            HardCase::StraightCorridor => "straight corridor",
            HardCase::DoubleDoors => "double doors (closed)",
            HardCase::HiddenLeaf => "semi-open leaf hidden behind its wall (45°, hinge side)",
        }
    }

    /// The right answer.
    pub fn expected(self) -> Option<Landmark> {
        match self {
            HardCase::TwoDoorsAndPillar => Some(Landmark::OpenDoor),
            HardCase::StraightCorridor => None,
            HardCase::DoubleDoors => Some(Landmark::ClosedDoor),
            HardCase::HiddenLeaf => Some(Landmark::SemiOpenDoor),
        }
    }

    /// The viewing angle, degrees.
    pub fn angle_deg(self) -> u32 {
        match self {
            HardCase::HiddenLeaf => 45,
            _ => 0,
        }
    }
}

/// One recognised hard-case frame.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct HardFrame {
    /// The case.
    pub case: HardCase,
    /// Index within the case.
    pub index: usize,
    /// What the recogniser answered.
    pub predicted: Option<Landmark>,
    /// Its centroid's distance from the right one on the floor plane, metres, when it
    /// answered a door and there is one.
    pub centroid_error_m: Option<f64>,
}

/// Two open doors and a pillar, the first door's centroid.
fn two_doors<R: rand::Rng>(rng: &mut R) -> Scene {
    let width = uniform(rng, [0.75, 0.90]);
    let pillar = uniform(rng, [0.25, 0.40]);
    let recess = uniform(rng, [0.10, 0.15]);
    let first = recessed_door(width, recess);
    let mut second = recessed_door(width, recess);
    let shift = Point2::new(width + pillar, 0.0);
    second.hinge = second.hinge + shift;
    second.lock = second.lock + shift;
    second.id = "second".into();
    let y_in = first.geometry.frame_inside_y();
    let walls = walls_about(&first);
    let leaf_deg = uniform(rng, [85.0, 100.0]);
    let doors = vec![
        door_spec(first, leaf_deg),
        door_spec(second, uniform(rng, [85.0, 100.0])),
    ];
    Scene {
        world: WorldSpec {
            walls: wider(walls, 2.0 * width + pillar),
            doors,
            obstacles: Vec::new(),
        },
        stairs: None,
        centroid: DVec3::new(0.5 * width, y_in, 0.0),
        towards_robot: 1.0,
        clutter: false,
        distance_m: [1.2, 1.8],
        size_m: width,
        leaf_deg,
        semi_open: false,
        camera_side: None,
    }
}

/// `walls` (from `walls_about` a door at the origin) stretched to span `span_m` of doors.
fn wider(mut walls: Vec<WallSpec>, span_m: f64) -> Vec<WallSpec> {
    for wall in &mut walls {
        for p in &mut wall.points {
            if p.x > 0.0 {
                p.x = span_m + 3.0;
            }
        }
    }
    walls
}

/// A corridor along +y ending in a wall at y = 0; the camera 2.5–3.5 m up it.
fn corridor<R: rand::Rng>(rng: &mut R) -> Scene {
    let half = 0.5 * uniform(rng, [1.0, 1.2]);
    let wall = |points: Vec<Point2>| WallSpec {
        points,
        thickness_m: 0.15,
        closed: false,
    };
    let walls = vec![
        wall(vec![
            Point2::new(-half - 0.075, 0.0),
            Point2::new(half + 0.075, 0.0),
        ]),
        wall(vec![Point2::new(-half, 0.0), Point2::new(-half, 5.0)]),
        wall(vec![Point2::new(half, 0.0), Point2::new(half, 5.0)]),
    ];
    Scene {
        world: WorldSpec {
            walls,
            doors: Vec::new(),
            obstacles: Vec::new(),
        },
        stairs: None,
        centroid: DVec3::new(0.0, 0.075, 0.0),
        towards_robot: 1.0,
        clutter: false,
        distance_m: [2.5, 3.5],
        size_m: 2.0 * half,
        leaf_deg: 0.0,
        semi_open: false,
        camera_side: None,
    }
}

/// Closed double doors: two leaves hinged at the outer jambs, meeting in the middle.
fn double_doors<R: rand::Rng>(rng: &mut R) -> Scene {
    let leaf = 0.5 * uniform(rng, [1.40, 1.80]);
    let recess = uniform(rng, [0.10, 0.15]);
    let left = recessed_door(leaf, recess);
    let mut right = recessed_door(leaf, recess);
    // Hinged at the far end, its lock towards the middle, swinging the same way.
    right.hinge = Point2::new(2.0 * leaf, 0.0);
    right.lock = Point2::new(leaf, 0.0);
    right.direction = doorsim_msgs::OpeningDirection::Right;
    right.id = "right".into();
    let y_in = left.geometry.frame_inside_y();
    let walls = wider(walls_about(&left), 2.0 * leaf);
    Scene {
        world: WorldSpec {
            walls,
            doors: vec![door_spec(left, 0.0), door_spec(right, 0.0)],
            obstacles: Vec::new(),
        },
        stairs: None,
        centroid: DVec3::new(leaf, y_in, 0.0),
        towards_robot: 1.0,
        clutter: false,
        distance_m: [1.2, 1.8],
        size_m: 2.0 * leaf,
        leaf_deg: 0.0,
        semi_open: false,
        camera_side: None,
    }
}

fn scene(case: HardCase, rng: &mut ChaCha8Rng) -> Scene {
    match case {
        HardCase::TwoDoorsAndPillar => two_doors(rng),
        HardCase::StraightCorridor => corridor(rng),
        HardCase::DoubleDoors => double_doors(rng),
        HardCase::HiddenLeaf => hidden_leaf(rng),
    }
}

/// A semi-open door with its leaf swung away 50–60°, to be seen from the hinge side.
fn hidden_leaf<R: rand::Rng>(rng: &mut R) -> Scene {
    let width = uniform(rng, [0.75, 1.0]);
    let door = recessed_door(width, uniform(rng, [0.10, 0.15]));
    let leaf_deg = uniform(rng, [50.0, 60.0]);
    let y_in = door.geometry.frame_inside_y();
    Scene {
        world: WorldSpec {
            walls: walls_about(&door),
            doors: vec![door_spec(door, leaf_deg)],
            obstacles: Vec::new(),
        },
        stairs: None,
        centroid: DVec3::new(0.5 * width, y_in, 0.0),
        towards_robot: 1.0,
        clutter: false,
        distance_m: [1.2, 1.8],
        size_m: width,
        leaf_deg,
        semi_open: true,
        // The hinge (x = 0) side.
        camera_side: Some(-1.0),
    }
}

fn frame_rng(seed: u64, case: HardCase, index: usize) -> ChaCha8Rng {
    let k = HardCase::ALL.iter().position(|c| *c == case).unwrap_or(0) as u64;
    ChaCha8Rng::seed_from_u64(
        seed ^ 0x4A4D ^ ((k + 1) << 52) ^ (index as u64).wrapping_mul(0x9E37_79B9),
    )
}

/// Renders frame `index` of `case` at its viewing angle.
pub fn render_hard_frame(
    seed: u64,
    (case, index): (HardCase, usize),
    renderer: &mut Renderer,
    frame: &mut Frame,
) -> Result<RenderedFrame, RgbdEvalError> {
    let mut rng = frame_rng(seed, case, index);
    let s = scene(case, &mut rng);
    render_scene(s, case.angle_deg(), &mut rng, renderer, frame)
}

fn one_frame(
    seed: u64,
    job: (HardCase, usize),
    renderer: &mut Renderer,
    frame: &mut Frame,
    config: &RgbdConfig,
) -> Result<HardFrame, RgbdEvalError> {
    let rendered = render_hard_frame(seed, job, renderer, frame)?;
    let r = recognise_depth(&rendered.depth, &sensor_mount(), config).recognition;
    let (case, index) = job;
    let door_answer = r.landmark.is_some_and(|l| l != Landmark::Stairs);
    let centroid_error_m = match (case.expected(), r.centroid_m) {
        (Some(_), Some(c)) if door_answer => {
            let t = rendered.centroid_truth_m;
            Some((c[0] - t[0]).hypot(c[1] - t[1]))
        }
        _ => None,
    };
    Ok(HardFrame {
        case,
        index,
        predicted: r.landmark,
        centroid_error_m,
    })
}

/// `frames` frames of each hard case on the current rayon pool, in (case, index) order.
pub fn evaluate_hard(
    frames: usize,
    seed: u64,
    config: &RgbdConfig,
    backend: Backend,
    progress: impl Fn() + Sync,
) -> Result<Vec<HardFrame>, RgbdEvalError> {
    let jobs: Vec<(HardCase, usize)> = HardCase::ALL
        .iter()
        .flat_map(|&c| (0..frames).map(move |i| (c, i)))
        .collect();
    render_each(jobs, backend, progress, |job, renderer, frame| {
        one_frame(seed, job, renderer, frame, config)
    })
}

/// One hard case's tally.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct HardRow {
    /// The case.
    pub case: HardCase,
    /// Frames.
    pub frames: u64,
    /// Answers: none, open, semi-open, closed, stairs.
    pub answers: [u64; 5],
    /// Frames answered right.
    pub right: u64,
    /// Mean centroid error of the door answers, metres.
    pub centroid_error_mean_m: Option<f64>,
}

/// The rows, one per case.
pub fn hard_report(results: &[HardFrame]) -> Vec<HardRow> {
    HardCase::ALL
        .iter()
        .map(|&case| {
            let mine: Vec<&HardFrame> = results.iter().filter(|r| r.case == case).collect();
            let mut answers = [0u64; 5];
            for r in &mine {
                let slot = r
                    .predicted
                    .and_then(|l| Landmark::ALL.iter().position(|x| *x == l))
                    .map_or(0, |k| k + 1);
                answers[slot] += 1;
            }
            let errors: Vec<f64> = mine.iter().filter_map(|r| r.centroid_error_m).collect();
            HardRow {
                case,
                frames: mine.len() as u64,
                answers,
                right: mine
                    .iter()
                    .filter(|r| r.predicted == case.expected())
                    .count() as u64,
                centroid_error_mean_m: (!errors.is_empty())
                    .then(|| errors.iter().sum::<f64>() / errors.len() as f64),
            }
        })
        .collect()
}

/// The rows as a Markdown section.
pub fn hard_markdown(rows: &[HardRow]) -> String {
    let mut out = String::from(
        "\n## Hard cases (seed 003 names them; not in its tables)\n\n\
         | case | right answer | frames | none | open | semi-open | closed | stairs | right (%) | centroid error of door answers (m) |\n\
         |---|---|---|---|---|---|---|---|---|---|\n",
    );
    for r in rows {
        let right = r.case.expected().map_or("none", Landmark::name);
        let pct = if r.frames == 0 {
            "—".to_string()
        } else {
            format!("{:.1}", 100.0 * r.right as f64 / r.frames as f64)
        };
        let err = r
            .centroid_error_mean_m
            .map_or("—".to_string(), |e| format!("{e:.3}"));
        let a = r.answers;
        let _ = writeln!(
            out,
            "| {} | {right} | {} | {} | {} | {} | {} | {} | {pct} | {err} |",
            r.case.name(),
            r.frames,
            a[0],
            a[1],
            a[2],
            a[3],
            a[4]
        );
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_hard_row_counts_each_answer_and_the_right_ones() {
        let frame = |predicted, err| HardFrame {
            case: HardCase::StraightCorridor,
            index: 0,
            predicted,
            centroid_error_m: err,
        };
        let rows = hard_report(&[
            frame(None, None),
            frame(Some(Landmark::ClosedDoor), None),
            frame(None, None),
        ]);
        let corridor = &rows[1];
        assert_eq!(corridor.answers, [2, 0, 0, 1, 0]);
        assert_eq!(corridor.right, 2);
        assert!(
            hard_markdown(&rows)
                .contains("| straight corridor | none | 3 | 2 | 0 | 0 | 1 | 0 | 66.7 |")
        );
    }
}

//! Seed 003 §4 in the simulator: frames of doors (open, semi-open, closed) and stairs seen
//! by a Kinect-v1-like depth camera 0.45 m up on a TurtleBot-2-like robot, at 0° and 45°
//! to the landmark, recognised by [`doorsim_perception::rgbd`], tallied as the paper's
//! Tables 2–5 with its figures beside ours.
//!
//! Each frame is a pure function of (seed, class, angle, index): doors 0.60–1.15 m wide
//! whose leaf stands 0.10–0.15 m behind the wall's face (§4: "between 0.10 m up to 0.15 m
//! in depth"), 2.1 m high, closed (0°), semi-open (25–60°, swung away from the robot) or
//! open (85–100°); stairs of 0.2 m rise and 0.3 m run, 0.8–1.8 m wide; the landmark's
//! centre 1.2–1.8 m ahead (Table 3's distances), the camera turned ±3° and shifted ±5 cm;
//! in a third of the frames a chair or a person stands beside the landmark; the Kinect
//! noise model on.

use doorsim_camera::SceneConfig;
use doorsim_msgs::image::DepthImage;
use doorsim_msgs::{DoorEntry, DoorGeometry, OpeningDirection, Point2, Pose2};
use doorsim_perception::rgbd::recognise_depth;
pub use doorsim_perception::rgbd::{Landmark, NarrowDownFilter, RgbdConfig};
use doorsim_render::{Backend, CameraNoise, Fixtures, Frame, Intrinsics, Renderer, Stairs};
use doorsim_sim::{
    DoorDynamics, DoorSpec, Footprint, ObstacleShape, ObstacleSpec, RobotSpec, Sim, WallSpec,
    WorldSpec,
};
use glam::{DAffine3, DVec3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;

/// The depth camera's height above the floor, metres (a TurtleBot 2's Kinect).
pub const CAMERA_HEIGHT_M: f64 = 0.45;
/// The viewing angles of §4, degrees.
pub const ANGLES_DEG: [u32; 2] = [0, 45];

/// One recognised frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FrameResult {
    /// What the scene holds.
    pub truth: Landmark,
    /// The viewing angle, degrees.
    pub angle_deg: u32,
    /// Index within its class and angle.
    pub index: usize,
    /// Whether a chair or a person stood beside the landmark.
    pub clutter: bool,
    /// What the recogniser answered.
    pub predicted: Option<Landmark>,
    /// The landmark's true centroid, levelled sensor frame (x, z), metres.
    pub centroid_truth_m: [f64; 2],
    /// The recogniser's, if any.
    pub centroid_m: Option<[f64; 2]>,
    /// What the scene held.
    #[serde(default)]
    pub scene: SceneFacts,
}

/// Why the evaluation could not run.
#[derive(Debug, thiserror::Error)]
pub enum RgbdEvalError {
    /// A scene could not be built.
    #[error("scene {0}")]
    Scene(String),
    /// No renderer.
    #[error("depth camera: {0}")]
    Render(String),
}

pub(crate) fn uniform<R: Rng>(rng: &mut R, [lo, hi]: [f64; 2]) -> f64 {
    if hi > lo {
        rng.random_range(lo..hi)
    } else {
        lo
    }
}

/// A door `width_m` wide whose leaf stands `recess_m` behind the wall's inside face (+y, the
/// robot's side), its hinge at the origin and lock along +x; it swings open away from the
/// robot (towards −y).
pub(crate) fn recessed_door(width_m: f64, recess_m: f64) -> DoorEntry {
    let leaf = width_m - 0.008;
    DoorEntry {
        id: "seed003".into(),
        hinge: Point2::ZERO,
        lock: Point2::new(width_m, 0.0),
        direction: OpeningDirection::Left,
        geometry: DoorGeometry {
            width_inside: leaf,
            width_outside: leaf - 0.04,
            hinge_offset: 0.004,
            // A leaf swinging this way lies on the +y side of its baseline (y from 0 to
            // its thickness), so the frame's inside face is a thickness further out.
            depth_inside: recess_m + 0.045,
            depth_outside: 0.0,
            leaf_thickness: 0.045,
            jamb_width: 0.05,
            casing_width: 0.0,
            casing_thickness: 0.0,
            frame_wall_gap: 0.0,
            handle_offset: 0.06,
            handle_height: 1.05,
        },
    }
}

/// `door` in the world, its leaf opened `angle_deg` (latched when closed), no closer.
pub(crate) fn door_spec(door: DoorEntry, angle_deg: f64) -> DoorSpec {
    DoorSpec {
        entry: door,
        dynamics: DoorDynamics {
            leaf_mass_kg: 25.0,
            hinge_damping_nms_per_rad: 0.0,
            hinge_friction_nm: 0.0,
            closer_stiffness_nm_per_rad: 0.0,
            max_opening_deg: 110.0,
            has_latch: true,
            handle: Default::default(),
        },
        opening_angle_rad: angle_deg.to_radians(),
        latched: angle_deg == 0.0,
    }
}

/// The door's wall (its thickness the frame's) and a closed room 3 m about it.
pub(crate) fn walls_about(door: &DoorEntry) -> Vec<WallSpec> {
    let g = &door.geometry;
    let (y_in, y_out) = (g.frame_inside_y(), g.frame_outside_y());
    let v = 0.5 * (y_in + y_out);
    let w = door.width();
    vec![
        WallSpec {
            points: vec![Point2::new(-3.0, v), Point2::new(w + 3.0, v)],
            thickness_m: y_in - y_out,
            closed: false,
        },
        WallSpec {
            points: vec![
                Point2::new(-3.0, -3.5),
                Point2::new(w + 3.0, -3.5),
                Point2::new(w + 3.0, 3.5),
                Point2::new(-3.0, 3.5),
            ],
            thickness_m: 0.15,
            closed: true,
        },
    ]
}

/// A chair or a person beside the landmark at `centre` (map), on the robot's side
/// (`towards_robot`: +1 for +y).
fn clutter<R: Rng>(centre: Point2, towards_robot: f64, rng: &mut R) -> ObstacleSpec {
    let side = if rng.random_bool(0.5) { 1.0 } else { -1.0 };
    let at = centre
        + Point2::new(
            side * uniform(rng, [0.7, 1.3]),
            towards_robot * uniform(rng, [0.3, 0.8]),
        );
    let shape = if rng.random_bool(0.5) {
        ObstacleShape::Box {
            size_m: [uniform(rng, [0.4, 0.6]), uniform(rng, [0.4, 0.6])],
        }
    } else {
        ObstacleShape::Cylinder {
            radius_m: uniform(rng, [0.18, 0.25]),
        }
    };
    ObstacleSpec {
        map_from_obstacle: Pose2::from_parts(at, uniform(rng, [0.0, std::f64::consts::PI])),
        shape,
    }
}

/// One scene: its world, its stairs (if any) and the landmark's reference point (map,
/// metres, at floor level) and facing direction (the unit normal towards the robot).
pub(crate) struct Scene {
    pub(crate) world: WorldSpec,
    pub(crate) stairs: Option<Stairs>,
    /// The landmark's centroid in the map, metres (x, y, height).
    pub(crate) centroid: DVec3,
    /// The robot's side of the landmark: +1 for +y, −1 for −y.
    pub(crate) towards_robot: f64,
    pub(crate) clutter: bool,
    /// How far the camera stands from the centroid, metres (Table 3: 1.2–1.8).
    pub(crate) distance_m: [f64; 2],
    /// The landmark's width: the door's opening or the flight's, metres.
    pub(crate) size_m: f64,
    /// The leaf's opening angle, degrees (0 for closed doors and stairs).
    pub(crate) leaf_deg: f64,
    /// Whether the door is semi-open (its leaf must be in view to tell).
    pub(crate) semi_open: bool,
    /// The side the camera must stand on (the sign of its x less the centroid's), if any.
    pub(crate) camera_side: Option<f64>,
}

/// Stairs ascending towards +y from y = 0, `width_m` wide, six steps.
fn stairs_scene(width_m: f64) -> (Stairs, DVec3) {
    let stairs = Stairs {
        start: Point2::new(0.0, 0.0),
        heading_rad: std::f64::consts::FRAC_PI_2,
        width_m,
        steps: 6,
        rise_m: 0.2,
        run_m: 0.3,
    };
    // The centroid: the mean of the nosings the filter's band (0.25–1.05 m up) holds.
    let ndf = doorsim_perception::rgbd::NarrowDownFilter::default();
    let band = [CAMERA_HEIGHT_M - ndf.y_m[1], CAMERA_HEIGHT_M - ndf.y_m[0]];
    let nosings: Vec<f64> = (0..stairs.steps)
        .filter(|k| (band[0]..=band[1]).contains(&(stairs.rise_m * f64::from(k + 1))))
        .map(|k| stairs.run_m * f64::from(k))
        .collect();
    let y = nosings.iter().sum::<f64>() / nosings.len().max(1) as f64;
    (stairs, DVec3::new(0.0, y, 0.0))
}

fn scene<R: Rng>(truth: Landmark, rng: &mut R) -> Scene {
    let with_clutter = rng.random_bool(1.0 / 3.0);
    let (mut world, stairs, centroid, towards_robot, [size_m, leaf_deg]) = match truth {
        Landmark::Stairs => {
            let (stairs, centroid) = stairs_scene(uniform(rng, [0.8, 1.8]));
            let room = WallSpec {
                points: vec![
                    Point2::new(-3.0, -3.5),
                    Point2::new(3.0, -3.5),
                    Point2::new(3.0, 3.5),
                    Point2::new(-3.0, 3.5),
                ],
                thickness_m: 0.15,
                closed: true,
            };
            let world = WorldSpec {
                walls: vec![room],
                doors: Vec::new(),
                obstacles: Vec::new(),
            };
            (world, Some(stairs), centroid, -1.0, [stairs.width_m, 0.0])
        }
        door_state => {
            let width = uniform(rng, [0.60, 1.15]);
            let door = recessed_door(width, uniform(rng, [0.10, 0.15]));
            let angle_deg = match door_state {
                Landmark::ClosedDoor => 0.0,
                Landmark::SemiOpenDoor => uniform(rng, [25.0, 60.0]),
                _ => uniform(rng, [85.0, 100.0]),
            };
            let y_in = door.geometry.frame_inside_y();
            let world = WorldSpec {
                walls: walls_about(&door),
                doors: vec![door_spec(door, angle_deg)],
                obstacles: Vec::new(),
            };
            let centroid = DVec3::new(0.5 * width, y_in, 0.0);
            (world, None, centroid, 1.0, [width, angle_deg])
        }
    };
    if with_clutter {
        world.obstacles.push(clutter(
            Point2::new(centroid.x, centroid.y),
            towards_robot,
            rng,
        ));
    }
    Scene {
        world,
        stairs,
        centroid,
        towards_robot,
        clutter: with_clutter,
        distance_m: [1.2, 1.8],
        size_m,
        leaf_deg,
        semi_open: truth == Landmark::SemiOpenDoor,
        camera_side: None,
    }
}

/// The camera `distance_m` (drawn from the range) from `centroid` at `angle_deg` off the
/// landmark's normal on the robot's side (`towards_robot`), on a side drawn from `rng`
/// unless that is `hidden_from` (the sign of the camera's x less the centroid's, map
/// frame, from which the landmark's state cannot be seen), looking at it, level, with the
/// jitter drawn from `rng`; also the sign of its x less the centroid's.
fn camera_pose<R: Rng>(
    centroid: DVec3,
    towards_robot: f64,
    angle_deg: u32,
    distance_m: [f64; 2],
    hidden_from: Option<f64>,
    rng: &mut R,
) -> (Pose2, DAffine3, f64) {
    let distance = uniform(rng, distance_m);
    let mut side = if rng.random_bool(0.5) { 1.0 } else { -1.0 };
    let bearing_of = |side: f64| {
        towards_robot * std::f64::consts::FRAC_PI_2 + side * f64::from(angle_deg).to_radians()
    };
    if angle_deg > 0 && hidden_from == Some(bearing_of(side).cos().signum()) {
        side = -side;
    }
    let bearing = bearing_of(side);
    let at = DVec3::new(
        centroid.x + distance * bearing.cos() + uniform(rng, [-0.05, 0.05]),
        centroid.y + distance * bearing.sin() + uniform(rng, [-0.05, 0.05]),
        CAMERA_HEIGHT_M,
    );
    let yaw = (centroid.y - at.y).atan2(centroid.x - at.x) + uniform(rng, [-3.0, 3.0]).to_radians();
    let world_from_optical = DAffine3::from_translation(at)
        * DAffine3::from_rotation_z(yaw)
        * doorsim_render::camera_from_optical();
    (
        Pose2::from_parts(Point2::new(at.x, at.y), yaw),
        world_from_optical,
        bearing.cos().signum(),
    )
}

/// Clutter stands at least this far from the camera, metres: a robot does not look at a
/// landmark with its Kinect against a chair (a Kinect v1 measures nothing nearer than
/// about 0.5 m), and seed 003's frames show the chair beside the landmark (Fig. 2).
const CLUTTER_CLEARANCE_M: f64 = 0.6;

/// The distance from `at` (map, metres) to the circle about `obstacle` that holds its
/// footprint, metres (negative inside).
fn clearance_m(obstacle: &ObstacleSpec, at: Point2) -> f64 {
    let reach = match obstacle.shape {
        ObstacleShape::Box { size_m } => 0.5 * size_m[0].hypot(size_m[1]),
        ObstacleShape::Cylinder { radius_m } => radius_m,
    };
    let c = obstacle.map_from_obstacle.translation();
    (c.x - at.x).hypot(c.y - at.y) - reach
}

/// The frame's random stream.
fn frame_rng(seed: u64, truth: Landmark, angle_deg: u32, index: usize) -> ChaCha8Rng {
    let class = Landmark::ALL.iter().position(|l| *l == truth).unwrap_or(0) as u64;
    ChaCha8Rng::seed_from_u64(
        seed ^ (class << 56)
            ^ (u64::from(angle_deg) << 48)
            ^ (index as u64).wrapping_mul(0x9E37_79B9),
    )
}

/// Renders and recognises one frame.
fn one_frame(
    seed: u64,
    job: (Landmark, u32, usize),
    renderer: &mut Renderer,
    frame: &mut Frame,
    config: &RgbdConfig,
) -> Result<FrameResult, RgbdEvalError> {
    frame_with_stages(seed, job, renderer, frame, config).map(|(r, _)| r)
}

/// A rendered frame: its depth image (nominal Kinect intrinsics, noise applied) and the
/// landmark's true centroid in the levelled sensor frame (x, z), metres.
pub struct RenderedFrame {
    /// The depth image.
    pub depth: DepthImage,
    /// The landmark's centroid, levelled sensor frame (x, z), metres.
    pub centroid_truth_m: [f64; 2],
    /// Whether a chair or a person stood beside the landmark.
    pub clutter: bool,
    /// The scene: the landmark's width (m), the leaf's opening (degrees) and the camera's
    /// side.
    pub scene: SceneFacts,
}

/// What a frame's scene held, for triage (frames.csv).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct SceneFacts {
    /// The landmark's width: the door's opening or the flight's, metres.
    pub size_m: f64,
    /// The leaf's opening angle, degrees (0 for closed doors and stairs).
    pub leaf_deg: f64,
    /// The camera's side of the landmark's normal: +1 where its x exceeds the centroid's
    /// (a door's lock side), −1 on the other (the hinge side).
    pub camera_side: f64,
}

/// The sensor's mount on the robot: level, [`CAMERA_HEIGHT_M`] up, looking along +x.
pub fn sensor_mount() -> doorsim_msgs::Pose3 {
    doorsim_camera::pose3(
        DAffine3::from_translation(DVec3::Z * CAMERA_HEIGHT_M)
            * doorsim_render::camera_from_optical(),
    )
}

/// Renders frame `index` of `truth` at `angle_deg` (`frame` keeps the pixel buffers).
pub fn render_frame(
    seed: u64,
    (truth, angle_deg, index): (Landmark, u32, usize),
    renderer: &mut Renderer,
    frame: &mut Frame,
) -> Result<RenderedFrame, RgbdEvalError> {
    let mut rng = frame_rng(seed, truth, angle_deg, index);
    let s = scene(truth, &mut rng);
    render_scene(s, angle_deg, &mut rng, renderer, frame)
}

/// Renders scene `s` from a camera at `angle_deg` to it, drawn from `rng`.
pub(crate) fn render_scene(
    mut s: Scene,
    angle_deg: u32,
    rng: &mut ChaCha8Rng,
    renderer: &mut Renderer,
    frame: &mut Frame,
) -> Result<RenderedFrame, RgbdEvalError> {
    // A leaf swung away further than the viewing angle lies behind the hinge side's wall
    // as seen from that side (the hinge is at x = 0, the centroid at +x): the frame would
    // show an open door. Such views are taken from the lock side.
    let hidden_from = s
        .camera_side
        .map(|side| -side)
        .or_else(|| (s.semi_open && s.leaf_deg > f64::from(angle_deg)).then_some(-1.0));
    let (base, world_from_optical, camera_side) = camera_pose(
        s.centroid,
        s.towards_robot,
        angle_deg,
        s.distance_m,
        hidden_from,
        rng,
    );
    let robot = RobotSpec {
        footprint: Footprint::Circle { radius_m: 0.05 },
        mass_kg: 1.0,
        track_m: 0.05,
        max_wheel_speed_mps: 0.1,
        max_wheel_accel_mps2: 0.1,
        traction: 0.5,
    };
    // A chair or person drawn where the robot stands, or so near that it fills the
    // Kinect's view, is left out.
    let too_near = s
        .world
        .obstacles
        .iter()
        .any(|o| clearance_m(o, base.translation()) < CLUTTER_CLEARANCE_M);
    let mut sim = Sim::new(&s.world, &robot, base, 0.01);
    if s.clutter && (too_near || sim.is_err()) {
        s.world.obstacles.clear();
        s.clutter = false;
        sim = Sim::new(&s.world, &robot, base, 0.01);
    }
    let sim = sim.map_err(|e| RgbdEvalError::Scene(e.to_string()))?;
    let scene_config = SceneConfig {
        fixtures: Fixtures {
            windows: Vec::new(),
            stairs: s.stairs.into_iter().collect(),
        },
        ..SceneConfig::default()
    };
    renderer
        .set_mesh(&doorsim_camera::scene_mesh(&sim, &scene_config))
        .map_err(|e| RgbdEvalError::Render(e.to_string()))?;
    let k = Intrinsics::KINECT_V1;
    renderer
        .render_into(world_from_optical, &k, &scene_config.lighting, 1.0, frame)
        .map_err(|e| RgbdEvalError::Render(e.to_string()))?;
    CameraNoise::KINECT_V1.apply(frame, &k, rng);
    let truth_in_optical = world_from_optical.inverse().transform_point3(s.centroid);
    Ok(RenderedFrame {
        depth: DepthImage {
            stamp_s: 0.0,
            intrinsics: k,
            depth_m: frame.depth_m.clone(),
        },
        centroid_truth_m: [truth_in_optical.x, truth_in_optical.z],
        clutter: s.clutter,
        scene: SceneFacts {
            size_m: s.size_m,
            leaf_deg: s.leaf_deg,
            camera_side,
        },
    })
}

/// Renders and recognises frame `index` of `truth` at `angle_deg`, with what each stage
/// made of it (for recordings and tests).
pub fn frame_with_stages(
    seed: u64,
    job: (Landmark, u32, usize),
    renderer: &mut Renderer,
    frame: &mut Frame,
    config: &RgbdConfig,
) -> Result<(FrameResult, doorsim_perception::rgbd::RgbdResult), RgbdEvalError> {
    let rendered = render_frame(seed, job, renderer, frame)?;
    let result = recognise_depth(&rendered.depth, &sensor_mount(), config);
    let (truth, angle_deg, index) = job;
    Ok((
        FrameResult {
            truth,
            angle_deg,
            index,
            clutter: rendered.clutter,
            predicted: result.recognition.landmark,
            centroid_truth_m: rendered.centroid_truth_m,
            centroid_m: result.recognition.centroid_m,
            scene: rendered.scene,
        },
        result,
    ))
}

/// `frames` frames per class and angle, rendered on `backend` and recognised with
/// `config`, on the current rayon pool, in (angle, class, index) order.
pub fn evaluate(
    frames: usize,
    seed: u64,
    config: &RgbdConfig,
    backend: Backend,
    progress: impl Fn() + Sync,
) -> Result<Vec<FrameResult>, RgbdEvalError> {
    let jobs: Vec<(Landmark, u32, usize)> = ANGLES_DEG
        .iter()
        .flat_map(|&a| {
            Landmark::ALL
                .iter()
                .flat_map(move |&c| (0..frames).map(move |i| (c, a, i)))
        })
        .collect();
    render_each(jobs, backend, progress, |job, renderer, frame| {
        one_frame(seed, job, renderer, frame, config)
    })
}

/// `f` on each of `jobs` on the current rayon pool, each worker with its own renderer on
/// `backend` and pixel buffers; results in job order, `progress` called after each.
pub(crate) fn render_each<J: Send, R: Send>(
    jobs: Vec<J>,
    backend: Backend,
    progress: impl Fn() + Sync,
    f: impl Fn(J, &mut Renderer, &mut Frame) -> Result<R, RgbdEvalError> + Sync,
) -> Result<Vec<R>, RgbdEvalError> {
    let per_job = jobs.len().div_ceil(4 * rayon::current_num_threads()).max(1);
    jobs.into_par_iter()
        .with_min_len(per_job)
        .map_init(
            || {
                (
                    Renderer::new(backend).map_err(|e| e.to_string()),
                    Frame::default(),
                )
            },
            |(renderer, frame), job| {
                let renderer = renderer
                    .as_mut()
                    .map_err(|e| RgbdEvalError::Render(e.clone()))?;
                let r = f(job, renderer, frame)?;
                progress();
                Ok(r)
            },
        )
        .collect()
}

/// Seed 003's figures for one class at one angle (Tables 2–5).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PaperRow {
    /// The class.
    pub class: Landmark,
    /// The angle, degrees.
    pub angle_deg: u32,
    /// Table 2's row: predicted open, semi-open, closed, stairs.
    pub confusion: [u32; 4],
    /// Table 3: the real and measured mean centroid (z, x), metres.
    pub real_m: [f64; 2],
    /// … measured.
    pub measured_m: [f64; 2],
    /// Table 4: "precision" (TP / (TP + FN) as its figures compute it), percent.
    pub precision_pct: f64,
    /// Table 4: absolute error z and x, metres.
    pub abs_error_m: [f64; 2],
    /// Table 5: accuracy, percent.
    pub accuracy_pct: f64,
}

/// The paper's Tables 2–5, per angle and class.
pub const PAPER: [PaperRow; 8] = {
    /// Table 3's real and measured centroids, Table 4's precision and errors, Table 5's
    /// accuracy.
    struct Figures {
        real_m: [f64; 2],
        measured_m: [f64; 2],
        precision_pct: f64,
        abs_error_m: [f64; 2],
        accuracy_pct: f64,
    }
    const fn row(class: Landmark, angle_deg: u32, confusion: [u32; 4], f: Figures) -> PaperRow {
        PaperRow {
            class,
            angle_deg,
            confusion,
            real_m: f.real_m,
            measured_m: f.measured_m,
            precision_pct: f.precision_pct,
            abs_error_m: f.abs_error_m,
            accuracy_pct: f.accuracy_pct,
        }
    }
    use Landmark::*;
    [
        row(
            OpenDoor,
            0,
            [5000, 0, 0, 0],
            Figures {
                real_m: [1.4, 0.0],
                measured_m: [1.41, 0.004],
                precision_pct: 100.0,
                abs_error_m: [0.01, 0.004],
                accuracy_pct: 100.0,
            },
        ),
        row(
            SemiOpenDoor,
            0,
            [0, 5000, 0, 0],
            Figures {
                real_m: [1.8, 0.0],
                measured_m: [1.81, 0.004],
                precision_pct: 100.0,
                abs_error_m: [0.01, 0.051],
                accuracy_pct: 100.0,
            },
        ),
        row(
            ClosedDoor,
            0,
            [0, 0, 5000, 0],
            Figures {
                real_m: [1.5, 0.0],
                measured_m: [1.49, 0.008],
                precision_pct: 100.0,
                abs_error_m: [0.01, 0.018],
                accuracy_pct: 100.0,
            },
        ),
        row(
            Stairs,
            0,
            [0, 0, 161, 4791],
            Figures {
                real_m: [1.2, 0.0],
                measured_m: [1.191, 0.022],
                precision_pct: 96.7,
                abs_error_m: [0.009, 0.078],
                accuracy_pct: 99.1,
            },
        ),
        row(
            OpenDoor,
            45,
            [4983, 0, 0, 17],
            Figures {
                real_m: [1.6, 0.0],
                measured_m: [1.583, 0.014],
                precision_pct: 99.6,
                abs_error_m: [0.017, 0.066],
                accuracy_pct: 99.0,
            },
        ),
        row(
            SemiOpenDoor,
            45,
            [0, 4979, 0, 21],
            Figures {
                real_m: [1.5, 0.0],
                measured_m: [1.482, 0.04],
                precision_pct: 99.5,
                abs_error_m: [0.018, 0.024],
                accuracy_pct: 99.0,
            },
        ),
        row(
            ClosedDoor,
            45,
            [0, 0, 4999, 1],
            Figures {
                real_m: [1.5, 0.0],
                measured_m: [1.493, 0.021],
                precision_pct: 99.9,
                abs_error_m: [0.007, 0.086],
                accuracy_pct: 99.1,
            },
        ),
        row(
            Stairs,
            45,
            [0, 0, 167, 4647],
            Figures {
                real_m: [1.3, 0.0],
                measured_m: [1.28, 0.007],
                precision_pct: 96.5,
                abs_error_m: [0.02, 0.086],
                accuracy_pct: 98.9,
            },
        ),
    ]
};

/// Our figures for one class at one angle.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ClassRow {
    /// The class.
    pub class: Landmark,
    /// The angle, degrees.
    pub angle_deg: u32,
    /// Frames.
    pub frames: usize,
    /// Predicted open, semi-open, closed, stairs, nothing.
    pub confusion: [usize; 5],
    /// Recall, TP / (TP + FN): what Table 4's "precision" figures compute, percent.
    pub recall_pct: f64,
    /// Precision, TP / (TP + FP) among this angle's frames, percent.
    pub precision_pct: f64,
    /// One-vs-rest accuracy (TP + TN) / N over this angle's frames (Table 5), percent.
    pub accuracy_pct: f64,
    /// Mean true centroid (z, x), metres.
    pub real_m: [f64; 2],
    /// Mean recognised centroid (z, x) over the correct frames, metres.
    pub measured_m: Option<[f64; 2]>,
    /// Mean absolute centroid error (z, x) over the correct frames, metres.
    pub abs_error_m: Option<[f64; 2]>,
}

fn slot(l: Option<Landmark>) -> usize {
    l.and_then(|l| Landmark::ALL.iter().position(|c| *c == l))
        .unwrap_or(4)
}

/// Tables 2–5 from `results`: one row per angle and class.
pub fn report(results: &[FrameResult]) -> Vec<ClassRow> {
    let mut rows = Vec::new();
    for angle in ANGLES_DEG {
        let at: Vec<&FrameResult> = results.iter().filter(|r| r.angle_deg == angle).collect();
        for class in Landmark::ALL {
            rows.push(class_row(&at, class, angle));
        }
    }
    rows
}

/// A frame's true and recognised centroids.
type TruthAndMeasured = ([f64; 2], [f64; 2]);

fn class_row(at: &[&FrameResult], class: Landmark, angle_deg: u32) -> ClassRow {
    let mine: Vec<&&FrameResult> = at.iter().filter(|r| r.truth == class).collect();
    let mut confusion = [0usize; 5];
    for r in &mine {
        confusion[slot(r.predicted)] += 1;
    }
    let tp = confusion[slot(Some(class))];
    let fp = at
        .iter()
        .filter(|r| r.truth != class && r.predicted == Some(class))
        .count();
    let tn = at.len() - mine.len() - fp;
    let pct = |a: usize, b: usize| {
        if b > 0 {
            100.0 * a as f64 / b as f64
        } else {
            f64::NAN
        }
    };
    let correct: Vec<([f64; 2], [f64; 2])> = mine
        .iter()
        .filter(|r| r.predicted == Some(class))
        .filter_map(|r| r.centroid_m.map(|c| (r.centroid_truth_m, c)))
        .collect();
    let mean = |f: &dyn Fn(&TruthAndMeasured) -> f64| {
        correct.iter().map(f).sum::<f64>() / correct.len().max(1) as f64
    };
    let n = mine.len().max(1) as f64;
    ClassRow {
        class,
        angle_deg,
        frames: mine.len(),
        confusion,
        recall_pct: pct(tp, mine.len()),
        precision_pct: pct(tp, tp + fp),
        accuracy_pct: pct(tp + tn, at.len()),
        real_m: [
            mine.iter().map(|r| r.centroid_truth_m[1]).sum::<f64>() / n,
            mine.iter().map(|r| r.centroid_truth_m[0]).sum::<f64>() / n,
        ],
        measured_m: (!correct.is_empty()).then(|| [mean(&|c| c.1[1]), mean(&|c| c.1[0])]),
        abs_error_m: (!correct.is_empty()).then(|| {
            [
                mean(&|c| (c.1[1] - c.0[1]).abs()),
                mean(&|c| (c.1[0] - c.0[0]).abs()),
            ]
        }),
    }
}

/// Every frame as CSV: truth, angle, index, clutter, prediction, true and recognised
/// centroid (x, z), and the scene's landmark width, leaf angle and camera side.
pub fn frames_csv(results: &[FrameResult]) -> String {
    let mut out = String::from(
        "truth,angle_deg,index,clutter,predicted,truth_x_m,truth_z_m,x_m,z_m,size_m,leaf_deg,camera_side\n",
    );
    for r in results {
        let name = |l: Option<Landmark>| l.map_or("none", |l| l.name());
        let (x, z) = r
            .centroid_m
            .map_or((String::new(), String::new()), |[x, z]| {
                (format!("{x:.4}"), format!("{z:.4}"))
            });
        let _ = writeln!(
            out,
            "{},{},{},{},{},{:.4},{:.4},{x},{z},{:.3},{:.1},{}",
            r.truth.name(),
            r.angle_deg,
            r.index,
            r.clutter,
            name(r.predicted),
            r.centroid_truth_m[0],
            r.centroid_truth_m[1],
            r.scene.size_m,
            r.scene.leaf_deg,
            r.scene.camera_side,
        );
    }
    out
}

fn paper_row(class: Landmark, angle_deg: u32) -> Option<&'static PaperRow> {
    PAPER
        .iter()
        .find(|p| p.class == class && p.angle_deg == angle_deg)
}

fn opt2(v: Option<[f64; 2]>, digits: usize) -> String {
    v.map_or_else(
        || "—".into(),
        |[a, b]| format!("{a:.digits$} / {b:.digits$}"),
    )
}

/// The report as Markdown: Tables 2–5, each with the paper's figures beside ours.
pub fn markdown(rows: &[ClassRow], seed: u64) -> String {
    let frames = rows.first().map_or(0, |r| r.frames);
    let mut out = format!(
        "# Seed 003 §4: RGB-D door and stairs recognition\n\n{frames} frames per class and \
         angle (seed {seed}); Kinect-v1 depth with its noise model, 0.45 m up.\n"
    );
    for angle in ANGLES_DEG {
        let _ = write!(
            out,
            "\n## Table 2 at {angle}°: confusion (rows: truth; ours, the paper's in brackets)\n\n\
             | landmark | open door | semi-open door | closed door | stairs | nothing |\n|---|---|---|---|---|---|\n"
        );
        for r in rows.iter().filter(|r| r.angle_deg == angle) {
            let p = paper_row(r.class, angle).map_or([0; 4], |p| p.confusion);
            let cells: Vec<String> = (0..4)
                .map(|k| format!("{} ({})", r.confusion[k], p[k]))
                .collect();
            let _ = writeln!(
                out,
                "| {} | {} | {} (—) |",
                r.class.name(),
                cells.join(" | "),
                r.confusion[4]
            );
        }
    }
    out.push_str(
        "\n## Tables 3–5: centroid, precision, accuracy (paper / ours)\n\n\
         | landmark | angle | real centroid z / x (m) | measured z / x (m) | abs. error z / x (m) | Table 4 \"precision\" = recall (%) | precision TP/(TP+FP) (%) | accuracy (%) |\n|---|---|---|---|---|---|---|---|\n",
    );
    for r in rows {
        let Some(p) = paper_row(r.class, r.angle_deg) else {
            continue;
        };
        let _ = writeln!(
            out,
            "| {} | {}° | {:.2} / {:.2} · {} | {:.3} / {:.3} · {} | {:.3} / {:.3} · {} | {:.1} · {:.1} | — · {:.1} | {:.1} · {:.1} |",
            r.class.name(),
            r.angle_deg,
            p.real_m[0],
            p.real_m[1],
            opt2(Some(r.real_m), 2),
            p.measured_m[0],
            p.measured_m[1],
            opt2(r.measured_m, 3),
            p.abs_error_m[0],
            p.abs_error_m[1],
            opt2(r.abs_error_m, 3),
            p.precision_pct,
            r.recall_pct,
            r.precision_pct,
            p.accuracy_pct,
            r.accuracy_pct,
        );
    }
    out
}

//! Rerun recordings of trials: one `.rrd` per trial on a `sim_time` timeline, in a
//! REP-103 (FLU) world, with a default blueprint (top view, time series, state log).
//!
//! The recorder is an observer: it reads the trial's state and never feeds back, so a
//! recorded trial gives the same result as an unrecorded one. Modules hand over what they
//! want drawn through [`doorsim_msgs::draw::Canvas`], which the recorder implements.

use doorsim_control::StageName;
use doorsim_msgs::draw::{Canvas, DrawFrame, Rgba, Shape};
use doorsim_msgs::{BeamLabel, Point2, Pose2, SonarReading};
use doorsim_runner::{ObserverError, Outcome, SceneView, TickView, TrialObserver, TrialResult};
use doorsim_sim::SurfaceKind;
use doorsim_stack::{Pipeline, RobotStack};
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// The timeline every recording uses, seconds of simulated time.
pub const TIMELINE: &str = "sim_time";

/// Why a recording could not be written.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    /// Logging calls the Rerun SDK refused during the trial (the first one's message).
    #[error("{path}: {count} log calls failed; the first: {first}")]
    Logging {
        /// The recording's file.
        path: PathBuf,
        /// How many failed.
        count: u32,
        /// The first failure.
        first: String,
    },
    /// The Rerun SDK refused.
    #[error("{path}: {message}")]
    Sdk {
        /// The recording's file.
        path: PathBuf,
        /// Why.
        message: String,
    },
    /// The file could not be moved to its final name.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
}

/// Which trials to record, and how densely.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordConfig {
    /// Folder for the `.rrd` files.
    pub dir: PathBuf,
    /// Only these trial indices (every trial when `None`).
    pub trials: Option<Vec<u64>>,
    /// Only trial indices divisible by this (1: every trial).
    pub every: u64,
    /// Log sensor data (scans, later images) every this many control ticks.
    pub decimate: u32,
}

impl RecordConfig {
    /// Whether trial `trial` is recorded.
    pub fn wants(&self, trial: u64) -> bool {
        self.trials.as_ref().is_none_or(|t| t.contains(&trial))
            && trial.is_multiple_of(self.every.max(1))
    }
}

/// The file name a trial's recording ends up with: scenario, pipeline, trial index, seed
/// and outcome, so a line of `results.jsonl` leads to its recording.
pub fn recording_name(result: &TrialResult) -> String {
    let outcome = match result.outcome {
        Outcome::Success => "success".to_string(),
        Outcome::Failure => result
            .reason
            .map_or_else(|| "failure".to_string(), |r| r.to_string())
            .replace(':', "-"),
    };
    format!(
        "{}__{}__trial{:05}__seed{}__{}.rrd",
        result.scenario,
        result.pipeline.name(),
        result.trial,
        result.seed,
        outcome
    )
}

fn colour(c: Rgba) -> rerun::Color {
    let [r, g, b, a] = c.0;
    rerun::Color::from_unmultiplied_rgba(r, g, b, a)
}

fn surface_colour(kind: SurfaceKind) -> Rgba {
    match kind {
        SurfaceKind::Wall => Rgba::GREY,
        SurfaceKind::Frame => Rgba::BLUE,
        SurfaceKind::DoorLeaf => Rgba::ORANGE,
        SurfaceKind::Obstacle => Rgba::RED,
        SurfaceKind::Robot => Rgba::GREEN,
        SurfaceKind::Person => Rgba::CYAN,
    }
}

fn label_colour(label: BeamLabel) -> Rgba {
    match label {
        BeamLabel::Wall => Rgba::GREY,
        BeamLabel::Frame => Rgba::BLUE,
        BeamLabel::DoorLeaf => Rgba::ORANGE,
        BeamLabel::Obstacle => Rgba::RED,
        BeamLabel::Nothing => Rgba::MAGENTA,
    }
}

fn xy(p: Point2) -> [f32; 2] {
    [p.x as f32, p.y as f32]
}

fn transform(pose: Pose2) -> rerun::Transform3D {
    rerun::Transform3D::from_translation_rotation(
        [pose.x as f32, pose.y as f32, 0.0],
        rerun::RotationAxisAngle::new(
            [0.0, 0.0, 1.0],
            rerun::Angle::from_radians(pose.theta as f32),
        ),
    )
}

/// Points along a cone's arc between its edges, beyond the two edges themselves.
const SONAR_ARC_POINTS: usize = 3;

/// Each transducer's beam as a closed wedge in the base frame (metres): from its mount out
/// to its range between the cone's edges, or to the maximum range dimmed when it heard no
/// echo (or has not fired yet). Transducers in index order, with their colours.
fn sonar_cones(reading: &SonarReading) -> (Vec<Vec<[f32; 2]>>, Vec<rerun::Color>) {
    let half = 0.5 * reading.beam_cone_rad;
    let dimmed = Rgba([Rgba::GREY.0[0], Rgba::GREY.0[1], Rgba::GREY.0[2], 70]);
    reading
        .base_from_sonar
        .iter()
        .zip(&reading.ranges_m)
        .map(|(mount, &range)| {
            let (reach, c) = if reading.is_echo(range) {
                (range, Rgba::CYAN)
            } else {
                (reading.range_max_m, dimmed)
            };
            let steps = SONAR_ARC_POINTS + 1;
            let mut wedge = vec![mount.translation()];
            wedge.extend((0..=steps).map(|k| {
                let angle = -half + 2.0 * half * k as f64 / steps as f64;
                mount.transform_point(Point2::from_angle(angle).scale(reach))
            }));
            (closed(wedge), colour(c))
        })
        .unzip()
}

fn closed(mut outline: Vec<Point2>) -> Vec<[f32; 2]> {
    if let Some(first) = outline.first().copied() {
        outline.push(first);
    }
    outline.into_iter().map(xy).collect()
}

/// The camera entity: below the robot, through the pan and tilt joints.
pub const CAMERA_ENTITY: &str = "world/robot/pan/tilt/camera";

/// Scale of `world` under the root: the mirror y → −y through which the top view (a 2D
/// view, y down) shows the REP-103 map with x right and y up.
pub const WORLD_IN_TOP_VIEW_SCALE: [f32; 3] = [1.0, -1.0, 1.0];

fn blueprint(has_camera: bool) -> rerun::blueprint::Blueprint {
    use rerun::blueprint::{
        Blueprint, ContainerLike, Horizontal, Spatial2DView, Spatial3DView, StateTimelineView,
        TextLogView, TimeSeriesView, Vertical,
    };
    let mut right: Vec<ContainerLike> = Vec::new();
    if has_camera {
        // Grey and depth side by side, each alone in its view (not painted over each
        // other), looking through the camera's Pinhole; a colour camera's colour image is
        // drawn over its grey one, under the overlays.
        right.push(
            Horizontal::new([
                Spatial2DView::new("camera grey")
                    .with_origin(CAMERA_ENTITY)
                    .with_contents([
                        format!("+ /{CAMERA_ENTITY}/grey/**"),
                        format!("+ /{CAMERA_ENTITY}/colour"),
                    ])
                    .into(),
                Spatial2DView::new("camera depth")
                    .with_origin(CAMERA_ENTITY)
                    .with_contents([format!("+ /{CAMERA_ENTITY}/depth")])
                    .into(),
            ])
            .into(),
        );
    }
    // One plot per unit: angles, speeds and commands, clearance, the estimator's own.
    let plot = |name: &str, contents: &[&str]| -> ContainerLike {
        TimeSeriesView::new(name)
            .with_origin("plot")
            .with_contents(contents.iter().map(|c| format!("+ /plot/{c}")))
            .into()
    };
    right.push(
        Vertical::new([
            plot(
                "door angle [deg]: true and detected",
                &["door_angle_deg", "detection/opening_angle_deg"],
            ),
            plot(
                "speeds [m/s, rad/s]: commands and wheels",
                &["cmd/**", "wheels/**"],
            ),
            plot("clearance to the frame [m]", &["clearance_to_frame_m"]),
            plot("arm: contact force [N], tip height [m]", &["arm/**"]),
            plot("estimate error vs truth [m, deg]", &["estimate_error/**"]),
            plot("detection confidence", &["detection/confidence"]),
        ])
        .into(),
    );
    right.push(StateTimelineView::new("stage").with_origin("state").into());
    right.push(TextLogView::new("log").with_origin("log").into());
    Blueprint::new(Horizontal::new([
        // From the root, through `world`'s mirror: x right, y up. The camera's subtree
        // (a Pinhole and its images) belongs to the camera views, the 3D prisms to the 3D
        // view (a view showing what it cannot draw raises an error badge).
        Vertical::new([
            Spatial2DView::new("top view (x right, y up)")
                .with_origin("/")
                .with_contents([
                    "+ /world/**",
                    "- /world/robot/pan/**",
                    "- /world/3d/**",
                    "- /world/robot/body3d/**",
                ])
                .into(),
            // The world's prisms, the robot, the leaf at its angle and the camera's
            // frustum under the head's transforms, in the unmirrored REP-103 world.
            Spatial3DView::new("3D")
                .with_origin("world")
                .with_contents([
                    "+ /world/3d/**",
                    "+ /world/robot/body3d/**",
                    "+ /world/robot/pan/**",
                ])
                .into(),
        ])
        .into(),
        Vertical::new(right).into(),
    ]))
}

fn transform3(a: glam::DAffine3) -> rerun::Transform3D {
    let (_, rotation, translation) = a.to_scale_rotation_translation();
    rerun::Transform3D::from_translation_rotation(
        translation.as_vec3().to_array(),
        rerun::Quaternion::from_xyzw(rotation.as_quat().to_array()),
    )
}

/// Heights of the 3D view's prisms, metres: the leaves and the robot's body.
const LEAF_HEIGHT_M: f32 = 2.05;
const ROBOT_HEIGHT_M: f32 = 0.5;

/// The renderer's mesh for the 3D view, each vertex in its material's grey (albedo),
/// without the faces that look down (the ceiling, the undersides of door heads), which
/// would hide the rooms from a view from above.
fn mesh3d(mesh: &doorsim_render::Mesh) -> rerun::Mesh3D {
    let grey = |v: &doorsim_render::Vertex| {
        let g = (255.0 * v.material[0].clamp(0.0, 1.0)) as u8;
        rerun::Color::from_rgb(g, g, g)
    };
    let faces_down = |t: &[u32]| {
        t.iter().all(|&i| {
            mesh.vertices
                .get(i as usize)
                .is_some_and(|v| v.normal[2] < -0.9)
        })
    };
    rerun::Mesh3D::new(mesh.vertices.iter().map(|v| v.position))
        .with_vertex_normals(mesh.vertices.iter().map(|v| v.normal))
        .with_vertex_colors(mesh.vertices.iter().map(grey))
        .with_triangle_indices(
            mesh.indices
                .chunks_exact(3)
                .filter(|t| !faces_down(t))
                .map(|t| rerun::datatypes::UVec3D::new(t[0], t[1], t[2])),
        )
}

/// Upright prisms of 2D outlines for the 3D view: a four-corner outline as an oriented box,
/// any other (a circle's 24 points) as a cylinder, `height_m` tall from the floor.
fn prisms(outlines: &[&[Point2]], height_m: f32) -> (rerun::Boxes3D, rerun::Cylinders3D) {
    let (mut centres, mut halves, mut turns) = (Vec::new(), Vec::new(), Vec::new());
    let (mut c_centres, mut radii) = (Vec::new(), Vec::new());
    for o in outlines {
        let n = o.len().max(1) as f64;
        let c = o
            .iter()
            .fold(Point2::new(0.0, 0.0), |a, p| a + *p)
            .scale(1.0 / n);
        let centre = [c.x as f32, c.y as f32, 0.5 * height_m];
        if let [a, b, d, ..] = o[..]
            && o.len() == 4
        {
            centres.push(centre);
            halves.push([
                (0.5 * a.distance(b)) as f32,
                (0.5 * b.distance(d)) as f32,
                0.5 * height_m,
            ]);
            turns.push(rerun::RotationAxisAngle::new(
                [0.0, 0.0, 1.0],
                rerun::Angle::from_radians((b - a).angle() as f32),
            ));
        } else {
            c_centres.push(centre);
            radii.push((o.iter().map(|p| p.distance(c)).sum::<f64>() / n) as f32);
        }
    }
    (
        rerun::Boxes3D::from_centers_and_half_sizes(centres, halves)
            .with_rotation_axis_angles(turns)
            .with_fill_mode(rerun::FillMode::Solid),
        rerun::Cylinders3D::from_lengths_and_radii(vec![height_m; radii.len()], radii)
            .with_centers(c_centres),
    )
}

/// The layout's blueprint as log messages, built once per layout and process.
///
/// rerun 0.36.3 builds a blueprint's messages in an in-memory recording stream whose sink
/// storage holds the stream itself (`MemorySinkStorage::rec`), so the stream and its two
/// threads (`ChunkBatcher`, `RecordingStream`) never end: `with_default_blueprint` on every
/// recording leaked two threads per recorded trial. Built once, the leak is bounded (two
/// layouts), and each recording gets a copy of the messages.
fn blueprint_msgs(has_camera: bool) -> Result<Vec<rerun::log::LogMsg>, String> {
    static LAYOUTS: [OnceLock<Result<Vec<rerun::log::LogMsg>, String>>; 2] =
        [OnceLock::new(), OnceLock::new()];
    LAYOUTS[usize::from(has_camera)]
        .get_or_init(|| {
            let (memory, storage) = rerun::RecordingStreamBuilder::new("doorsim")
                .memory()
                .map_err(|e| e.to_string())?;
            let activation = rerun::blueprint::BlueprintActivation {
                make_active: false,
                make_default: true,
            };
            blueprint(has_camera)
                .send(&memory, activation)
                .map_err(|e| e.to_string())?;
            memory.flush_blocking().map_err(|e| e.to_string())?;
            // Only the blueprint's store and its activation, not the memory stream's own.
            Ok(storage
                .take()
                .into_iter()
                .filter(|msg| msg.store_id().kind() == rerun::StoreKind::Blueprint)
                .collect())
        })
        .clone()
}

/// The trial's identity, sampled parameters and outcome as recording properties, which the
/// viewer's selection panel shows for the recording: what an engineer needs to know
/// before looking at the trial, and to rerun it (`doorsim run ... --trial K`).
fn trial_properties(r: &TrialResult) -> rerun::AnyValues {
    use rerun::components::{Scalar, Text};
    let text = |v: &str| [Text::from(v)];
    let reason = r
        .reason
        .as_ref()
        .map_or_else(|| "-".to_string(), ToString::to_string);
    // Localisation error at the start: believed minus true, in the map.
    let (b, t) = (r.believed_start, r.start);
    let error = Pose2::new(
        b.x - t.x,
        b.y - t.y,
        doorsim_msgs::normalize_angle(b.theta - t.theta),
    );
    rerun::AnyValues::default()
        .with_component::<Text>("scenario", text(&r.scenario))
        .with_component::<Text>("pipeline", text(r.pipeline.name()))
        .with_component::<Scalar>("trial", [r.trial as f64])
        .with_component::<Text>("seed", text(&r.seed.to_string()))
        .with_component::<Text>(
            "outcome",
            text(if r.outcome == Outcome::Success {
                "success"
            } else {
                "failure"
            }),
        )
        .with_component::<Text>("reason", text(&reason))
        .with_component::<Text>("ended_in_stage", text(&r.stage))
        .with_component::<Scalar>("time_s", [r.time_s])
        .with_component::<Scalar>("door_angle_deg", [r.door_angle_deg])
        .with_component::<Scalar>("start_x_m", [r.start.x])
        .with_component::<Scalar>("start_y_m", [r.start.y])
        .with_component::<Scalar>("start_yaw_deg", [r.start.theta.to_degrees()])
        .with_component::<Scalar>("start_error_x_m", [error.x])
        .with_component::<Scalar>("start_error_y_m", [error.y])
        .with_component::<Scalar>("start_error_yaw_deg", [error.theta.to_degrees()])
}

/// The recording of one trial, written to a temporary name until it ends.
pub struct TrialRecorder {
    rec: rerun::RecordingStream,
    partial_path: PathBuf,
    dir: PathBuf,
    decimate: u32,
    ticks: u32,
    last_stage: Option<StageName>,
    camera_frames: u32,
    wants_camera: bool,
    errors: LogErrors,
    /// Entities the stack drew at the previous tick, and at this one: what it stops
    /// drawing is cleared, so no overlay outlives what it shows.
    drawn_before: BTreeSet<String>,
    drawn_now: BTreeSet<String>,
    /// The true, believed and odometry paths so far, map frame, metres.
    trails: [Vec<[f32; 2]>; 3],
}

/// Control ticks between two logs of the growing trails (each log holds the whole path).
const TRAIL_EVERY_TICKS: u32 = 10;
/// The trails' entities, in the order of `TrialRecorder::trails`, and their colours.
const TRAILS: [(&str, Rgba); 3] = [
    ("world/map/trail/true", Rgba::GREEN),
    ("world/map/trail/believed", Rgba::MAGENTA),
    ("world/map/trail/odometry", Rgba::GREY),
];

/// Logging errors, counted and reported once when the recording closes.
#[derive(Debug, Default)]
struct LogErrors {
    count: u32,
    first: Option<String>,
}

impl LogErrors {
    fn note<T, E: std::fmt::Display>(&mut self, result: Result<T, E>) {
        if let Err(e) = result {
            self.count += 1;
            self.first.get_or_insert_with(|| e.to_string());
        }
    }
}

impl TrialRecorder {
    /// Starts the recording of one trial in `dir`.
    pub fn create(
        dir: &Path,
        scenario: &str,
        pipeline: Pipeline,
        trial: u64,
        seed: u64,
        decimate: u32,
        has_camera: bool,
    ) -> Result<Self, RecordError> {
        let partial_path = dir.join(format!(
            "{scenario}__{}__trial{trial:05}.rrd.partial",
            pipeline.name()
        ));
        let sdk = |e: &dyn std::fmt::Display| RecordError::Sdk {
            path: partial_path.clone(),
            message: e.to_string(),
        };
        std::fs::create_dir_all(dir).map_err(|source| RecordError::Io {
            path: dir.to_path_buf(),
            source,
        })?;
        let rec = rerun::RecordingStreamBuilder::new("doorsim")
            // No "/" in the id: the viewer takes one for a path and asks to migrate it.
            .recording_id(format!(
                "{scenario}__{}__trial{trial:05}__seed{seed:016x}",
                pipeline.name()
            ))
            .save(&partial_path)
            .map_err(|e| sdk(&e))?;
        for msg in blueprint_msgs(has_camera).map_err(|e| sdk(&e))? {
            rec.record_msg(msg);
        }
        // Reproducible files: simulated time only, no wall-clock or tick timelines.
        rec.set_log_time_enabled(false);
        rec.set_log_tick_enabled(false);
        Ok(Self {
            rec,
            partial_path,
            dir: dir.to_path_buf(),
            decimate: decimate.max(1),
            ticks: 0,
            last_stage: None,
            camera_frames: 0,
            wants_camera: has_camera,
            errors: LogErrors::default(),
            drawn_before: BTreeSet::new(),
            drawn_now: BTreeSet::new(),
            trails: Default::default(),
        })
    }

    /// Logs the static scene: world axes, the map's shapes, the door-database prior, and
    /// the robot's footprint and laser mount (`None` when the stack reads no LiDAR).
    fn log_scene(&mut self, scene: &SceneView<'_>) {
        self.log_scene_3d(scene);
        let rec = &self.rec;
        self.errors
            .note(rec.log_static("world", &rerun::ViewCoordinates::FLU()));
        let goal = scene.goal_in_map;
        let circle: Vec<[f32; 2]> = (0..=48)
            .map(|k| {
                let a = f64::from(k) * std::f64::consts::TAU / 48.0;
                xy(goal + Point2::from_angle(a).scale(scene.goal_radius_m))
            })
            .collect();
        self.errors.note(
            rec.log_static(
                "world/map/goal",
                &rerun::LineStrips2D::new([circle])
                    .with_colors([colour(Rgba::GREEN)])
                    .with_labels(["goal"]),
            ),
        );
        // Headings: an arrow along each pose's x axis, carried by its transform.
        for (path, c) in [
            ("world/robot/heading", Rgba::GREEN),
            ("world/believed/heading", Rgba::MAGENTA),
            ("world/odometry/heading", Rgba::GREY),
        ] {
            self.errors.note(rec.log_static(
                path,
                &rerun::Arrows2D::from_vectors([[0.5, 0.0]]).with_colors([colour(c)]),
            ));
        }
        // Rerun's 2D views draw y down; the map is REP-103 (y left of x, so up on a page).
        // The top view looks at `world` from the root through this mirror, so the map
        // shows x right and y up, and left- and right-hinged doors as they are.
        self.errors.note(rec.log_static(
            "world",
            &rerun::Transform3D::from_scale(WORLD_IN_TOP_VIEW_SCALE),
        ));
        for kind in [SurfaceKind::Wall, SurfaceKind::Frame, SurfaceKind::Obstacle] {
            let strips: Vec<Vec<[f32; 2]>> = scene
                .outlines
                .iter()
                .filter(|(s, _)| s.kind == kind)
                .map(|(_, o)| closed(o.clone()))
                .collect();
            if !strips.is_empty() {
                self.errors.note(rec.log_static(
                    format!("world/map/{}", kind.name()),
                    &rerun::LineStrips2D::new(strips).with_colors([colour(surface_colour(kind))]),
                ));
            }
        }
        let k = scene.door.keypoints_in_map(0.0);
        self.errors.note(
            rec.log_static(
                format!("world/map/door_db/{}", scene.door.id),
                &rerun::LineStrips2D::new([vec![xy(k.hinge), xy(k.lock)]])
                    .with_colors([colour(Rgba::GREEN)])
                    .with_labels([format!("{} (database)", scene.door.id)]),
            ),
        );
        for (path, colour_of) in [
            ("world/robot/footprint", Rgba::GREEN),
            ("world/believed/footprint", Rgba::MAGENTA),
            ("world/odometry/footprint", Rgba::GREY),
        ] {
            self.errors.note(
                rec.log_static(
                    path,
                    &rerun::LineStrips2D::new([closed(scene.footprint_in_base.to_vec())])
                        .with_colors([colour(colour_of)]),
                ),
            );
        }
        if let Some(base_from_laser) = scene.base_from_laser {
            self.errors
                .note(rec.log_static("world/robot/laser", &transform(base_from_laser)));
        }
    }

    /// Logs one control tick.
    /// The stack's door estimate against the truth, both relative to the robot: the mean
    /// hinge/lock/corner distance (metres) and the opening-angle error (degrees).
    fn log_estimate_error(&mut self, view: &TickView<'_>, stack: &dyn RobotStack) {
        let (Some(estimate), Some(truth)) =
            (stack.status().estimate, view.observations.truth.as_ref())
        else {
            return;
        };
        let true_in_base = view
            .observations
            .door
            .keypoints_in_map(truth.door.opening_angle_rad)
            .transformed(&truth.map_from_base.inverse());
        let error_m = estimate.keypoints_in_base.mean_distance(&true_in_base);
        let angle_error_deg =
            (estimate.opening_angle_rad - truth.door.opening_angle_rad).to_degrees();
        for (path, value) in [
            ("plot/estimate_error/keypoints_m", error_m),
            ("plot/estimate_error/opening_angle_deg", angle_error_deg),
        ] {
            self.errors
                .note(self.rec.log(path, &rerun::Scalars::single(value)));
        }
    }

    /// The 3D view's static world and robot body: the renderer's scene mesh (what the
    /// camera sees) in `world/3d/scene`, the footprint as a prism under `world/robot`.
    fn log_scene_3d(&mut self, scene: &SceneView<'_>) {
        self.errors.note(
            self.rec
                .log_static("world/3d/scene", &mesh3d(scene.static_mesh)),
        );
        let (boxes, cylinders) = prisms(&[scene.footprint_in_base], ROBOT_HEIGHT_M);
        let green = [colour(Rgba::GREEN)];
        self.errors.note(
            self.rec
                .log_static("world/robot/body3d/box", &boxes.with_colors(green)),
        );
        self.errors.note(
            self.rec
                .log_static("world/robot/body3d/cylinder", &cylinders.with_colors(green)),
        );
    }

    /// The true, believed and odometry paths so far, as line strips in the map.
    fn log_trails(&mut self) {
        for ((path, c), trail) in TRAILS.iter().zip(&self.trails) {
            self.errors.note(
                self.rec.log(
                    *path,
                    &rerun::LineStrips2D::new([trail.clone()])
                        .with_colors([colour(*c)])
                        .with_radii([0.01]),
                ),
            );
        }
    }

    fn log_tick(&mut self, view: &TickView<'_>) {
        let rec = &self.rec;
        rec.set_duration_secs(TIMELINE, view.time_s);
        self.errors
            .note(rec.log("world/robot", &transform(view.map_from_base)));
        self.errors
            .note(rec.log("world/believed", &transform(view.believed_map_from_base)));
        self.errors
            .note(rec.log("world/odometry", &transform(view.odometry_map_from_base)));
        let poses = [
            view.map_from_base,
            view.believed_map_from_base,
            view.odometry_map_from_base,
        ];
        for (trail, pose) in self.trails.iter_mut().zip(poses) {
            trail.push(xy(pose.translation()));
        }
        if self.ticks.is_multiple_of(TRAIL_EVERY_TICKS) {
            self.log_trails();
        }
        let (leaf3d, _) = prisms(&[view.leaf_outline], LEAF_HEIGHT_M);
        self.errors.note(self.rec.log(
            "world/3d/door/leaf",
            &leaf3d.with_colors([colour(Rgba::ORANGE)]),
        ));
        let rec = &self.rec;
        self.errors.note(
            rec.log(
                "world/map/door/leaf",
                &rerun::LineStrips2D::new([closed(view.leaf_outline.to_vec())])
                    .with_colors([colour(Rgba::ORANGE)]),
            ),
        );
        if let Some(scan) = view.observations.scan.as_ref()
            && self.ticks.is_multiple_of(self.decimate)
        {
            let (points, colours): (Vec<[f32; 2]>, Vec<rerun::Color>) = scan
                .points()
                .map(|(i, p)| {
                    let label = scan.labels.get(i).copied().unwrap_or(BeamLabel::Nothing);
                    (xy(p), colour(label_colour(label)))
                })
                .unzip();
            self.errors.note(
                rec.log(
                    "world/robot/laser/scan",
                    &rerun::Points2D::new(points)
                        .with_colors(colours)
                        .with_radii([0.025]),
                ),
            );
        }
        if let Some(reading) = view.observations.sonar.as_ref()
            && self.ticks.is_multiple_of(self.decimate)
        {
            let (cones, colours) = sonar_cones(reading);
            self.errors.note(rec.log(
                "world/robot/sonar/cones",
                &rerun::LineStrips2D::new(cones).with_colors(colours),
            ));
        }
        self.ticks += 1;
        let scalars = [
            ("plot/door_angle_deg", view.door_angle_rad.to_degrees()),
            ("plot/cmd/linear_mps", view.commands.base.v_mps),
            ("plot/cmd/angular_radps", view.commands.base.omega_radps),
            ("plot/wheels/left_mps", view.wheels.left_mps),
            ("plot/wheels/right_mps", view.wheels.right_mps),
            ("plot/stage", f64::from(view.stage as u8)),
        ];
        for (path, value) in scalars {
            self.errors
                .note(rec.log(path, &rerun::Scalars::single(value)));
        }
        if let Some(c) = view.clearance_m {
            self.errors
                .note(rec.log("plot/clearance_to_frame_m", &rerun::Scalars::single(c)));
        }
        if self.last_stage != Some(view.stage) {
            let name = view.stage.as_str();
            self.errors
                .note(rec.log("state/stage", &rerun::StateChange::single(name)));
            self.errors
                .note(rec.log("log/stage", &rerun::TextLog::new(format!("stage → {name}"))));
            self.last_stage = Some(view.stage);
        }
        if let Some(arm) = view.observations.arm.as_ref() {
            self.log_arm(arm);
        }
    }

    /// The arm's tip in the top view (red while it touches something, with a line from
    /// the base) and its contact force and height as plots.
    fn log_arm(&mut self, arm: &doorsim_msgs::ArmState) {
        let rec = &self.rec;
        let [x, y, z] = arm.tip_in_base_m;
        let touching = arm.force_n > 0.0;
        let c = colour(if touching { Rgba::RED } else { Rgba::GREY });
        self.errors.note(
            rec.log(
                "world/robot/arm/tip",
                &rerun::Points2D::new([[x as f32, y as f32]])
                    .with_colors([c])
                    .with_radii([0.02]),
            ),
        );
        self.errors.note(rec.log(
            "world/robot/arm/reach",
            &rerun::LineStrips2D::new([[[0.0f32, 0.0], [x as f32, y as f32]]]).with_colors([c]),
        ));
        for (path, value) in [
            ("plot/arm/force_n", arm.force_n),
            ("plot/arm/tip_height_m", z),
        ] {
            self.errors
                .note(rec.log(path, &rerun::Scalars::single(value)));
        }
    }

    /// Logs a camera frame with its pan-tilt transforms and pinhole (every `decimate`-th).
    fn log_camera_frame(
        &mut self,
        time_s: f64,
        frame: &doorsim_render::Frame,
        k: &doorsim_render::Intrinsics,
        head: &doorsim_render::PanTilt,
    ) {
        let first = self.camera_frames == 0;
        self.camera_frames += 1;
        if !(self.camera_frames - 1).is_multiple_of(self.decimate) {
            return;
        }
        let rec = &self.rec;
        rec.set_duration_secs(TIMELINE, time_s);
        if first {
            // Rerun puts pixel corners at integers, so its principal point is ours + ½.
            self.errors.note(
                rec.log_static(
                    CAMERA_ENTITY,
                    &rerun::Pinhole::from_focal_length_and_resolution(
                        [k.fx as f32, k.fy as f32],
                        [k.width as f32, k.height as f32],
                    )
                    .with_principal_point([(k.cx + 0.5) as f32, (k.cy + 0.5) as f32]),
                ),
            );
        }
        self.errors
            .note(rec.log("world/robot/pan", &transform3(head.base_from_pan())));
        self.errors
            .note(rec.log("world/robot/pan/tilt", &transform3(head.pan_from_tilt())));
        self.errors.note(rec.log(
            CAMERA_ENTITY,
            &transform3(head.tilt_from_camera() * doorsim_render::camera_from_optical()),
        ));
        self.errors.note(rec.log(
            format!("{CAMERA_ENTITY}/grey"),
            &rerun::Image::from_l8(frame.grey.clone(), [frame.width, frame.height]),
        ));
        if frame.rgb.len() == 3 * frame.grey.len() {
            self.errors.note(
                rec.log(
                    format!("{CAMERA_ENTITY}/colour"),
                    &rerun::Image::from_rgb24(frame.rgb.clone(), [frame.width, frame.height])
                        .with_draw_order(-9.0),
                ),
            );
        }
        let mm: Vec<u8> = frame
            .depth_mm()
            .into_iter()
            .flat_map(u16::to_le_bytes)
            .collect();
        self.errors.note(rec.log(
            format!("{CAMERA_ENTITY}/depth"),
            &rerun::DepthImage::from_gray16(mm, [frame.width, frame.height]).with_meter(1000.0),
        ));
    }

    /// Logs a line of text at `path` under `log/`.
    fn log_text(&mut self, time_s: f64, path: &str, text: &str) {
        self.rec.set_duration_secs(TIMELINE, time_s);
        self.errors.note(self.rec.log(
            format!("log/{path}"),
            &rerun::TextLog::new(text).with_level(rerun::TextLogLevel::WARN),
        ));
    }

    /// Logs a contact that began.
    fn log_contact(&mut self, time_s: f64, surface: SurfaceKind, point_in_map: Point2) {
        self.rec.set_duration_secs(TIMELINE, time_s);
        self.errors.note(
            self.rec.log(
                "log/contacts",
                &rerun::TextLog::new(format!(
                    "contact with {} at ({:.3}, {:.3}) m",
                    surface.name(),
                    point_in_map.x,
                    point_in_map.y
                ))
                .with_level(rerun::TextLogLevel::WARN),
            ),
        );
        self.errors.note(
            self.rec.log(
                "world/map/contacts",
                &rerun::Points2D::new([xy(point_in_map)])
                    .with_colors([colour(Rgba::RED)])
                    .with_radii([0.03]),
            ),
        );
    }

    /// Logs the outcome, closes the file and gives it its final name.
    fn close(mut self, result: &TrialResult) -> Result<PathBuf, RecordError> {
        self.rec.set_duration_secs(TIMELINE, result.time_s);
        self.log_trails();
        if let Some(c) = &result.collision {
            // The collision that ended the trial, large and labelled.
            self.errors.note(
                self.rec.log(
                    "world/map/ending_collision",
                    &rerun::Points2D::new([xy(c.point_in_map)])
                        .with_colors([colour(Rgba::RED)])
                        .with_radii([0.12])
                        .with_labels([format!(
                            "collision: {} at {:.2} s",
                            c.surface.name(),
                            c.time_s
                        )]),
                ),
            );
        }
        self.errors.note(self.rec.send_recording_name(format!(
            "{} {} trial {}",
            result.scenario,
            result.pipeline.name(),
            result.trial
        )));
        self.errors
            .note(self.rec.send_property("trial", &trial_properties(result)));
        let text = match &result.reason {
            None => "outcome: success".to_string(),
            Some(reason) => format!("outcome: failure ({reason})"),
        };
        let level = if result.outcome == Outcome::Success {
            rerun::TextLogLevel::INFO
        } else {
            rerun::TextLogLevel::ERROR
        };
        self.errors.note(
            self.rec
                .log("log/outcome", &rerun::TextLog::new(text).with_level(level)),
        );
        if let Some(first) = self.errors.first.take() {
            return Err(RecordError::Logging {
                path: self.partial_path.clone(),
                count: self.errors.count,
                first,
            });
        }
        self.rec.flush_blocking().map_err(|e| RecordError::Sdk {
            path: self.partial_path.clone(),
            message: e.to_string(),
        })?;
        let Self {
            rec,
            partial_path,
            dir,
            ..
        } = self;
        drop(rec);
        let path = dir.join(recording_name(result));
        std::fs::rename(&partial_path, &path).map_err(|source| RecordError::Io {
            path: path.clone(),
            source,
        })?;
        Ok(path)
    }
}

impl TrialObserver for TrialRecorder {
    fn scene(&mut self, scene: &SceneView<'_>) {
        self.log_scene(scene);
    }

    fn tick(&mut self, view: &TickView<'_>, stack: &dyn RobotStack) {
        self.log_tick(view);
        self.log_estimate_error(view, stack);
        stack.draw(self);
        let stale: Vec<String> = self
            .drawn_before
            .difference(&self.drawn_now)
            .cloned()
            .collect();
        for path in stale {
            self.errors.note(self.rec.log(path, &rerun::Clear::flat()));
        }
        self.drawn_before = std::mem::take(&mut self.drawn_now);
    }

    fn camera_frame(
        &mut self,
        time_s: f64,
        image: &doorsim_render::Frame,
        nominal: &doorsim_render::Intrinsics,
        head: &doorsim_render::PanTilt,
    ) {
        self.log_camera_frame(time_s, image, nominal, head);
    }

    fn contact(&mut self, time_s: f64, surface: SurfaceKind, point_in_map: Point2) {
        self.log_contact(time_s, surface, point_in_map);
    }

    fn text(&mut self, time_s: f64, path: &str, text: &str) {
        self.log_text(time_s, path, text);
    }

    fn wants_camera(&self) -> bool {
        self.wants_camera
    }

    fn finish(self: Box<Self>, result: &TrialResult) -> Result<PathBuf, ObserverError> {
        Ok(self.close(result)?)
    }
}

/// Where overlays drawn in image coordinates go: over the grey camera image.
const CAMERA_IMAGE_OVERLAYS: &str = "world/robot/pan/tilt/camera/grey";

impl Canvas for TrialRecorder {
    fn draw(&mut self, frame: DrawFrame, path: &str, shape: Shape) {
        let root = match frame {
            DrawFrame::Map => "world/map",
            DrawFrame::Base => "world/robot",
            DrawFrame::Laser => "world/robot/laser",
            DrawFrame::Image => CAMERA_IMAGE_OVERLAYS,
        };
        // Text goes to the log, which keeps its history; everything else is an overlay.
        match &shape {
            Shape::Text(_) => {}
            Shape::Scalar(_) => {
                self.drawn_now.insert(format!("plot/{path}"));
            }
            _ => {
                self.drawn_now.insert(format!("{root}/{path}"));
            }
        }
        let rec = &self.rec;
        let logged = match shape {
            Shape::Points {
                points,
                colour: c,
                radius_m,
                labels,
            } => {
                let mut points2d = rerun::Points2D::new(points.into_iter().map(xy))
                    .with_colors([colour(c)])
                    .with_radii([radius_m as f32]);
                if !labels.is_empty() {
                    points2d = points2d.with_labels(labels);
                }
                rec.log(format!("{root}/{path}"), &points2d)
            }
            Shape::Lines { strips, colour: c } => rec.log(
                format!("{root}/{path}"),
                &rerun::LineStrips2D::new(
                    strips
                        .into_iter()
                        .map(|s| s.into_iter().map(xy).collect::<Vec<_>>()),
                )
                .with_colors([colour(c)]),
            ),
            Shape::Text(text) => rec.log(format!("log/{path}"), &rerun::TextLog::new(text)),
            Shape::Scalar(value) => rec.log(format!("plot/{path}"), &rerun::Scalars::single(value)),
        };
        self.errors.note(logged);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Where the 2D top view draws a map point: the world's scale, then the view's own
    /// convention (x right, y down on screen), as (screen right, screen up).
    fn on_screen(p_in_map: [f32; 2]) -> [f32; 2] {
        let [sx, sy, _] = WORLD_IN_TOP_VIEW_SCALE;
        let view = [sx * p_in_map[0], sy * p_in_map[1]];
        [view[0], -view[1]]
    }

    #[test]
    fn sonar_cones_reach_an_echo_or_the_maximum_range() {
        let spec = doorsim_msgs::SonarSpec::nomad200();
        let mut reading = SonarReading::unfired(&spec);
        reading.ranges_m[0] = 1.0;
        let (cones, colours) = sonar_cones(&reading);
        assert_eq!((cones.len(), colours.len()), (16, 16));
        let far = |cone: &Vec<[f32; 2]>| {
            cone.iter()
                .map(|p| f64::from(p[0]).hypot(f64::from(p[1])))
                .fold(0.0, f64::max)
        };
        // Transducer 0 looks along +x from 0.23 m: its wedge ends 1 m further out.
        assert!((far(&cones[0]) - 1.23).abs() < 1e-3, "{}", far(&cones[0]));
        assert!(far(&cones[1]) > 6.0, "no echo: drawn to the maximum range");
        assert_eq!(cones[0].first(), cones[0].last(), "closed");
        assert_ne!(colours[0], colours[1]);
    }

    #[test]
    fn regression_the_top_view_showed_the_rep103_map_upside_down() {
        // REP-103: +y is left of +x, i.e. up on a page whose x points right.
        assert_eq!(on_screen([1.0, 0.0]), [1.0, 0.0]);
        assert_eq!(on_screen([0.0, 1.0]), [0.0, 1.0]);
        // A counter-clockwise turn in the map stays counter-clockwise on screen, so a
        // left-hinged door does not look right-hinged.
        let (a, b) = (on_screen([1.0, 0.0]), on_screen([0.0, 1.0]));
        assert!(a[0] * b[1] - a[1] * b[0] > 0.0);
    }
}

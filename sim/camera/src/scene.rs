//! What the camera sees of the live world: every shape of the simulation extruded into
//! the renderer's 3D mesh, plus the scenario's windows and stairs.

use doorsim_msgs::{DoorEntry, Point2};
use doorsim_render::{
    Fixtures, Heights, Lighting, Materials, Mesh, ShapeKind, build_moving_mesh, build_static_mesh,
};
use doorsim_sim::{Sim, SurfaceKind};

/// What a camera sees beyond the 2D world's shapes.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneConfig {
    /// Materials per kind of surface.
    pub materials: Materials,
    /// Heights of the extruded world.
    pub heights: Heights,
    /// Lights: the preset's, the lamps, and one per window. Exposure is the camera's.
    pub lighting: Lighting,
    /// Windows and stairs.
    pub fixtures: Fixtures,
    /// The world's obstacles from this index on are the stairs' footprints, drawn as
    /// steps rather than boxes.
    pub first_stairs_obstacle: usize,
    /// Heights of the obstacles before it, metres (`heights.obstacle_m` where unset).
    pub obstacle_heights_m: Vec<f32>,
}

impl Default for SceneConfig {
    fn default() -> Self {
        Self {
            materials: Materials::default(),
            heights: Heights::default(),
            lighting: Lighting::default(),
            fixtures: Fixtures::default(),
            first_stairs_obstacle: usize::MAX,
            obstacle_heights_m: Vec::new(),
        }
    }
}

/// The 3D scene of the live world: every shape extruded, leaves at their current angle,
/// the scenario's windows and stairs (whose obstacle footprints are not drawn as boxes).
pub fn scene_mesh(sim: &Sim, scene: &SceneConfig) -> Mesh {
    let mut mesh = static_scene_mesh(sim, scene);
    mesh.append(&moving_scene_mesh(sim, scene));
    mesh
}

/// Height of a person, metres.
const PERSON_HEIGHT_M: f32 = 1.75;

/// The part of [`scene_mesh`] that does not move during a trial: all but the leaves and
/// their handles.
pub fn static_scene_mesh(sim: &Sim, scene: &SceneConfig) -> Mesh {
    let shapes: Vec<(ShapeKind, Vec<Point2>)> = sim
        .outlines_in_map()
        .into_iter()
        .filter_map(|(surface, outline)| {
            let kind = match surface.kind {
                SurfaceKind::Wall => ShapeKind::Wall,
                SurfaceKind::Frame => ShapeKind::Frame,
                SurfaceKind::Obstacle if surface.index as usize >= scene.first_stairs_obstacle => {
                    return None;
                }
                SurfaceKind::Obstacle => scene
                    .obstacle_heights_m
                    .get(surface.index as usize)
                    .map_or(ShapeKind::Obstacle, |h| ShapeKind::ObstacleOfHeight(*h)),
                SurfaceKind::DoorLeaf | SurfaceKind::Robot | SurfaceKind::Person => return None,
            };
            Some((kind, outline))
        })
        .collect();
    let doors: Vec<&DoorEntry> = (0..sim.door_count())
        .filter_map(|i| sim.door_entry(i))
        .collect();
    build_static_mesh(
        &shapes,
        &doors,
        &scene.fixtures,
        &scene.materials,
        &scene.heights,
    )
}

/// The leaves at their current angles, their handles, and any person where it stands.
pub fn moving_scene_mesh(sim: &Sim, scene: &SceneConfig) -> Mesh {
    let leaves: Vec<(ShapeKind, Vec<Point2>)> = sim
        .outlines_in_map()
        .into_iter()
        .filter_map(|(surface, outline)| match surface.kind {
            SurfaceKind::DoorLeaf => Some((ShapeKind::Leaf, outline)),
            SurfaceKind::Person => Some((ShapeKind::ObstacleOfHeight(PERSON_HEIGHT_M), outline)),
            _ => None,
        })
        .collect();
    let doors: Vec<(DoorEntry, f64)> = (0..sim.door_count())
        .filter_map(|i| {
            Some((
                sim.door_entry(i)?.clone(),
                sim.door_truth(i)?.opening_angle_rad,
            ))
        })
        .collect();
    build_moving_mesh(&leaves, &doors, &scene.materials, &scene.heights)
}

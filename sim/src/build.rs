//! Pure geometry of a world: wall pieces with door openings cut out, frame profiles and
//! leaf placement, as oriented boxes in the map. No rapier here, so it is unit-testable.

use crate::spec::{ObstacleShape, WorldSpec};
use crate::world::{Surface, SurfaceKind};
use doorsim_msgs::{DoorEntry, MIN_FRAME_PIECE_M, Point2};

/// An oriented box in the map.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct MapBox {
    /// Centre in the map, metres.
    pub center: Point2,
    /// Half extents along the box axes, metres.
    pub half_extents: [f64; 2],
    /// Rotation of the box's x axis in the map, radians.
    pub angle_rad: f64,
    /// What the box is.
    pub surface: Surface,
}

/// A static shape of the world.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum StaticShape {
    /// An oriented box.
    Box(MapBox),
    /// An upright cylinder.
    Cylinder {
        center: Point2,
        radius_m: f64,
        surface: Surface,
    },
}

/// Gaps below this are not modelled as separate stop/casing pieces, metres.
const MIN_PIECE_M: f64 = MIN_FRAME_PIECE_M;

/// A wall piece between two points, with the ends extended by half the thickness where
/// they meet another wall piece at a shared vertex (so corners close), and flush at a free
/// end and where they meet a door jamb.
struct WallPiece {
    a: Point2,
    b: Point2,
    extend_a: bool,
    extend_b: bool,
}

/// Why a world cannot be laid out.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LayoutError {
    /// A door that lies in no wall.
    #[error(
        "door '{id}' does not lie in any wall: its hinge and lock must sit on a wall's centre line"
    )]
    DoorNotInWall {
        /// The door's id.
        id: String,
    },
}

/// All static shapes of a world.
pub(crate) fn static_shapes(spec: &WorldSpec) -> Result<Vec<StaticShape>, LayoutError> {
    let mut shapes = Vec::new();
    let mut door_used = vec![false; spec.doors.len()];
    for (wall_index, wall) in spec.walls.iter().enumerate() {
        let n = wall.points.len();
        let segment_count = if wall.closed { n } else { n.saturating_sub(1) };
        for s in 0..segment_count {
            let (a, b) = (wall.points[s], wall.points[(s + 1) % n]);
            let piece = WallPiece {
                a,
                b,
                extend_a: wall.closed || s > 0 || meets_other_wall(spec, wall_index, a),
                extend_b: wall.closed || s + 2 < n || meets_other_wall(spec, wall_index, b),
            };
            let mut pieces = vec![piece];
            for (door_index, door) in spec.doors.iter().enumerate() {
                let before = pieces.len();
                let mut cut_any = false;
                pieces = pieces
                    .into_iter()
                    .flat_map(|p| {
                        let (parts, cut) = cut_for_door(p, wall.thickness_m, &door.entry);
                        cut_any |= cut;
                        parts
                    })
                    .collect();
                door_used[door_index] |= cut_any || pieces.len() != before;
            }
            for piece in pieces {
                if let Some(b) = wall_box(&piece, wall.thickness_m, wall_index) {
                    shapes.push(StaticShape::Box(b));
                }
            }
        }
    }
    for (door_index, door) in spec.doors.iter().enumerate() {
        if !door_used[door_index] {
            return Err(LayoutError::DoorNotInWall {
                id: door.entry.id.clone(),
            });
        }
        shapes.extend(
            frame_boxes(&door.entry, door_index)
                .into_iter()
                .map(StaticShape::Box),
        );
    }
    for (index, obstacle) in spec.obstacles.iter().enumerate() {
        let surface = Surface {
            kind: SurfaceKind::Obstacle,
            index: index as u32,
        };
        let center = obstacle.map_from_obstacle.translation();
        shapes.push(match obstacle.shape {
            ObstacleShape::Box { size_m } => StaticShape::Box(MapBox {
                center,
                half_extents: [0.5 * size_m[0], 0.5 * size_m[1]],
                angle_rad: obstacle.map_from_obstacle.theta,
                surface,
            }),
            ObstacleShape::Cylinder { radius_m } => StaticShape::Cylinder {
                center,
                radius_m,
                surface,
            },
        });
    }
    Ok(shapes)
}

/// Splits a wall piece around a door's frame when the door sits in it.
/// Returns the remaining pieces and whether the door's opening overlapped this piece.
/// Closeness under which two wall vertices count as one corner, metres.
const SHARED_VERTEX_M: f64 = 1e-6;

/// Whether `vertex`, an end of wall `wall_index`, is also a vertex of another wall (two
/// open polylines meeting in a corner): there both pieces extend so the corner closes.
fn meets_other_wall(spec: &WorldSpec, wall_index: usize, vertex: Point2) -> bool {
    spec.walls
        .iter()
        .enumerate()
        .filter(|(i, _)| *i != wall_index)
        .flat_map(|(_, w)| w.points.iter())
        .any(|p| p.distance(vertex) < SHARED_VERTEX_M)
}

fn cut_for_door(piece: WallPiece, thickness_m: f64, door: &DoorEntry) -> (Vec<WallPiece>, bool) {
    let Some(dir) = (piece.b - piece.a).normalized() else {
        return (vec![piece], false);
    };
    let axis = door.axis();
    let len = piece.a.distance(piece.b);
    let parallel = dir.cross(axis).abs() < 0.02;
    let g = &door.geometry;
    let reach = 0.5 * thickness_m + (g.frame_inside_y() - g.frame_outside_y()) + 0.05;
    let off_line = |p: Point2| (p - piece.a).cross(dir).abs();
    if !parallel || off_line(door.hinge) > reach || off_line(door.lock) > reach {
        return (vec![piece], false);
    }
    let outer = g.jamb_width + g.frame_wall_gap;
    let t_hinge = (door.to_map(Point2::new(-outer, 0.0)) - piece.a).dot(dir);
    let t_lock = (door.to_map(Point2::new(door.width() + outer, 0.0)) - piece.a).dot(dir);
    let (t0, t1) = (t_hinge.min(t_lock), t_hinge.max(t_lock));
    if t1 <= 0.0 || t0 >= len {
        return (vec![piece], false);
    }
    let mut parts = Vec::with_capacity(2);
    if t0 > MIN_PIECE_M {
        parts.push(WallPiece {
            a: piece.a,
            b: piece.a + dir.scale(t0),
            extend_a: piece.extend_a,
            extend_b: false,
        });
    }
    if len - t1 > MIN_PIECE_M {
        parts.push(WallPiece {
            a: piece.a + dir.scale(t1),
            b: piece.b,
            extend_a: false,
            extend_b: piece.extend_b,
        });
    }
    (parts, true)
}

fn wall_box(piece: &WallPiece, thickness_m: f64, wall_index: usize) -> Option<MapBox> {
    let dir = (piece.b - piece.a).normalized()?;
    let half_t = 0.5 * thickness_m;
    let a = piece.a - dir.scale(if piece.extend_a { half_t } else { 0.0 });
    let b = piece.b + dir.scale(if piece.extend_b { half_t } else { 0.0 });
    Some(MapBox {
        center: (a + b).scale(0.5),
        half_extents: [0.5 * a.distance(b), half_t],
        angle_rad: dir.angle(),
        surface: Surface {
            kind: SurfaceKind::Wall,
            index: wall_index as u32,
        },
    })
}

/// The frame of a door: jambs, stops and casings (canonical rectangles placed in the map).
pub(crate) fn frame_boxes(door: &DoorEntry, door_index: usize) -> Vec<MapBox> {
    let rects = door.frame_rects();
    rects
        .into_iter()
        .map(|[x0, x1, y0, y1]| MapBox {
            center: door.to_map(Point2::new(0.5 * (x0 + x1), 0.5 * (y0 + y1))),
            half_extents: [0.5 * (x1 - x0), 0.5 * (y1 - y0)],
            angle_rad: door.axis().angle(),
            surface: Surface {
                kind: SurfaceKind::Frame,
                index: door_index as u32,
            },
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spec::{DoorDynamics, DoorSpec, WallSpec};
    use doorsim_msgs::{DoorGeometry, OpeningDirection};

    fn door() -> DoorSpec {
        DoorSpec {
            entry: DoorEntry {
                id: "d".into(),
                hinge: Point2::new(-0.45, 0.0),
                lock: Point2::new(0.45, 0.0),
                direction: OpeningDirection::Left,
                geometry: DoorGeometry {
                    width_inside: 0.88,
                    width_outside: 0.84,
                    hinge_offset: 0.01,
                    depth_inside: 0.0,
                    depth_outside: 0.03,
                    leaf_thickness: 0.04,
                    jamb_width: 0.06,
                    casing_width: 0.0,
                    casing_thickness: 0.0,
                    frame_wall_gap: 0.0,
                    handle_offset: 0.06,
                    handle_height: 1.05,
                },
            },
            dynamics: DoorDynamics {
                leaf_mass_kg: 20.0,
                hinge_damping_nms_per_rad: 0.0,
                hinge_friction_nm: 0.0,
                closer_stiffness_nm_per_rad: 0.0,
                max_opening_deg: 100.0,
                has_latch: true,
                handle: Default::default(),
            },
            opening_angle_rad: 0.0,
            latched: true,
        }
    }

    #[test]
    fn door_cuts_its_wall_into_two_flush_pieces() {
        let spec = WorldSpec {
            walls: vec![WallSpec {
                points: vec![Point2::new(-3.0, 0.0), Point2::new(3.0, 0.0)],
                thickness_m: 0.1,
                closed: false,
            }],
            doors: vec![door()],
            obstacles: vec![],
        };
        let shapes = static_shapes(&spec).unwrap_or_default();
        let walls: Vec<_> = shapes
            .iter()
            .filter_map(|s| match s {
                StaticShape::Box(b) if b.surface.kind == SurfaceKind::Wall => Some(b),
                _ => None,
            })
            .collect();
        assert_eq!(walls.len(), 2);
        // Left piece runs from the free end -3.0 to the hinge jamb's outer edge -0.51.
        let left = walls[0];
        assert!(
            (left.center.x - 0.5 * (-3.0 - 0.51)).abs() < 1e-9,
            "{left:?}"
        );
        assert!((left.half_extents[0] - 0.5 * (3.0 - 0.51)).abs() < 1e-9);
    }

    fn wall_boxes(spec: &WorldSpec) -> Vec<MapBox> {
        static_shapes(spec)
            .unwrap_or_default()
            .into_iter()
            .filter_map(|s| match s {
                StaticShape::Box(b) if b.surface.kind == SurfaceKind::Wall => Some(b),
                _ => None,
            })
            .collect()
    }

    fn x_range(b: &MapBox) -> (f64, f64) {
        let (c, s) = (b.angle_rad.cos().abs(), b.angle_rad.sin().abs());
        let half_x = b.half_extents[0] * c + b.half_extents[1] * s;
        (b.center.x - half_x, b.center.x + half_x)
    }

    #[test]
    fn regression_free_wall_end_stopped_half_a_thickness_beyond_its_vertex() {
        let spec = WorldSpec {
            walls: vec![WallSpec {
                points: vec![
                    Point2::new(0.0, 0.0),
                    Point2::new(2.0, 0.0),
                    Point2::new(2.0, 2.0),
                ],
                thickness_m: 0.2,
                closed: false,
            }],
            doors: vec![],
            obstacles: vec![],
        };
        let walls = wall_boxes(&spec);
        assert_eq!(walls.len(), 2);
        // Free end at x = 0 stops at the vertex; the inner corner at x = 2 closes (+0.1).
        let (x0, x1) = x_range(&walls[0]);
        assert!(x0.abs() < 1e-9 && (x1 - 2.1).abs() < 1e-9, "{x0} {x1}");
        // The second piece's free end at y = 2 stops there too.
        let top = walls[1].center.y + walls[1].half_extents[0];
        assert!((top - 2.0).abs() < 1e-9, "{top}");
    }

    #[test]
    fn two_open_walls_sharing_a_vertex_close_their_corner() {
        let wall = |points: Vec<Point2>| WallSpec {
            points,
            thickness_m: 0.2,
            closed: false,
        };
        let spec = WorldSpec {
            walls: vec![
                wall(vec![Point2::new(0.0, 0.0), Point2::new(2.0, 0.0)]),
                wall(vec![Point2::new(2.0, 0.0), Point2::new(2.0, 2.0)]),
            ],
            doors: vec![],
            obstacles: vec![],
        };
        let walls = wall_boxes(&spec);
        let (x0, x1) = x_range(&walls[0]);
        assert!(x0.abs() < 1e-9 && (x1 - 2.1).abs() < 1e-9, "{x0} {x1}");
        let bottom = walls[1].center.y - walls[1].half_extents[0];
        assert!((bottom + 0.1).abs() < 1e-9, "{bottom}");
    }

    #[test]
    fn door_off_every_wall_is_an_error() {
        let mut d = door();
        d.entry.hinge.y = 2.0;
        d.entry.lock.y = 2.0;
        let spec = WorldSpec {
            walls: vec![WallSpec {
                points: vec![Point2::new(-3.0, 0.0), Point2::new(3.0, 0.0)],
                thickness_m: 0.1,
                closed: false,
            }],
            doors: vec![d],
            obstacles: vec![],
        };
        assert!(matches!(
            static_shapes(&spec),
            Err(LayoutError::DoorNotInWall { .. })
        ));
    }

    #[test]
    fn frame_has_jambs_and_outside_stops() {
        let d = door();
        let boxes = frame_boxes(&d.entry, 0);
        assert_eq!(boxes.len(), 4);
        // Left door in +x baseline swings to -y: the stops sit on +y (outside).
        assert!(boxes[2].center.y > 0.0);
    }
}

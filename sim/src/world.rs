//! The live world: rapier bodies for walls, frames, door leaves, obstacles and the robot,
//! stepped at a fixed time step.

use crate::arm::ArmBody;
use crate::build::{self, LayoutError, MapBox, StaticShape};
use crate::convert::{from_pose, from_vector, to_pose, to_vector};
use crate::handle::{LeverHandle, Touch};
use crate::robot::DiffDrive;
use crate::spec::{DoorDynamics, Footprint, RobotSpec, WorldSpec};
use doorsim_msgs::{
    ArmCommand, ArmSpec, ArmState, DoorEntry, DoorState, DoorTruth, Point2, Pose2, Twist2,
    WheelSpeeds,
};
use rapier2d::parry::query;
use rapier2d::prelude::*;
use serde::{Deserialize, Serialize};

/// What kind of thing a collider is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SurfaceKind {
    /// A wall piece.
    Wall,
    /// A door frame part (jamb, stop, casing).
    Frame,
    /// A door leaf.
    DoorLeaf,
    /// A static obstacle.
    Obstacle,
    /// The robot itself.
    Robot,
    /// A person walking in the world (fault injection).
    Person,
}

impl SurfaceKind {
    /// Every kind.
    pub const ALL: [SurfaceKind; 6] = [
        SurfaceKind::Wall,
        SurfaceKind::Frame,
        SurfaceKind::DoorLeaf,
        SurfaceKind::Obstacle,
        SurfaceKind::Robot,
        SurfaceKind::Person,
    ];

    /// snake_case name, as in results files: `wall`, `frame`, `door_leaf`, `obstacle`,
    /// `robot`, `person`.
    pub fn name(self) -> &'static str {
        match self {
            SurfaceKind::Wall => "wall",
            SurfaceKind::Frame => "frame",
            SurfaceKind::DoorLeaf => "door_leaf",
            SurfaceKind::Obstacle => "obstacle",
            SurfaceKind::Robot => "robot",
            SurfaceKind::Person => "person",
        }
    }
}

/// A collider's identity: its kind and the index of the wall, door or obstacle it belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct Surface {
    /// Kind of surface.
    pub kind: SurfaceKind,
    /// Index into the world spec's walls, doors or obstacles.
    pub index: u32,
}

impl Surface {
    fn to_user_data(self) -> u128 {
        let kind = match self.kind {
            SurfaceKind::Wall => 0u128,
            SurfaceKind::Frame => 1,
            SurfaceKind::DoorLeaf => 2,
            SurfaceKind::Obstacle => 3,
            SurfaceKind::Robot => 4,
            SurfaceKind::Person => 5,
        };
        (kind << 32) | u128::from(self.index)
    }

    pub(crate) fn from_user_data(data: u128) -> Self {
        let kind = match data >> 32 {
            0 => SurfaceKind::Wall,
            1 => SurfaceKind::Frame,
            2 => SurfaceKind::DoorLeaf,
            3 => SurfaceKind::Obstacle,
            5 => SurfaceKind::Person,
            _ => SurfaceKind::Robot,
        };
        Surface {
            kind,
            index: (data & 0xFFFF_FFFF) as u32,
        }
    }
}

/// A contact between the robot and something else, when it began.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Contact {
    /// Simulation time the contact began, seconds.
    pub time_s: f64,
    /// Contact point on the robot, map frame, metres.
    pub point_in_map: Point2,
    /// What was hit.
    pub surface: Surface,
}

/// Why a world cannot be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimError {
    /// A door is not in any wall.
    #[error(transparent)]
    Layout(#[from] LayoutError),
    /// The robot's footprint overlaps something at its start pose.
    #[error("robot starts inside a {kind:?} (index {index}) at ({x:.3}, {y:.3})", kind = surface.kind, index = surface.index, x = start.x, y = start.y)]
    StartInCollision {
        /// The start pose, map frame.
        start: Pose2,
        /// What it overlaps.
        surface: Surface,
    },
}

const ROBOT_GROUP: Group = Group::GROUP_1;
const LEAF_GROUP: Group = Group::GROUP_2;
const STATIC_GROUP: Group = Group::GROUP_3;
const PERSON_GROUP: Group = Group::GROUP_4;
const ARM_GROUP: Group = Group::GROUP_5;

/// Opening angle at or below which a leaf counts as shut for its latch, radians (0.5°).
const LATCH_ENGAGE_RAD: f64 = 0.5 * std::f64::consts::PI / 180.0;

/// Hinge viscous damping per unit of leaf rate is applied as an explicit torque; this bound on
/// `c·dt/I` keeps the explicit step from reversing the leaf's rate (it is ≪ 1 for any real door).
const MAX_DAMPING_PER_STEP: f64 = 0.5;

struct DoorBody {
    entry: DoorEntry,
    leaf: RigidBodyHandle,
    latched: bool,
    has_latch: bool,
    /// Opening angle after the previous step, radians: the latch engages on reaching shut.
    last_angle_rad: f64,
    base_angle_rad: f64,
    closer_stiffness: f64,
    damping: f64,
    inertia_about_hinge_kgm2: f64,
    frame_colliders: Vec<ColliderHandle>,
    handle: LeverHandle,
    /// Whether the handle held the latch released after the previous step.
    handle_released: bool,
}

impl DoorBody {
    /// The latch lets go: the leaf swings free from where it is (shut).
    fn release(&mut self, leaf: &mut RigidBody) {
        self.latched = false;
        self.last_angle_rad = 0.0;
        leaf.set_body_type(RigidBodyType::Dynamic, true);
    }

    /// The latch holds the leaf where it is.
    fn hold(&mut self, leaf: &mut RigidBody) {
        self.latched = true;
        leaf.set_body_type(RigidBodyType::Fixed, true);
    }
}

/// A running simulation of one trial's world.
pub struct Sim {
    physics: PhysicsWorld,
    robot_body: RigidBodyHandle,
    robot_collider: ColliderHandle,
    drive: DiffDrive,
    doors: Vec<DoorBody>,
    dt_s: f64,
    time_s: f64,
    touching: Vec<ColliderHandle>,
    contacts_this_step: Vec<Contact>,
    persons: Vec<RigidBodyHandle>,
    arm: Option<ArmBody>,
}

impl Sim {
    /// Builds the world with the robot at `map_from_base`, stepping by `dt_s` seconds.
    pub fn new(
        world: &WorldSpec,
        robot: &RobotSpec,
        map_from_base: Pose2,
        dt_s: f64,
    ) -> Result<Self, SimError> {
        let mut physics = PhysicsWorld::new();
        physics.gravity = Vector::ZERO;
        physics.integration_parameters.dt = dt_s as f32;

        let statics = build::static_shapes(world)?;
        let mut frame_colliders = vec![Vec::new(); world.doors.len()];
        for shape in &statics {
            let collider = static_collider(shape);
            let handle = physics.colliders.insert(collider);
            if let StaticShape::Box(MapBox { surface, .. }) = shape
                && surface.kind == SurfaceKind::Frame
            {
                frame_colliders[surface.index as usize].push(handle);
            }
        }

        let mut doors = Vec::with_capacity(world.doors.len());
        for ((index, door), frames) in world.doors.iter().enumerate().zip(frame_colliders) {
            doors.push(insert_door(
                &mut physics,
                index,
                &door.entry,
                &door.dynamics,
                door.opening_angle_rad,
                door.latched,
                frames,
            ));
        }

        let body = RigidBodyBuilder::dynamic()
            .pose(to_pose(map_from_base))
            .can_sleep(false)
            .ccd_enabled(true)
            .build();
        let robot_body = physics.bodies.insert(body);
        let shape = match robot.footprint {
            Footprint::Circle { radius_m } => ColliderBuilder::ball(radius_m as f32),
            Footprint::Rectangle { length_m, width_m } => {
                ColliderBuilder::cuboid((0.5 * length_m) as f32, (0.5 * width_m) as f32)
            }
        };
        let collider = shape
            .mass(robot.mass_kg as f32)
            .friction(0.3)
            .collision_groups(InteractionGroups::new(
                ROBOT_GROUP,
                Group::ALL,
                InteractionTestMode::And,
            ))
            .user_data(
                Surface {
                    kind: SurfaceKind::Robot,
                    index: 0,
                }
                .to_user_data(),
            )
            .build();
        let robot_collider =
            physics
                .colliders
                .insert_with_parent(collider, robot_body, &mut physics.bodies);

        let sim = Self {
            physics,
            robot_body,
            robot_collider,
            drive: DiffDrive::new(robot.clone()),
            doors,
            dt_s,
            time_s: 0.0,
            touching: Vec::new(),
            contacts_this_step: Vec::new(),
            persons: Vec::new(),
            arm: None,
        };
        if let Some(surface) = sim.overlap_at_start() {
            return Err(SimError::StartInCollision {
                start: map_from_base,
                surface,
            });
        }
        Ok(sim)
    }

    fn overlap_at_start(&self) -> Option<Surface> {
        let robot = &self.physics.colliders[self.robot_collider];
        self.physics
            .colliders
            .iter()
            .filter(|(h, _)| *h != self.robot_collider)
            .find(|(_, c)| {
                query::intersection_test(robot.position(), robot.shape(), c.position(), c.shape())
                    .is_ok_and(|i| i.intersecting)
            })
            .map(|(_, c)| Surface::from_user_data(c.user_data))
    }

    /// Fixed physics time step, seconds.
    pub fn dt_s(&self) -> f64 {
        self.dt_s
    }

    /// Simulation time, seconds since the start.
    pub fn time_s(&self) -> f64 {
        self.time_s
    }

    /// Sets the wheel-speed set point for the coming steps, m/s.
    pub fn command_wheels(&mut self, wheels: WheelSpeeds) {
        self.drive.command(wheels);
    }

    /// Wheel speeds the motors turn at now, m/s.
    pub fn wheel_speeds(&self) -> WheelSpeeds {
        self.drive.wheels()
    }

    /// The robot's body parameters.
    pub fn robot_spec(&self) -> &RobotSpec {
        self.drive.spec()
    }

    /// Releases a latched door so it can swing (the arm's unlatch actuation).
    /// Returns whether door `index` exists.
    pub fn unlatch(&mut self, index: usize) -> bool {
        let Some(door) = self.doors.get_mut(index) else {
            return false;
        };
        if door.latched
            && let Some(leaf) = self.physics.bodies.get_mut(door.leaf)
        {
            door.release(leaf);
        }
        true
    }

    /// Adds a person: an upright cylinder of `radius_m` at `center_in_map` (metres) that
    /// moves only where [`Self::move_person`] puts it, pushing the robot and leaves aside.
    /// Sensors see it; touching it is a contact with [`SurfaceKind::Person`]. Returns its
    /// index.
    pub fn add_person(&mut self, center_in_map: Point2, radius_m: f64) -> usize {
        let index = self.persons.len();
        let body = RigidBodyBuilder::kinematic_position_based()
            .translation(to_vector(center_in_map))
            .build();
        let handle = self.physics.bodies.insert(body);
        let collider = ColliderBuilder::ball(radius_m as f32)
            .collision_groups(InteractionGroups::new(
                PERSON_GROUP,
                ROBOT_GROUP | LEAF_GROUP,
                InteractionTestMode::And,
            ))
            .user_data(
                Surface {
                    kind: SurfaceKind::Person,
                    index: index as u32,
                }
                .to_user_data(),
            )
            .build();
        self.physics
            .colliders
            .insert_with_parent(collider, handle, &mut self.physics.bodies);
        self.persons.push(handle);
        index
    }

    /// Moves person `index` to `center_in_map` (metres) over the next step. Returns whether
    /// the person exists.
    pub fn move_person(&mut self, index: usize, center_in_map: Point2) -> bool {
        let Some(body) = self
            .persons
            .get(index)
            .and_then(|h| self.physics.bodies.get_mut(*h))
        else {
            return false;
        };
        body.set_next_kinematic_translation(to_vector(center_in_map));
        true
    }

    /// Advances the world by one time step. Returns the contacts that began during it.
    pub fn step(&mut self) -> &[Contact] {
        if let Some(body) = self.physics.bodies.get_mut(self.robot_body) {
            self.drive.actuate(body, self.dt_s);
        }
        for door in &self.doors {
            if let Some(leaf) = self.physics.bodies.get_mut(door.leaf)
                && !door.latched
            {
                let torque = hinge_torque(door, leaf, self.dt_s);
                leaf.reset_forces(true);
                leaf.reset_torques(true);
                leaf.add_torque((torque * door.entry.swing_sign()) as f32, true);
            }
        }
        self.step_arm();
        self.physics.step();
        self.time_s += self.dt_s;
        self.engage_latches();
        self.update_contacts();
        self.measure_arm_contact();
        &self.contacts_this_step
    }

    /// Mounts an arm on the robot, tucked at its rest pose.
    pub fn attach_arm(&mut self, spec: ArmSpec) {
        let groups = InteractionGroups::new(
            ARM_GROUP,
            LEAF_GROUP | STATIC_GROUP,
            InteractionTestMode::And,
        );
        self.arm = Some(ArmBody::insert(
            &mut self.physics,
            self.robot_body,
            spec,
            groups,
        ));
    }

    /// Sets what the arm does; nothing without an arm.
    pub fn command_arm(&mut self, command: &ArmCommand) {
        if let Some(arm) = self.arm.as_mut() {
            arm.command(command);
        }
    }

    /// The arm's measured state, if the robot has one.
    pub fn arm_state(&self) -> Option<ArmState> {
        let map_from_base = self.robot_pose();
        self.arm
            .as_ref()
            .map(|a| a.state(&self.physics, map_from_base))
    }

    /// Door `index`'s handle angle below rest, radians.
    pub fn handle_angle_rad(&self, index: usize) -> Option<f64> {
        self.doors.get(index).map(|d| d.handle.angle_rad())
    }

    /// The arm's joints one step on, its tip against the lever handles, and its motors
    /// set: the tip's height is held on a lever it presses, a turned lever releases its
    /// latch (and a lever let go while the leaf is still shut lets it catch again), and
    /// a push into the leaf through a held lever moves the leaf.
    fn step_arm(&mut self) {
        let Some(mut arm) = self.arm.take() else {
            return;
        };
        let map_from_base = self.robot_pose();
        let mut tip = arm.advance(self.dt_s);
        let tip_xy = arm.tip_in_map(&self.physics);
        let force_in_map = {
            let f = arm.pressing_force_in_base();
            let v = map_from_base.transform_vector(Point2::new(f[0], f[1]));
            [v.x, v.y, f[2]]
        };
        arm.contact = None;
        for index in 0..self.doors.len() {
            let touch = self.press_handle(index, [tip_xy.x, tip_xy.y, tip[2]], force_in_map);
            if let Some((held_z, force_n, frame)) = touch {
                tip[2] = tip[2].max(held_z);
                // The lever it holds stops the tip going on into the face.
                let target = map_from_base.transform_point(Point2::new(tip[0], tip[1]));
                let [u, n, _] = frame.point([target.x, target.y, 0.0]);
                let on_lever = frame.map_point(u, n.max(0.0));
                let in_base = map_from_base.inverse().transform_point(on_lever);
                tip[0] = in_base.x;
                tip[1] = in_base.y;
                let at = map_from_base.inverse().transform_point(tip_xy);
                arm.contact = Some((force_n, [at.x, at.y, held_z]));
                if let Ok(joints) = arm.spec.inverse(tip) {
                    arm.joints = joints;
                }
            }
        }
        arm.tip_z_m = tip[2];
        let limit = arm.force_limit_n();
        arm.drive_motors(&mut self.physics, tip, limit);
        self.arm = Some(arm);
    }

    /// The tip at `tip_in_map` (metres, z above the floor) pressing with
    /// `force_in_map` (newtons) on door `index`'s lever on the tip's side: the height
    /// the lever holds the tip at and the contact force, when it is on the lever.
    fn press_handle(
        &mut self,
        index: usize,
        tip_in_map: [f64; 3],
        force_in_map: [f64; 3],
    ) -> Option<(f64, f64, LeverFrame)> {
        let door = self.doors.get_mut(index)?;
        let leaf = self.physics.bodies.get_mut(door.leaf)?;
        let tip_xy = Point2::new(tip_in_map[0], tip_in_map[1]);
        let frame = LeverFrame::facing(door, from_pose(leaf.position()), tip_xy);
        let touch = door
            .handle
            .step(frame.point(tip_in_map), frame.vector(force_in_map));
        let released = door.handle.releases_latch();
        let angle = door_angle(door, leaf);
        if released && door.latched {
            door.release(leaf);
        } else if door.handle_released && !released && door.has_latch && angle <= LATCH_ENGAGE_RAD {
            // The bolt springs back into the strike of a leaf that has not moved.
            door.hold(leaf);
        }
        door.handle_released = released;
        let Touch::Holding {
            tip_in_lever_m,
            force_n,
        } = touch
        else {
            return None;
        };
        // A push into the face through the held lever moves the leaf.
        let into_face = -frame.vector(force_in_map)[1];
        if into_face > 0.0 && !door.latched {
            let push = frame.normal_in_map.scale(-into_face);
            leaf.add_force_at_point(to_vector(push), to_vector(frame.pivot_in_map), true);
        }
        Some((frame.pivot_z_m + tip_in_lever_m[2], force_n, frame))
    }

    /// Measures the tip's contact force from the solver's step.
    fn measure_arm_contact(&mut self) {
        let map_from_base = self.robot_pose();
        let Some(arm) = self.arm.as_mut() else {
            return;
        };
        if arm.contact.is_some() {
            return;
        }
        arm.contact = arm
            .solver_contact(&self.physics, self.dt_s)
            .map(|(force_n, at)| {
                let p = map_from_base.inverse().transform_point(at);
                (force_n, [p.x, p.y, arm.tip_z_m])
            });
    }

    /// Latches every door with a latch whose leaf swung shut during the last step: the leaf
    /// is set exactly closed and held until [`Self::unlatch`].
    fn engage_latches(&mut self) {
        for door in &mut self.doors {
            let Some(leaf) = self.physics.bodies.get_mut(door.leaf) else {
                continue;
            };
            let angle = door_angle(door, leaf);
            let reached_shut = angle <= LATCH_ENGAGE_RAD && door.last_angle_rad > LATCH_ENGAGE_RAD;
            door.last_angle_rad = angle;
            if door.latched || !door.has_latch || !reached_shut {
                continue;
            }
            door.hold(leaf);
            leaf.set_position(
                to_pose(Pose2::from_parts(door.entry.hinge, door.base_angle_rad)),
                true,
            );
            door.last_angle_rad = 0.0;
        }
    }

    /// Sets door `index`'s leaf turning at `opening_rate_radps` (positive opens), as a push by
    /// someone outside the robot would. Does nothing to a latched leaf. Returns whether the
    /// door exists and is free to swing.
    pub fn set_leaf_rate(&mut self, index: usize, opening_rate_radps: f64) -> bool {
        let Some(door) = self.doors.get(index) else {
            return false;
        };
        let Some(leaf) = self.physics.bodies.get_mut(door.leaf) else {
            return false;
        };
        if door.latched {
            return false;
        }
        let omega = (opening_rate_radps * door.entry.swing_sign()) as f32;
        // The centre of mass moves on its circle about the hinge: v = ω × (com − hinge).
        let arm = leaf.center_of_mass() - leaf.translation();
        leaf.set_angvel(omega, true);
        leaf.set_linvel(Vector::new(-omega * arm.y, omega * arm.x), true);
        true
    }

    /// Door `index`'s leaf moment of inertia about its hinge axis, kg·m² (the `I` of
    /// [`crate::DoorDynamics`]).
    pub fn leaf_inertia_about_hinge_kgm2(&self, index: usize) -> Option<f64> {
        self.doors.get(index).map(|d| d.inertia_about_hinge_kgm2)
    }

    /// Door `index`'s opening rate θ′, rad/s (positive opens).
    pub fn leaf_rate_radps(&self, index: usize) -> Option<f64> {
        let door = self.doors.get(index)?;
        let leaf = self.physics.bodies.get(door.leaf)?;
        Some(f64::from(leaf.angvel()) * door.entry.swing_sign())
    }

    fn update_contacts(&mut self) {
        self.contacts_this_step.clear();
        let robot = self.robot_collider;
        let mut now: Vec<ColliderHandle> = self
            .physics
            .narrow_phase
            .contact_pairs_with(robot)
            .filter(|pair| pair.has_any_active_contact())
            .map(|pair| {
                if pair.collider1 == robot {
                    pair.collider2
                } else {
                    pair.collider1
                }
            })
            .collect();
        now.sort_unstable_by_key(|h| h.into_raw_parts());
        let colliders = &self.physics.colliders;
        let robot_collider = &colliders[robot];
        for other in now.iter().filter(|h| !self.touching.contains(h)) {
            let Some(c) = colliders.get(*other) else {
                continue;
            };
            let point = query::contact(
                robot_collider.position(),
                robot_collider.shape(),
                c.position(),
                c.shape(),
                0.02,
            )
            .ok()
            .flatten()
            .map(|k| from_vector(k.point1))
            .unwrap_or_else(|| from_vector(robot_collider.translation()));
            self.contacts_this_step.push(Contact {
                time_s: self.time_s,
                point_in_map: point,
                surface: Surface::from_user_data(c.user_data),
            });
        }
        self.touching = now;
    }

    /// The robot's true pose, `map_from_base`.
    pub fn robot_pose(&self) -> Pose2 {
        self.physics
            .bodies
            .get(self.robot_body)
            .map(|b| from_pose(b.position()))
            .unwrap_or_default()
    }

    /// The robot's true body twist in the base frame.
    pub fn robot_twist(&self) -> Twist2 {
        let Some(body) = self.physics.bodies.get(self.robot_body) else {
            return Twist2::default();
        };
        let heading = f64::from(body.rotation().angle());
        let v = from_vector(body.linvel());
        Twist2 {
            v_mps: v.dot(Point2::from_angle(heading)),
            omega_radps: f64::from(body.angvel()),
        }
    }

    /// Number of doors.
    pub fn door_count(&self) -> usize {
        self.doors.len()
    }

    /// The database entry (placement and geometry) of door `index`.
    pub fn door_entry(&self, index: usize) -> Option<&DoorEntry> {
        self.doors.get(index).map(|d| &d.entry)
    }

    /// Ground truth of door `index`.
    pub fn door_truth(&self, index: usize) -> Option<DoorTruth> {
        let door = self.doors.get(index)?;
        let leaf = self.physics.bodies.get(door.leaf)?;
        let angle = door_angle(door, leaf);
        Some(DoorTruth {
            id: door.entry.id.clone(),
            opening_angle_rad: angle,
            latched: door.latched,
            state: DoorState::from_angle(angle, door.latched),
            keypoints_in_map: door.entry.keypoints_in_map(angle),
        })
    }

    /// Smallest distance between the robot's footprint and door `index`'s frame, metres.
    pub fn clearance_to_frame(&self, index: usize) -> Option<f64> {
        let door = self.doors.get(index)?;
        let robot = &self.physics.colliders[self.robot_collider];
        door.frame_colliders
            .iter()
            .filter_map(|h| self.physics.colliders.get(*h))
            .filter_map(|c| {
                query::distance(robot.position(), robot.shape(), c.position(), c.shape()).ok()
            })
            .map(|d| f64::from(d.distance))
            .reduce(f64::min)
    }

    /// Outlines of every shape but the robot's, in the map, metres: box corners
    /// counter-clockwise, or 24 points around a circle; for drawing. The leaves are at their
    /// current angle.
    pub fn outlines_in_map(&self) -> Vec<(Surface, Vec<Point2>)> {
        self.sensed_colliders()
            .filter_map(|(collider, surface)| {
                let map_from_shape = from_pose(collider.position());
                let shape = collider.shape();
                let local: Vec<Point2> = if let Some(cuboid) = shape.as_cuboid() {
                    let (hx, hy) = (
                        f64::from(cuboid.half_extents.x),
                        f64::from(cuboid.half_extents.y),
                    );
                    vec![
                        Point2::new(hx, hy),
                        Point2::new(-hx, hy),
                        Point2::new(-hx, -hy),
                        Point2::new(hx, -hy),
                    ]
                } else if let Some(ball) = shape.as_ball() {
                    let r = f64::from(ball.radius);
                    (0..24)
                        .map(|k| {
                            Point2::from_angle(f64::from(k) * std::f64::consts::TAU / 24.0).scale(r)
                        })
                        .collect()
                } else {
                    return None;
                };
                Some((
                    surface,
                    local
                        .into_iter()
                        .map(|p| map_from_shape.transform_point(p))
                        .collect(),
                ))
            })
            .collect()
    }

    /// Every collider but the robot's, with its identity (for sensors).
    pub(crate) fn sensed_colliders(&self) -> impl Iterator<Item = (&Collider, Surface)> {
        let robot = self.robot_collider;
        // The arm works at handle height, above the LiDAR's and sonar's plane.
        let tip = self.arm.as_ref().map(|a| a.tip_collider);
        self.physics
            .colliders
            .iter()
            .filter(move |(h, _)| *h != robot && Some(*h) != tip)
            .map(|(_, c)| (c, Surface::from_user_data(c.user_data)))
    }
}

/// Opening angle of a leaf, radians, ≥ 0 towards the inside.
/// Door `index`'s lever on one face, in the map: see [`crate::handle`] for its frame
/// (`u` towards the hinge along the leaf, `n` out of the face, `z` up).
struct LeverFrame {
    pivot_in_map: Point2,
    pivot_z_m: f64,
    /// The leaf's direction from hinge to free edge, map frame.
    along_in_map: Point2,
    /// Out of the face the tip is on, map frame.
    normal_in_map: Point2,
}

impl LeverFrame {
    /// The lever on the face of `door` (leaf at `map_from_leaf`) on the side of
    /// `tip_in_map`.
    fn facing(door: &DoorBody, map_from_leaf: Pose2, tip_in_map: Point2) -> Self {
        let g = &door.entry.geometry;
        let s = door.entry.swing_sign();
        let standoff = door.handle.spec().standoff_m;
        let tip_in_leaf = map_from_leaf.inverse().transform_point(tip_in_map);
        // The faces at y = 0 (outwards s·y) and y = −s·t (outwards −s·y) of the leaf body.
        let (face_y, normal) = if s * tip_in_leaf.y >= -0.5 * g.leaf_thickness {
            (0.0, s)
        } else {
            (-s * g.leaf_thickness, -s)
        };
        let along = g.leaf_reach() - g.handle_offset;
        Self {
            pivot_in_map: map_from_leaf
                .transform_point(Point2::new(along, face_y + normal * standoff)),
            pivot_z_m: g.handle_height,
            along_in_map: map_from_leaf.transform_vector(Point2::new(1.0, 0.0)),
            normal_in_map: map_from_leaf.transform_vector(Point2::new(0.0, normal)),
        }
    }

    /// A map point (z above the floor) in the lever frame, metres.
    fn point(&self, p: [f64; 3]) -> [f64; 3] {
        let d = Point2::new(p[0], p[1]) - self.pivot_in_map;
        [
            -d.dot(self.along_in_map),
            d.dot(self.normal_in_map),
            p[2] - self.pivot_z_m,
        ]
    }

    /// The map point at `u` along the lever and `n` off its centre line, metres.
    fn map_point(&self, u: f64, n: f64) -> Point2 {
        self.pivot_in_map - self.along_in_map.scale(u) + self.normal_in_map.scale(n)
    }

    /// A map vector in the lever frame.
    fn vector(&self, v: [f64; 3]) -> [f64; 3] {
        let d = Point2::new(v[0], v[1]);
        [-d.dot(self.along_in_map), d.dot(self.normal_in_map), v[2]]
    }
}

fn door_angle(door: &DoorBody, leaf: &RigidBody) -> f64 {
    let relative =
        doorsim_msgs::normalize_angle(f64::from(leaf.rotation().angle()) - door.base_angle_rad);
    relative * door.entry.swing_sign()
}

/// The closer's spring and the hinge's viscous damping, `−k·θ − c·θ′`, N·m in the opening
/// sense. Coulomb friction with stiction is the joint's velocity motor (see [`insert_door`]).
fn hinge_torque(door: &DoorBody, leaf: &RigidBody, dt_s: f64) -> f64 {
    let angle = door_angle(door, leaf);
    let rate = f64::from(leaf.angvel()) * door.entry.swing_sign();
    let damping_bound = MAX_DAMPING_PER_STEP * door.inertia_about_hinge_kgm2 / dt_s;
    -door.closer_stiffness * angle - door.damping.min(damping_bound) * rate
}

fn static_collider(shape: &StaticShape) -> Collider {
    let groups = InteractionGroups::new(
        STATIC_GROUP,
        ROBOT_GROUP | ARM_GROUP,
        InteractionTestMode::And,
    );
    match shape {
        StaticShape::Box(b) => {
            ColliderBuilder::cuboid(b.half_extents[0] as f32, b.half_extents[1] as f32)
                .position(to_pose(Pose2::from_parts(b.center, b.angle_rad)))
                .collision_groups(groups)
                .user_data(b.surface.to_user_data())
                .build()
        }
        StaticShape::Cylinder {
            center,
            radius_m,
            surface,
        } => ColliderBuilder::ball(*radius_m as f32)
            .translation(to_vector(*center))
            .collision_groups(groups)
            .user_data(surface.to_user_data())
            .build(),
    }
}

/// Motor damping that makes the friction motor's velocity constraint rigid (its softness
/// `1/(dt·damping)` vanishes).
const RIGID_MOTOR_DAMPING: f32 = 1.0e12;

/// A body's moment of inertia about its own origin (the hinge, for a leaf), kg·m².
fn inertia_about_hinge(leaf: &RigidBody) -> f64 {
    let props = leaf.mass_properties().local_mprops;
    let mass = f64::from(props.mass());
    let com = from_vector(props.local_com);
    f64::from(props.principal_inertia()) + mass * com.dot(com)
}

fn insert_door(
    physics: &mut PhysicsWorld,
    index: usize,
    entry: &DoorEntry,
    dynamics: &DoorDynamics,
    opening_angle_rad: f64,
    latched: bool,
    frame_colliders: Vec<ColliderHandle>,
) -> DoorBody {
    let g = &entry.geometry;
    let s = entry.swing_sign();
    let base_angle_rad = entry.axis().angle();
    let ground = physics.bodies.insert(
        RigidBodyBuilder::fixed()
            .pose(to_pose(Pose2::from_parts(entry.hinge, base_angle_rad)))
            .build(),
    );
    let leaf_builder = if latched {
        RigidBodyBuilder::fixed()
    } else {
        RigidBodyBuilder::dynamic()
    };
    let leaf = physics.bodies.insert(
        leaf_builder
            .pose(to_pose(Pose2::from_parts(
                entry.hinge,
                base_angle_rad + s * opening_angle_rad,
            )))
            .can_sleep(false)
            .build(),
    );
    let collider = ColliderBuilder::cuboid(
        (0.5 * g.width_inside) as f32,
        (0.5 * g.leaf_thickness) as f32,
    )
    .translation(Vector::new(
        (g.hinge_offset + 0.5 * g.width_inside) as f32,
        (-s * 0.5 * g.leaf_thickness) as f32,
    ))
    .mass(dynamics.leaf_mass_kg as f32)
    .friction(0.2)
    .collision_groups(InteractionGroups::new(
        LEAF_GROUP,
        ROBOT_GROUP | PERSON_GROUP | ARM_GROUP,
        InteractionTestMode::And,
    ))
    .user_data(
        Surface {
            kind: SurfaceKind::DoorLeaf,
            index: index as u32,
        }
        .to_user_data(),
    )
    .build();
    physics
        .colliders
        .insert_with_parent(collider, leaf, &mut physics.bodies);
    let max = dynamics.max_opening_deg.to_radians() as f32;
    let limits = if s > 0.0 { [0.0, max] } else { [-max, 0.0] };
    let mut joint = RevoluteJointBuilder::new()
        .local_anchor1(Vector::ZERO)
        .local_anchor2(Vector::ZERO)
        .limits(limits);
    if dynamics.hinge_friction_nm > 0.0 {
        // Coulomb friction with stiction: a rigid (infinitely damped) velocity constraint to
        // rest whose torque is capped at F. It holds the leaf still while the other torques
        // stay within F and otherwise opposes the motion with exactly F.
        joint = joint
            .motor_model(MotorModel::ForceBased)
            .motor_velocity(0.0, RIGID_MOTOR_DAMPING)
            .motor_max_force(dynamics.hinge_friction_nm as f32);
    }
    physics
        .impulse_joints
        .insert(ground, leaf, joint.build(), true);
    DoorBody {
        entry: entry.clone(),
        leaf,
        latched,
        has_latch: dynamics.has_latch,
        last_angle_rad: opening_angle_rad,
        base_angle_rad,
        closer_stiffness: dynamics.closer_stiffness_nm_per_rad,
        damping: dynamics.hinge_damping_nms_per_rad,
        inertia_about_hinge_kgm2: inertia_about_hinge(&physics.bodies[leaf]),
        frame_colliders,
        handle: LeverHandle::new(dynamics.handle),
        handle_released: false,
    }
}

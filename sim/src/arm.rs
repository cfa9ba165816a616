//! The simulated arm: [`ArmSpec`] kinematics whose joints follow the command at their
//! speed limits, and a contact tip in the rapier world.
//!
//! The tip is a small dynamic ball tied to the robot base by a joint whose two linear
//! motors pull it to the forward kinematics of the joints, each capped at the arm's
//! force limit: where the tip meets a leaf, a frame or a wall the solver's real contact
//! stops it and pushes back on the base, and the leaf feels at most the limit. The
//! height of the tip is not part of the planar world; it meets the door's lever handle
//! in [`crate::handle`]'s model instead.

use crate::convert::from_vector;
use doorsim_msgs::{ARM_JOINTS, ArmCommand, ArmSpec, ArmState, Point2, pressed_point};
use rapier2d::prelude::*;

/// Mass of the tip body, kilograms.
const TIP_MASS_KG: f32 = 0.3;
/// Stiffness of the tip's position motors, N/m.
const MOTOR_STIFFNESS: f32 = 3000.0;
/// Damping of the tip's position motors, N·s/m.
const MOTOR_DAMPING: f32 = 60.0;

/// What the arm is doing.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Goal {
    /// Keep the joints where they are.
    Hold,
    /// Joint targets at a speed.
    Joints {
        targets: [f64; ARM_JOINTS],
        max_rate: f64,
    },
    /// Press at a point along a direction with at most a force (base frame).
    Contact {
        point_in_base_m: [f64; 3],
        push_direction_in_base: [f64; 3],
        max_force_n: f64,
    },
}

/// The arm in the world.
pub(crate) struct ArmBody {
    pub spec: ArmSpec,
    pub joints: [f64; ARM_JOINTS],
    pub goal: Goal,
    pub tip_body: RigidBodyHandle,
    pub tip_collider: ColliderHandle,
    pub joint: ImpulseJointHandle,
    /// Height of the tip above the floor, metres (forward kinematics, or where a lever
    /// holds it).
    pub tip_z_m: f64,
    /// The contact force of the last step, newtons, and where (base frame).
    pub contact: Option<(f64, [f64; 3])>,
}

impl ArmBody {
    /// Inserts the tip at the rest pose of `spec` on `robot_body`.
    pub fn insert(
        physics: &mut PhysicsWorld,
        robot_body: RigidBodyHandle,
        spec: ArmSpec,
        groups: InteractionGroups,
    ) -> Self {
        let joints = spec.rest();
        let tip = spec.forward(joints);
        let map_from_base = physics.bodies[robot_body].position().to_owned();
        let at = map_from_base * Vector::new(tip[0] as f32, tip[1] as f32);
        let tip_body = physics.bodies.insert(
            RigidBodyBuilder::dynamic()
                .translation(at)
                .can_sleep(false)
                .ccd_enabled(true)
                .build(),
        );
        let collider = ColliderBuilder::ball(spec.tip_radius_m as f32)
            .mass(TIP_MASS_KG)
            .friction(0.4)
            .collision_groups(groups)
            .build();
        let tip_collider =
            physics
                .colliders
                .insert_with_parent(collider, tip_body, &mut physics.bodies);
        let shoulder = Vector::new(
            spec.shoulder_in_base_m[0] as f32,
            spec.shoulder_in_base_m[1] as f32,
        );
        let joint = GenericJointBuilder::new(JointAxesMask::ANG_X)
            .local_anchor1(shoulder)
            .local_anchor2(Vector::ZERO)
            .contacts_enabled(false)
            .build();
        let joint = physics
            .impulse_joints
            .insert(robot_body, tip_body, joint, true);
        let arm = Self {
            tip_z_m: tip[2],
            spec,
            joints,
            goal: Goal::Hold,
            tip_body,
            tip_collider,
            joint,
            contact: None,
        };
        arm.drive_motors(physics, tip, arm.spec.max_force_n);
        arm
    }

    /// Takes a command.
    pub fn command(&mut self, command: &ArmCommand) {
        self.goal = match command {
            ArmCommand::Hold => Goal::Hold,
            ArmCommand::Joints { targets, max_rate } => Goal::Joints {
                targets: std::array::from_fn(|i| targets.get(i).copied().unwrap_or(self.joints[i])),
                max_rate: *max_rate,
            },
            ArmCommand::Contact {
                point_in_base_m,
                push_direction_in_base,
                max_force_n,
            } => Goal::Contact {
                point_in_base_m: *point_in_base_m,
                push_direction_in_base: *push_direction_in_base,
                max_force_n: *max_force_n,
            },
        };
    }

    /// The force the tip may apply now: the contact command's limit within the arm's,
    /// newtons.
    pub fn force_limit_n(&self) -> f64 {
        match &self.goal {
            Goal::Contact { max_force_n, .. } => max_force_n.min(self.spec.max_force_n),
            _ => self.spec.max_force_n,
        }
    }

    /// The force the tip presses with in its goal's direction (base frame), newtons.
    pub fn pressing_force_in_base(&self) -> [f64; 3] {
        match &self.goal {
            Goal::Contact {
                push_direction_in_base: d,
                ..
            } => {
                let f = self.force_limit_n();
                let norm = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt().max(1e-9);
                [f * d[0] / norm, f * d[1] / norm, f * d[2] / norm]
            }
            _ => [0.0; 3],
        }
    }

    /// Moves the joints one step towards the goal at their speed limits; returns where
    /// the kinematics put the tip now (base frame, metres).
    pub fn advance(&mut self, dt_s: f64) -> [f64; 3] {
        let target = match &self.goal {
            Goal::Hold => self.joints,
            Goal::Joints { targets, .. } => *targets,
            Goal::Contact {
                point_in_base_m: p,
                push_direction_in_base: d,
                ..
            } => {
                // Out of reach: stay (the stack sees no contact).
                self.spec
                    .inverse(pressed_point(*p, *d))
                    .unwrap_or(self.joints)
            }
        };
        let rate_cap = match &self.goal {
            Goal::Joints { max_rate, .. } => Some(*max_rate),
            _ => None,
        };
        self.joints = self.spec.step_towards(self.joints, target, dt_s, rate_cap);
        self.spec.forward(self.joints)
    }

    /// Sets the tip's motors to pull it to `tip_in_base` (metres) with at most
    /// `max_force_n` on each axis.
    pub fn drive_motors(
        &self,
        physics: &mut PhysicsWorld,
        tip_in_base: [f64; 3],
        max_force_n: f64,
    ) {
        let [x0, y0, _] = self.spec.shoulder_in_base_m;
        let Some(joint) = physics.impulse_joints.get_mut(self.joint, true) else {
            return;
        };
        let per_axis = (max_force_n / std::f64::consts::SQRT_2) as f32;
        for (axis, target) in [
            (JointAxis::LinX, tip_in_base[0] - x0),
            (JointAxis::LinY, tip_in_base[1] - y0),
        ] {
            joint
                .data
                .set_motor_model(axis, MotorModel::ForceBased)
                .set_motor_position(axis, target as f32, MOTOR_STIFFNESS, MOTOR_DAMPING)
                .set_motor_max_force(axis, per_axis);
        }
    }

    /// The tip's position in the map, metres.
    pub fn tip_in_map(&self, physics: &PhysicsWorld) -> Point2 {
        physics
            .bodies
            .get(self.tip_body)
            .map(|b| from_vector(b.translation()))
            .unwrap_or_default()
    }

    /// The contact force on the tip from the solver's last step, newtons, and where the
    /// tip is (map frame).
    pub fn solver_contact(&self, physics: &PhysicsWorld, dt_s: f64) -> Option<(f64, Point2)> {
        let impulse: f64 = physics
            .narrow_phase
            .contact_pairs_with(self.tip_collider)
            .flat_map(|pair| pair.manifolds())
            .flat_map(|m| m.points.iter())
            .map(|p| f64::from(p.data.impulse))
            .sum();
        (impulse > 0.0).then(|| (impulse / dt_s, self.tip_in_map(physics)))
    }

    /// The measured state: joints, tip and contact in the base frame.
    pub fn state(&self, physics: &PhysicsWorld, map_from_base: doorsim_msgs::Pose2) -> ArmState {
        let tip = map_from_base
            .inverse()
            .transform_point(self.tip_in_map(physics));
        ArmState {
            joints: self.joints.to_vec(),
            contact_in_base_m: self.contact.map(|(_, p)| p),
            force_n: self.contact.map_or(0.0, |(f, _)| f),
            tip_in_base_m: [tip.x, tip.y, self.tip_z_m],
        }
    }
}

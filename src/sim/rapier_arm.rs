//! The same arm as a rapier3d reduced-coordinate multibody: the scene engine (objects,
//! contacts, the camera's ray casts) whose joint dynamics must agree with the articulated-body
//! integration that [`super::arm`] uses for speed. Joint torques enter rapier as equal and
//! opposite body torques (rapier has no generalised-force input); rapier computes in f32.

use rapier3d::prelude::{
    MassProperties, MultibodyJointHandle, PhysicsWorld, RevoluteJointBuilder, RigidBodyBuilder,
    RigidBodyHandle, Vector,
};

use super::SimError;
use crate::dynamics::{forward_kinematics, Model, RigidInertia};

fn vec3(v: &nalgebra::Vector3<f64>) -> Vector {
    Vector::new(v.x as f32, v.y as f32, v.z as f32)
}

/// A copy of `model` in which every body lighter than `mass` gets a small solid sphere of that
/// mass and `inertia` (rapier cannot simulate massless dynamic bodies such as the zero-length
/// links of multi-DoF joints).
pub fn with_minimum_inertia(model: &Model, mass: f64, inertia: f64) -> Model {
    let mut out = model.clone();
    for j in &mut out.joints {
        if j.inertia.mass < mass {
            let sphere = RigidInertia::from_com(
                mass,
                nalgebra::Vector3::zeros(),
                nalgebra::Matrix3::identity() * inertia,
            );
            j.inertia = j.inertia.add(&sphere);
        }
    }
    out
}

/// The arm in a rapier world, fixed base, no colliders.
pub struct RapierArm {
    world: PhysicsWorld,
    base: RigidBodyHandle,
    bodies: Vec<RigidBodyHandle>,
    joints: Vec<MultibodyJointHandle>,
    axes: Vec<nalgebra::Vector3<f64>>,
    parents: Vec<Option<usize>>,
}

impl RapierArm {
    /// Builds the multibody of `model` at zero joint angles with physics step `dt_secs`.
    /// Joint placements must be pure translations (true of the project's URDFs).
    pub fn new(model: &Model, dt_secs: f64) -> Result<Self, SimError> {
        let mut world = PhysicsWorld::new();
        let g = model.gravity;
        world.gravity = vec3(&g);
        world.integration_parameters.dt = dt_secs as f32;
        let base = world.insert_body(RigidBodyBuilder::fixed());
        let mut data = model.data();
        let zeros = vec![0.0; model.dof()];
        forward_kinematics(model, &mut data, &zeros)?;
        let mut bodies = Vec::new();
        let mut joints = Vec::new();
        for (i, joint) in model.joints.iter().enumerate() {
            if !joint.placement_is_translation {
                return Err(SimError::Config {
                    what: format!("joint {:?}", joint.name),
                    reason: "the rapier mirror needs joint placements without rotation".into(),
                });
            }
            let inertia = &joint.inertia;
            if inertia.mass <= 0.0 {
                return Err(SimError::Config {
                    what: format!("link {:?}", joint.link),
                    reason: "rapier needs a positive mass on every moving body (see with_minimum_inertia)".into(),
                });
            }
            let com = inertia.com();
            let ic = inertia.inertia_about_com();
            let ic32 = rapier3d::glamx::Mat3::from_cols_array(&[
                ic[(0, 0)] as f32,
                ic[(1, 0)] as f32,
                ic[(2, 0)] as f32,
                ic[(0, 1)] as f32,
                ic[(1, 1)] as f32,
                ic[(2, 1)] as f32,
                ic[(0, 2)] as f32,
                ic[(1, 2)] as f32,
                ic[(2, 2)] as f32,
            ]);
            let props = MassProperties::with_inertia_matrix(vec3(&com), inertia.mass as f32, ic32);
            let position = data.body_placement(i).translation;
            let handle = world.insert_body(
                RigidBodyBuilder::dynamic()
                    .translation(vec3(&position))
                    .additional_mass_properties(props),
            );
            let parent = joint.parent.map_or(base, |p| bodies[p]);
            let builder = RevoluteJointBuilder::new(vec3(&joint.axis.vector()))
                .local_anchor1(vec3(&joint.parent_from_joint.translation))
                .local_anchor2(Vector::ZERO)
                .contacts_enabled(false);
            let jh = world
                .insert_multibody_joint(parent, handle, builder)
                .ok_or_else(|| SimError::Config {
                    what: format!("joint {:?}", joint.name),
                    reason: "rapier refused the multibody joint".into(),
                })?;
            bodies.push(handle);
            joints.push(jh);
        }
        // Rapier adds a default damping of 0.1 N·m·s/rad to every angular DoF; use the model's
        // viscous friction η instead.
        for (i, &h) in joints.iter().enumerate() {
            if let Some((mb, link_id)) = world.multibody_joints.get_mut(h) {
                let assembly = mb.link(link_id).map(|l| l.assembly_id());
                if let Some(a) = assembly {
                    mb.damping_mut()[a] = model.joints[i].damping as f32;
                }
            }
        }
        Ok(Self {
            world,
            base,
            bodies,
            joints,
            axes: model.joints.iter().map(|j| j.axis.vector()).collect(),
            parents: model.joints.iter().map(|j| j.parent).collect(),
        })
    }

    /// Joint angles and rates.
    pub fn joint_state(&self) -> (Vec<f64>, Vec<f64>) {
        let mut q = Vec::with_capacity(self.joints.len());
        let mut qd = Vec::with_capacity(self.joints.len());
        for &h in &self.joints {
            match self.world.multibody_joints.get(h) {
                Some((mb, link_id)) => match mb.link(link_id) {
                    Some(link) => {
                        q.push(f64::from(link.joint().coords()[3]));
                        qd.push(f64::from(mb.joint_velocity(link)[0]));
                    }
                    None => {
                        q.push(f64::NAN);
                        qd.push(f64::NAN);
                    }
                },
                None => {
                    q.push(f64::NAN);
                    qd.push(f64::NAN);
                }
            }
        }
        (q, qd)
    }

    /// Applies joint torques `tau` (N·m) for one step and steps the world.
    pub fn step(&mut self, tau: &[f64]) {
        for (i, &body) in self.bodies.iter().enumerate() {
            if let Some(rb) = self.world.bodies.get_mut(body) {
                rb.reset_torques(true);
            }
            let _ = i;
        }
        if let Some(rb) = self.world.bodies.get_mut(self.base) {
            rb.reset_torques(false);
        }
        for (i, &t) in tau.iter().enumerate().take(self.bodies.len()) {
            // The joint axis in world coordinates: the child body's rotation applied to the
            // axis (joint frame = child frame).
            let Some(child) = self.world.bodies.get(self.bodies[i]) else {
                continue;
            };
            let axis = *child.rotation() * vec3(&self.axes[i]);
            let torque = axis * t as f32;
            if let Some(rb) = self.world.bodies.get_mut(self.bodies[i]) {
                rb.add_torque(torque, true);
            }
            let parent = self.parents[i].map_or(self.base, |p| self.bodies[p]);
            if let Some(rb) = self.world.bodies.get_mut(parent) {
                rb.add_torque(-torque, true);
            }
        }
        self.world.step();
    }
}

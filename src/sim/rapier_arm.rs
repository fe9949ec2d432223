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
use crate::robot::{Actuation, Command, Robot, SensorFrame};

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

/// Most physics steps in one control period, so that a rate of a typo's size is an error
/// instead of a run that never ends.
pub const MAX_STEPS_PER_PERIOD: usize = 100_000;

/// A torque-driven arm: the rapier multibody of a URDF under joint torques, read by its joint
/// encoders (angles in rad, rates in rad/s) and reporting the torques it applies as its
/// efforts. It meets [`Robot`] with [`Command::Torques`], as an electric arm under torque
/// control does, beside the valve-driven [`super::PneumaticArm`].
pub struct TorqueArm {
    rapier: RapierArm,
    names: Vec<String>,
    steps_per_period: usize,
    period_secs: f64,
    tau: Vec<f64>,
    time: f64,
}

impl TorqueArm {
    /// The arm of `model` at zero joint angles, integrated at `physics_hz` and controlled at
    /// `control_hz` (a whole number of physics steps per period).
    pub fn new(model: &Model, physics_hz: f64, control_hz: f64) -> Result<Self, SimError> {
        let bad = |reason: String| SimError::Config {
            what: "torque arm rates".into(),
            reason,
        };
        if !(physics_hz.is_finite() && control_hz.is_finite() && control_hz > 0.0) {
            return Err(bad(format!(
                "physics_hz {physics_hz} and control_hz {control_hz} must be finite and positive"
            )));
        }
        let ratio = physics_hz / control_hz;
        if !(1.0..=MAX_STEPS_PER_PERIOD as f64).contains(&ratio.round())
            || (ratio - ratio.round()).abs() > 1e-9 * ratio
        {
            return Err(bad(format!(
                "physics_hz {physics_hz} must be a whole multiple of control_hz {control_hz}, \
                 1 to {MAX_STEPS_PER_PERIOD} steps per period"
            )));
        }
        let rapier = RapierArm::new(model, 1.0 / physics_hz)?;
        Ok(Self {
            rapier,
            names: model.joints.iter().map(|j| j.name.clone()).collect(),
            steps_per_period: ratio.round() as usize,
            period_secs: 1.0 / control_hz,
            tau: vec![0.0; model.dof()],
            time: 0.0,
        })
    }

    /// Time since the start (s).
    pub fn time(&self) -> f64 {
        self.time
    }
}

impl Robot for TorqueArm {
    type Error = SimError;

    fn joint_names(&self) -> &[String] {
        &self.names
    }

    fn actuation(&self) -> Actuation {
        Actuation::Torques
    }

    fn control_period_secs(&self) -> f64 {
        self.period_secs
    }

    fn read_sensors(&mut self) -> SensorFrame {
        let (positions, velocities) = self.rapier.joint_state();
        SensorFrame {
            time_secs: self.time,
            positions,
            velocities,
            pressures: None,
            efforts: Some(self.tau.clone()),
            accelerations: None,
        }
    }

    fn write(&mut self, command: &Command) -> Result<(), SimError> {
        command
            .check(Actuation::Torques, self.names.len())
            .map_err(|e| SimError::Command {
                reason: e.to_string(),
            })?;
        if let Command::Torques { newton_metres } = command {
            self.tau.clone_from(newton_metres);
        }
        Ok(())
    }

    fn advance(&mut self) -> Result<(), SimError> {
        for _ in 0..self.steps_per_period {
            self.rapier.step(&self.tau);
        }
        self.time += self.period_secs;
        let (q, qd) = self.rapier.joint_state();
        if let Some((what, value)) = q
            .iter()
            .map(|v| ("joint angle", *v))
            .chain(qd.iter().map(|v| ("joint rate", *v)))
            .find(|(_, v)| !v.is_finite())
        {
            return Err(SimError::BlowUp {
                time_secs: self.time,
                what: what.into(),
                value,
            });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::load_urdf_str;

    const PENDULUM: &str = r#"<robot name="pendulum">
      <link name="base"/>
      <link name="arm"><inertial><origin xyz="0 0 -0.5"/><mass value="1"/>
        <inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
      <joint name="swing" type="revolute"><parent link="base"/><child link="arm"/>
        <axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="100" velocity="10"/></joint>
    </robot>"#;

    #[test]
    fn a_torque_arm_takes_torques_and_reports_them_as_efforts() {
        let model = load_urdf_str(PENDULUM).unwrap();
        let mut arm = TorqueArm::new(&model, 1000.0, 100.0).unwrap();
        assert_eq!(arm.actuation(), Actuation::Torques);
        assert_eq!(arm.joint_names(), ["swing"]);
        let valves = Command::Valves {
            ext_volts: vec![5.0],
            flex_volts: vec![5.0],
        };
        assert!(arm.write(&valves).is_err());
        let too_many = Command::Torques {
            newton_metres: vec![1.0, 2.0],
        };
        assert!(arm.write(&too_many).is_err());
        arm.write(&Command::Torques {
            newton_metres: vec![2.0],
        })
        .unwrap();
        for _ in 0..10 {
            arm.advance().unwrap();
        }
        let frame = arm.read_sensors();
        assert_eq!(frame.efforts, Some(vec![2.0]));
        assert!(frame.pressures.is_none());
        assert!((frame.time_secs - 0.1).abs() < 1e-12);
        // A torque about +y turns the hanging pendulum one way: it moved and moves.
        assert!(frame.positions[0].abs() > 1e-3 && frame.velocities[0].abs() > 1e-3);
    }

    #[test]
    fn rates_that_would_never_finish_are_refused() {
        let model = load_urdf_str(PENDULUM).unwrap();
        assert!(TorqueArm::new(&model, 1e9, 100.0).is_err());
        assert!(TorqueArm::new(&model, 150.0, 100.0).is_err());
        assert!(TorqueArm::new(&model, f64::NAN, 100.0).is_err());
    }
}

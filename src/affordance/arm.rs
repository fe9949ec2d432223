//! The simulated 7-DoF human arm of Chapter 4 (seed 4.4) holding objects, its model-predictive
//! controller, and one holding trial: the reach out, the hand-over, three seconds of holding
//! the object level, and what proprioception measured meanwhile.
//!
//! **Integrator.** The seed integrated with Euler's method; here each step is classical
//! fourth-order Runge-Kutta on the articulated-body forward dynamics, `dt` = 1 ms by default, with
//! the torque held over each control period (zero-order hold). The tests check its fourth-order
//! convergence.
//!
//! **Controller.** Every control period (10 ms, the seed's 100 Hz sensing) the controller plans
//! the minimum-angular-acceleration cubic from the measured `(θ, θ̇)` to where the reference will
//! be one horizon later, and applies the torque its internal model needs for that plan's first
//! acceleration, `τ = RNEA_internal(θ, θ̇, θ̈_plan(0))` (4.2). The internal model is the arm plus
//! the object as the current belief describes it, so a wrong belief shows as a drop or a lift.
//! The receding cubic's first acceleration is `6e/T² − 4ė/T` for the error `e`: the plan is a
//! computed-torque law whose stiffness the horizon sets.

use nalgebra::{Matrix3, Vector3};
use rand::Rng;
use rand_distr::{Distribution, Normal};
use serde::{Deserialize, Serialize};

use crate::dynamics::density::ObjectTrial;
use crate::dynamics::{
    aba, forward_kinematics, frame_placement, load_urdf_file, rnea, Model, RigidInertia, Transform,
};

use super::minimum_acceleration::{Cubic, Reach};
use super::AffordanceError;

/// Timing of the simulation and of the controller.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SimulationSettings {
    /// Integration step (s).
    pub dt: f64,
    /// Control and sensing period (s), a whole number of steps.
    pub control_period: f64,
    /// Planning horizon of the controller (s).
    pub horizon: f64,
    /// Duration of the reach from the hanging arm to the holding posture (s).
    pub reach_seconds: f64,
    /// The reach's jerk bound as a multiple of the least feasible (Ben-Itzhak & Karniel).
    pub reach_jerk_factor: f64,
    /// How long the arm holds the posture, empty-handed, before the hand-over (s).
    pub settle_seconds: f64,
    /// How long the object is held after the hand-over (s); the seed's figures show 3 s.
    pub hold_seconds: f64,
    /// The most torque any joint can give (N·m); the URDF's effort limit.
    pub max_torque: f64,
}

impl Default for SimulationSettings {
    fn default() -> Self {
        Self {
            dt: 0.001,
            control_period: 0.01,
            horizon: 0.3,
            reach_seconds: 1.0,
            reach_jerk_factor: 1.5,
            settle_seconds: 1.0,
            hold_seconds: 3.0,
            max_torque: 80.0,
        }
    }
}

impl SimulationSettings {
    /// Checks every field; errors name it.
    pub fn validate(&self) -> Result<(), AffordanceError> {
        let positive = [
            ("simulation.dt", self.dt),
            ("simulation.control_period", self.control_period),
            ("simulation.horizon", self.horizon),
            ("simulation.reach_seconds", self.reach_seconds),
            ("simulation.hold_seconds", self.hold_seconds),
            ("simulation.max_torque", self.max_torque),
        ];
        for (name, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(AffordanceError::config(
                    name,
                    format!("{v} must be positive"),
                ));
            }
        }
        let steps = self.control_period / self.dt;
        if (steps - steps.round()).abs() > 1e-9 || steps.round() < 1.0 {
            return Err(AffordanceError::config(
                "simulation.control_period",
                format!(
                    "{} s must be a whole number of steps of {} s",
                    self.control_period, self.dt
                ),
            ));
        }
        if !(self.settle_seconds.is_finite() && self.settle_seconds >= 0.0) {
            return Err(AffordanceError::config(
                "simulation.settle_seconds",
                format!("{} must be ≥ 0", self.settle_seconds),
            ));
        }
        if !(self.reach_jerk_factor.is_finite() && self.reach_jerk_factor >= 1.0) {
            return Err(AffordanceError::config(
                "simulation.reach_jerk_factor",
                format!("{} must be at least 1", self.reach_jerk_factor),
            ));
        }
        Ok(())
    }

    fn steps_per_control(&self) -> usize {
        (self.control_period / self.dt).round() as usize
    }
}

/// Gaussian noise on what proprioception and vision report (seed 4.4.5).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SensorNoise {
    /// Standard deviation of the measured joint torques (N·m).
    pub torque: f64,
    /// Standard deviation of the measured joint accelerations (rad/s²).
    pub acceleration: f64,
    /// Relative standard deviation of each seen semi-axis.
    pub geometry: f64,
    /// Where the seen geometry's error goes.
    pub geometry_scope: GeometryScope,
}

/// Which parts of the robot see the noisy geometry (seed 4.4.5 does not say).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum GeometryScope {
    /// Vision's one estimate feeds both the controller's internal model and the density
    /// regression (`H`, `A` of 4.18).
    #[default]
    Everywhere,
    /// Only the density regression sees the noisy geometry; the internal model gets it exact.
    Estimator,
}

impl Default for SensorNoise {
    fn default() -> Self {
        Self {
            torque: 0.05,
            acceleration: 0.05,
            geometry: 0.01,
            geometry_scope: GeometryScope::Everywhere,
        }
    }
}

impl SensorNoise {
    /// No noise at all.
    pub fn none() -> Self {
        Self {
            torque: 0.0,
            acceleration: 0.0,
            geometry: 0.0,
            geometry_scope: GeometryScope::Everywhere,
        }
    }

    /// Checks every field; errors name it.
    pub fn validate(&self) -> Result<(), AffordanceError> {
        for (name, v) in [
            ("noise.torque", self.torque),
            ("noise.acceleration", self.acceleration),
            ("noise.geometry", self.geometry),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(AffordanceError::config(name, format!("{v} must be ≥ 0")));
            }
        }
        Ok(())
    }
}

/// The arm, the frame objects are held in, and its postures.
#[derive(Debug, Clone)]
pub struct Arm {
    /// The arm without an object.
    pub model: Model,
    /// The joint whose body holds the object.
    pub hand: usize,
    /// The grasp frame's index.
    pub grasp_frame: usize,
    /// Object frame in the hand body's frame: the object's x continues the hand's −z.
    pub hand_from_object: Transform,
    /// The holding posture (the arm reaching out horizontally).
    pub posture: Vec<f64>,
}

impl Arm {
    /// Loads the arm from `urdf`, holding objects at frame `grasp` in `posture` (named joint
    /// angles; the others zero).
    pub fn load(
        urdf: &std::path::Path,
        grasp: &str,
        posture: &std::collections::BTreeMap<String, f64>,
    ) -> Result<Self, AffordanceError> {
        let model = load_urdf_file(urdf)?;
        let grasp_frame = model.frame_index(grasp).ok_or_else(|| {
            AffordanceError::config(
                "arm.grasp_frame",
                format!("{}: no link {grasp:?}", urdf.display()),
            )
        })?;
        let frame = &model.frames[grasp_frame];
        let hand = frame.body.ok_or_else(|| {
            AffordanceError::config(
                "arm.grasp_frame",
                format!("{grasp:?} is fixed to the base of {}", urdf.display()),
            )
        })?;
        // R_y(+90°): object x → hand −z, object z → hand x.
        let object_axes = Matrix3::new(0.0, 0.0, 1.0, 0.0, 1.0, 0.0, -1.0, 0.0, 0.0);
        let hand_from_object = frame.body_from_frame.compose(&Transform {
            rotation: object_axes,
            translation: Vector3::zeros(),
        });
        let mut angles = vec![0.0; model.dof()];
        for (name, angle) in posture {
            let j = model.joint_index(name).ok_or_else(|| {
                AffordanceError::config(
                    "arm.posture",
                    format!("{}: no joint {name:?}", urdf.display()),
                )
            })?;
            if !angle.is_finite() {
                return Err(AffordanceError::config(
                    "arm.posture",
                    format!("{name} = {angle} is not finite"),
                ));
            }
            angles[j] = *angle;
        }
        Ok(Self {
            model,
            hand,
            grasp_frame,
            hand_from_object,
            posture: angles,
        })
    }

    /// The arm holding an object of `inertia` (given in the object frame).
    pub fn holding(&self, inertia: &RigidInertia) -> Result<Model, AffordanceError> {
        Ok(self
            .model
            .with_attached(self.hand, &inertia.to_parent(&self.hand_from_object))?)
    }

    /// World placement of the object frame at configuration `q`.
    pub fn object_placement(
        &self,
        data: &mut crate::dynamics::Data,
        q: &[f64],
    ) -> Result<Transform, AffordanceError> {
        forward_kinematics(&self.model, data, q)?;
        let hand = data.body_placement(self.hand);
        Ok(hand.compose(&self.hand_from_object))
    }

    /// World height of `point` (object frame) at `q` (m).
    pub fn height_of(
        &self,
        data: &mut crate::dynamics::Data,
        q: &[f64],
        point: &Vector3<f64>,
    ) -> Result<f64, AffordanceError> {
        Ok(self.object_placement(data, q)?.transform_point(point).z)
    }

    /// The grasp frame's world placement at `q` (for reports).
    pub fn grasp_placement(
        &self,
        data: &mut crate::dynamics::Data,
        q: &[f64],
    ) -> Result<Transform, AffordanceError> {
        forward_kinematics(&self.model, data, q)?;
        Ok(frame_placement(&self.model, data, self.grasp_frame))
    }
}

/// One proprioceptive sample: the state, the torque applied and the acceleration that followed.
#[derive(Debug, Clone)]
pub struct Sample {
    /// Time since the hand-over (s).
    pub time: f64,
    /// Joint angles.
    pub q: Vec<f64>,
    /// Joint velocities.
    pub qd: Vec<f64>,
    /// Joint accelerations the torques produced.
    pub qdd: Vec<f64>,
    /// Joint torques applied.
    pub tau: Vec<f64>,
}

/// Receding-horizon minimum-acceleration control through an internal model.
struct Controller<'m> {
    internal: &'m Model,
    data: crate::dynamics::Data,
    horizon: f64,
    max_torque: f64,
}

impl<'m> Controller<'m> {
    fn new(internal: &'m Model, settings: &SimulationSettings) -> Self {
        Self {
            internal,
            data: internal.data(),
            horizon: settings.horizon,
            max_torque: settings.max_torque,
        }
    }

    /// The torque for the plan from `(q, qd)` to `(target, target_velocity)` one horizon ahead.
    fn torque(
        &mut self,
        q: &[f64],
        qd: &[f64],
        target: &[f64],
        target_velocity: &[f64],
    ) -> Result<Vec<f64>, AffordanceError> {
        let qdd: Vec<f64> = (0..q.len())
            .map(|j| {
                Cubic::new(q[j], qd[j], target[j], target_velocity[j], self.horizon)
                    .initial_acceleration()
            })
            .collect();
        Ok(rnea(self.internal, &mut self.data, q, qd, &qdd)?
            .iter()
            .map(|t| t.clamp(-self.max_torque, self.max_torque))
            .collect())
    }
}

/// Fourth-order Runge-Kutta steps of `model` under constant torques `tau`.
pub struct Integrator<'m> {
    model: &'m Model,
    data: crate::dynamics::Data,
}

impl<'m> Integrator<'m> {
    /// An integrator for `model`.
    pub fn new(model: &'m Model) -> Self {
        Self {
            model,
            data: model.data(),
        }
    }

    /// Joint accelerations at `(q, qd)` under `tau`.
    pub fn acceleration(
        &mut self,
        q: &[f64],
        qd: &[f64],
        tau: &[f64],
    ) -> Result<Vec<f64>, AffordanceError> {
        Ok(aba(self.model, &mut self.data, q, qd, tau)?
            .iter()
            .copied()
            .collect())
    }

    /// One RK4 step of `dt` from `(q, qd)`, in place.
    pub fn step(
        &mut self,
        q: &mut [f64],
        qd: &mut [f64],
        tau: &[f64],
        dt: f64,
    ) -> Result<(), AffordanceError> {
        let a1 = self.acceleration(q, qd, tau)?;
        self.step_from(q, qd, tau, dt, a1)
    }

    /// [`Integrator::step`] given the acceleration at the start, `a1` (what a sensor sample
    /// at that state already computed).
    pub fn step_from(
        &mut self,
        q: &mut [f64],
        qd: &mut [f64],
        tau: &[f64],
        dt: f64,
        a1: Vec<f64>,
    ) -> Result<(), AffordanceError> {
        let n = q.len();
        let shifted = |base: &[f64], slope: &[f64], h: f64| -> Vec<f64> {
            base.iter().zip(slope).map(|(b, s)| b + h * s).collect()
        };
        let diverged = |e: AffordanceError, model: &Model| match e {
            AffordanceError::Dynamics(crate::dynamics::DynamicsError::NonFinite {
                index, ..
            }) => AffordanceError::Diverged {
                joint: model.joints[index.min(model.dof() - 1)].name.clone(),
            },
            e => e,
        };
        let model = self.model;
        let v1 = qd.to_vec();
        let (q2, v2) = (shifted(q, &v1, dt / 2.0), shifted(qd, &a1, dt / 2.0));
        let a2 = self
            .acceleration(&q2, &v2, tau)
            .map_err(|e| diverged(e, model))?;
        let (q3, v3) = (shifted(q, &v2, dt / 2.0), shifted(qd, &a2, dt / 2.0));
        let a3 = self
            .acceleration(&q3, &v3, tau)
            .map_err(|e| diverged(e, model))?;
        let (q4, v4) = (shifted(q, &v3, dt), shifted(qd, &a3, dt));
        let a4 = self
            .acceleration(&q4, &v4, tau)
            .map_err(|e| diverged(e, model))?;
        for j in 0..n {
            q[j] += dt / 6.0 * (v1[j] + 2.0 * v2[j] + 2.0 * v3[j] + v4[j]);
            qd[j] += dt / 6.0 * (a1[j] + 2.0 * a2[j] + 2.0 * a3[j] + a4[j]);
        }
        if let Some(j) = (0..n).find(|&j| !(q[j].is_finite() && qd[j].is_finite())) {
            return Err(AffordanceError::Diverged {
                joint: self.model.joints[j].name.clone(),
            });
        }
        Ok(())
    }
}

/// What happened in one holding trial.
#[derive(Debug, Clone)]
pub struct HoldingRecord {
    /// Samples from the hand-over on, one per control period.
    pub samples: Vec<Sample>,
    /// Height of the object's centroid relative to the hand-over, per sample (m).
    pub height: Vec<f64>,
}

/// Simulates one trial: the reach (bounded-jerk plan from the hanging arm to the posture,
/// tracked by the controller with the bare arm's model) and a settling hold, the hand-over of `object_inertia` (true)
/// while the controller switches to `believed_inertia`, and the hold.
pub fn simulate_holding(
    arm: &Arm,
    object_inertia: &RigidInertia,
    believed_inertia: &RigidInertia,
    centroid: &Vector3<f64>,
    settings: &SimulationSettings,
) -> Result<HoldingRecord, AffordanceError> {
    let n = arm.model.dof();
    let rest = vec![0.0; n];
    let reach = Reach::new(
        &rest,
        &arm.posture,
        settings.reach_seconds,
        settings.reach_jerk_factor,
    )?;
    let steps = settings.steps_per_control();
    let (mut q, mut qd) = (rest.clone(), vec![0.0; n]);
    // The reach: the bare arm, perfectly known.
    {
        let mut controller = Controller::new(&arm.model, settings);
        let mut integrator = Integrator::new(&arm.model);
        let periods = ((settings.reach_seconds + settings.settle_seconds) / settings.control_period)
            .round() as usize;
        for k in 0..periods {
            let (target, target_velocity) =
                reach.at(k as f64 * settings.control_period + settings.horizon);
            let tau = controller.torque(&q, &qd, &target, &target_velocity)?;
            for _ in 0..steps {
                integrator.step(&mut q, &mut qd, &tau, settings.dt)?;
            }
        }
    }
    // The hold: the true object in the world, the believed one in the internal model.
    let truth = arm.holding(object_inertia)?;
    let internal = arm.holding(believed_inertia)?;
    let mut controller = Controller::new(&internal, settings);
    let mut integrator = Integrator::new(&truth);
    let mut kinematics = arm.model.data();
    let still = vec![0.0; n];
    let periods = (settings.hold_seconds / settings.control_period).round() as usize;
    let start_height = arm.height_of(&mut kinematics, &q, centroid)?;
    let mut record = HoldingRecord {
        samples: Vec::with_capacity(periods + 1),
        height: Vec::with_capacity(periods + 1),
    };
    for k in 0..=periods {
        let tau = controller.torque(&q, &qd, &arm.posture, &still)?;
        let qdd = integrator.acceleration(&q, &qd, &tau)?;
        record
            .height
            .push(arm.height_of(&mut kinematics, &q, centroid)? - start_height);
        record.samples.push(Sample {
            time: k as f64 * settings.control_period,
            q: q.clone(),
            qd: qd.clone(),
            qdd: qdd.clone(),
            tau: tau.clone(),
        });
        if k < periods {
            // the sample's acceleration is the first step's first stage
            integrator.step_from(&mut q, &mut qd, &tau, settings.dt, qdd)?;
            for _ in 1..steps {
                integrator.step(&mut q, &mut qd, &tau, settings.dt)?;
            }
        }
    }
    Ok(record)
}

/// The identification data of a trial as proprioception measured it: accelerations and torques
/// with Gaussian noise, the object's geometry as vision saw it (`perceived`, object frame), the
/// arm's own torques from its known model (B.2).
pub fn measured_trial(
    arm: &Arm,
    record: &HoldingRecord,
    perceived: &crate::dynamics::CompositeObject,
    noise: &SensorNoise,
    rng: &mut impl Rng,
) -> Result<ObjectTrial, AffordanceError> {
    let normal = |sd: f64, name: &str| {
        Normal::new(0.0, sd).map_err(|e| AffordanceError::config(name, e.to_string()))
    };
    let acc_noise = normal(noise.acceleration, "noise.acceleration")?;
    let tau_noise = normal(noise.torque, "noise.torque")?;
    let mut states = Vec::with_capacity(record.samples.len());
    let mut torques = Vec::with_capacity(record.samples.len());
    for s in &record.samples {
        let qdd = s
            .qdd
            .iter()
            .map(|a| a + acc_noise.sample(rng))
            .collect::<Vec<f64>>();
        states.push([s.q.clone(), s.qd.clone(), qdd]);
        torques.push(
            s.tau
                .iter()
                .map(|t| t + tau_noise.sample(rng))
                .collect::<Vec<f64>>(),
        );
    }
    let in_hand = perceived.placed(&arm.hand_from_object);
    let mut data = arm.model.data();
    Ok(ObjectTrial::from_measurements(
        &arm.model, &mut data, arm.hand, &in_hand, &states, &torques,
    )?)
}

/// The signed extreme of `heights`: the largest deviation, negative for a drop.
pub fn displacement(heights: &[f64]) -> f64 {
    heights.iter().copied().fold(
        0.0,
        |best: f64, h| if h.abs() > best.abs() { h } else { best },
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn arm() -> Arm {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/robots/human_arm_7dof.urdf");
        let posture = std::collections::BTreeMap::from([
            ("shoulder_flexion".to_string(), -1.27),
            ("elbow_flexion".to_string(), -0.3),
        ]);
        Arm::load(std::path::Path::new(path), "grasp", &posture).unwrap()
    }

    /// Free swing for 0.24 s from a tilted pose at step `dt`; returns the final angles.
    fn swing(arm: &Arm, dt: f64) -> Vec<f64> {
        let mut integrator = Integrator::new(&arm.model);
        let (mut q, mut qd) = (vec![-0.8, 0.3, 0.2, -0.6, 0.1, 0.4, 0.1], vec![0.5; 7]);
        let tau = vec![0.0; 7];
        for _ in 0..(0.24 / dt).round() as usize {
            integrator.step(&mut q, &mut qd, &tau, dt).unwrap();
        }
        q
    }

    #[test]
    fn runge_kutta_converges_at_fourth_order() {
        let arm = arm();
        let reference = swing(&arm, 0.24 / 1920.0);
        let error = |dt: f64| {
            swing(&arm, dt)
                .iter()
                .zip(&reference)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max)
        };
        let (coarse, fine) = (error(0.24 / 60.0), error(0.24 / 120.0));
        let order = (coarse / fine).log2();
        assert!(
            order > 3.6 && order < 4.4,
            "order {order:.2} ({coarse:e} → {fine:e})"
        );
    }

    #[test]
    fn a_true_internal_model_holds_the_object_still_and_a_light_one_drops_it() {
        let arm = arm();
        let rod = crate::affordance::HeldObject::rod(
            "rod",
            &crate::affordance::Material::steel(),
            0.25,
            0.025,
        );
        let truth = rod.true_inertia();
        let settings = SimulationSettings::default();
        let exact = simulate_holding(&arm, &truth, &truth, &rod.centroid(), &settings).unwrap();
        assert!(
            displacement(&exact.height).abs() < 1e-3,
            "{}",
            displacement(&exact.height)
        );
        let light = RigidInertia::zero();
        let dropped = simulate_holding(&arm, &truth, &light, &rod.centroid(), &settings).unwrap();
        assert!(displacement(&dropped.height) < -0.05);
        // the torques never exceed the effort limit
        assert!(dropped
            .samples
            .iter()
            .all(|s| s.tau.iter().all(|t| t.abs() <= settings.max_torque)));
    }

    #[test]
    fn settings_name_the_bad_field() {
        let bad = SimulationSettings {
            control_period: 0.0105,
            ..SimulationSettings::default()
        };
        let e = bad.validate().unwrap_err().to_string();
        assert!(e.contains("simulation.control_period"), "{e}");
        let e = SensorNoise {
            torque: -1.0,
            ..SensorNoise::none()
        }
        .validate()
        .unwrap_err()
        .to_string();
        assert!(e.contains("noise.torque"), "{e}");
    }
}

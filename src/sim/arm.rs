//! The simulated pneumatic arm (seed 5.1): the URDF's rigid bodies driven by one pneumatic
//! actuator per joint, sensed by potentiometers and pressure sensors, with a hand that grasps a
//! presented rod. It implements [`Robot`].
//!
//! Physics at `physics_hz` (1 kHz): the actuators' torques (plus hoses and soft limits) drive
//! the rigid-body dynamics of [`crate::dynamics`] — `(M + h C) Δθ̇ = h (τ − b)`, `θ += h θ̇`,
//! a semi-implicit Euler step whose joint damping `C` (viscous friction η and the slope of the
//! seal friction) is implicit, so the stiff friction of light joints stays stable — and then the
//! pneumatics advance over the same step with the new joint rates. Sensors are read and valve
//! commands applied at `control_hz` (100 Hz).

use nalgebra::{DMatrix, DVector};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

use super::config::ArmConfig;
use super::effects::HoseSpring;
use super::sensors::LinearSensor;
use super::SimError;
use crate::dynamics::{load_urdf_file, mass_matrix_and_bias, Data, Model, Transform};
use crate::objects::Rod;
use crate::pneumatics::{Actuator, ActuatorState, Gas};
use crate::robot::{
    backward_difference, Actuation, ChamberPressures, Command, CommandError, GraspCue, GraspSignal,
    PidGains, Robot, SensorFrame,
};

/// The simulated arm.
#[derive(Debug, Clone)]
pub struct PneumaticArm {
    config: ArmConfig,
    names: Vec<String>,
    model: Model,
    held_model: Model,
    data: Data,
    actuators: Vec<Actuator>,
    /// Pneumatic state per joint.
    pub pneumatic: Vec<ActuatorState>,
    pots: Vec<LinearSensor>,
    nominal_pots: Vec<LinearSensor>,
    pid_gains: Vec<PidGains>,
    pressure: LinearSensor,
    hoses: Vec<HoseSpring>,
    limits: Vec<(f64, f64)>,
    /// Joint angles (rad).
    pub q: Vec<f64>,
    /// Joint rates (rad/s).
    pub qd: Vec<f64>,
    ext_volts: Vec<f64>,
    /// The valve commands on their way down the lines: `delay + 1` slots of n joints, the
    /// extension then the flexion commands (see `config::LinesConfig`); empty without a delay.
    line_ext: Vec<f64>,
    line_flex: Vec<f64>,
    /// Physics steps of transport delay.
    line_delay_steps: usize,
    /// Physics steps taken (the lines' ring position).
    steps_taken: usize,
    flex_volts: Vec<f64>,
    time: f64,
    rng: ChaCha8Rng,
    hand: usize,
    grasp_body: usize,
    body_from_grasp: Transform,
    presented: Option<Rod>,
    held: Option<Rod>,
    tau: Vec<f64>,
    arms: Vec<f64>,
    /// The last potentiometer readings and their time, for the velocities of the next.
    last_reading: Option<(f64, Vec<f64>)>,
}

impl PneumaticArm {
    /// Builds the arm from a configuration; `seed` drives sensor noise and calibration offsets.
    pub fn new(config: ArmConfig, seed: u64) -> Result<Self, SimError> {
        config.validate()?;
        let model = load_urdf_file(&config.urdf)?;
        let names: Vec<String> = model.joints.iter().map(|j| j.name.clone()).collect();
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let offset_noise = Normal::new(0.0, config.effects.calibration_offset_sd_volts.max(1e-12))
            .map_err(|e| SimError::Config {
                what: "effects.calibration_offset_sd_volts".into(),
                reason: e.to_string(),
            })?;
        let mut actuators = Vec::new();
        let mut pots = Vec::new();
        let mut nominal_pots = Vec::new();
        let mut pid_gains = Vec::new();
        let mut limits = Vec::new();
        let mut q = Vec::new();
        for joint in &model.joints {
            let jc = config
                .joint
                .iter()
                .find(|c| c.name == joint.name)
                .ok_or_else(|| SimError::Config {
                    what: format!("joint {:?}", joint.name),
                    reason: "the URDF has it but the arm configuration has no [[joint]] entry"
                        .into(),
                })?;
            let range = joint.limits.ok_or_else(|| SimError::Config {
                what: format!("joint {:?}", joint.name),
                reason: "a pneumatic joint needs position limits (continuous joints have none)"
                    .into(),
            })?;
            let mut ac = jc.actuator;
            if !config.effects.seal_friction {
                ac.friction = None;
            }
            let extra = config.lines.extra_volume_m3();
            ac.cylinder.dead_volume_ext_m3 += extra;
            ac.cylinder.dead_volume_flex_m3 += extra;
            let actuator = Actuator::new(&joint.name, ac, config.supply, Gas::default(), range)?;
            let mid = 0.5 * (range.0 + range.1);
            let arm = actuator.config.linkage.moment_arm(mid);
            if !(jc.pot_gain.is_finite()
                && jc.pot_gain != 0.0
                && jc.pot_gain.signum() == arm.signum())
            {
                return Err(SimError::Config {
                    what: format!("joint {:?}", joint.name),
                    reason: format!(
                        "pot_gain {} must be non-zero with the sign of the moment arm ({:+.4} m), \
                         so that extending the cylinder raises the reading",
                        jc.pot_gain, arm
                    ),
                });
            }
            let nominal = LinearSensor {
                gain: jc.pot_gain,
                offset: jc.pot_offset,
                noise_volts: config.sensors.pot_noise_volts,
                bits: config.sensors.pot_bits,
            };
            let mut actual = nominal;
            if config.effects.calibration_offsets {
                actual.offset += offset_noise.sample(&mut rng);
            }
            let initial = jc.initial_rad.unwrap_or(mid);
            if !(initial >= range.0 && initial <= range.1) {
                return Err(SimError::Config {
                    what: format!("joint {:?}", joint.name),
                    reason: format!(
                        "initial_rad {initial} is outside [{}, {}]",
                        range.0, range.1
                    ),
                });
            }
            q.push(initial);
            actuators.push(actuator);
            pots.push(actual);
            nominal_pots.push(nominal);
            pid_gains.push(jc.pid);
            limits.push(range);
        }
        let hoses = if config.effects.hoses {
            config
                .hose
                .iter()
                .map(|h| HoseSpring::new(h, &names))
                .collect::<Result<Vec<_>, _>>()?
        } else {
            Vec::new()
        };
        let hand = model
            .joint_index(&config.hand_joint)
            .ok_or_else(|| SimError::Config {
                what: "hand_joint".into(),
                reason: format!("no joint {:?} in the URDF", config.hand_joint),
            })?;
        let grasp = model
            .frame_index(&config.grasp_frame)
            .ok_or_else(|| SimError::Config {
                what: "grasp_frame".into(),
                reason: format!("no link {:?} in the URDF", config.grasp_frame),
            })?;
        let frame = &model.frames[grasp];
        let grasp_body = frame.body.ok_or_else(|| SimError::Config {
            what: "grasp_frame".into(),
            reason: "the grasp frame is fixed to the base, not to the hand".into(),
        })?;
        let pneumatic = actuators.iter().map(|a| a.rest_state()).collect();
        let n = names.len();
        let line_delay_steps = (config.lines.delay_secs() * config.physics_hz).round() as usize;
        let pressure = LinearSensor {
            gain: config.sensors.pressure_volts_per_pa,
            offset: config.sensors.pressure_offset_volts,
            noise_volts: config.sensors.pressure_noise_volts,
            bits: config.sensors.pressure_bits,
        };
        Ok(Self {
            data: model.data(),
            held_model: model.clone(),
            body_from_grasp: frame.body_from_frame,
            model,
            config,
            names,
            actuators,
            pneumatic,
            pots,
            nominal_pots,
            pid_gains,
            pressure,
            hoses,
            limits,
            qd: vec![0.0; n],
            q,
            ext_volts: vec![5.0; n],
            flex_volts: vec![5.0; n],
            line_ext: line_ring(n, line_delay_steps),
            line_flex: line_ring(n, line_delay_steps),
            line_delay_steps,
            steps_taken: 0,
            time: 0.0,
            rng,
            hand,
            grasp_body,
            presented: None,
            held: None,
            tau: vec![0.0; n],
            arms: vec![0.0; n],
            last_reading: None,
        })
    }

    /// The configuration it was built from.
    pub fn config(&self) -> &ArmConfig {
        &self.config
    }

    /// The rigid-body model (without any held object).
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// The configured gains of the cascaded PID (5.6)-(5.8), per joint in joint order.
    pub fn pid_gains(&self) -> &[PidGains] {
        &self.pid_gains
    }

    /// The nominal potentiometer calibrations (what a controller is told), per joint.
    pub fn nominal_potentiometers(&self) -> &[LinearSensor] {
        &self.nominal_pots
    }

    /// A cue on the hand's `signal` that the hand has closed on an object, from what a
    /// controller is told of the arm: the hand's nominal calibration, open at its lower limit
    /// and closed at `closed_fraction` of its upper one.
    pub fn grasp_cue(&self, signal: GraspSignal, closed_fraction: f64) -> GraspCue {
        let pot = &self.nominal_pots[self.hand];
        let (lo, hi) = self.limits[self.hand];
        let volts = |angle: f64| pot.gain * angle + pot.offset;
        GraspCue::new(signal, self.hand, volts(lo), volts(closed_fraction * hi))
    }

    /// Joint ranges (rad).
    pub fn limits(&self) -> &[(f64, f64)] {
        &self.limits
    }

    /// Simulated time (s).
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Presents a rod at the hand: it is grasped once the hand closes.
    pub fn present(&mut self, rod: Rod) {
        self.presented = Some(rod);
    }

    /// The rod held, if any.
    pub fn held(&self) -> Option<&Rod> {
        self.held.as_ref()
    }

    /// Index of the hand joint.
    pub fn hand_joint(&self) -> usize {
        self.hand
    }

    /// Applied joint torques of the last physics step (N·m).
    pub fn applied_torques(&self) -> &[f64] {
        &self.tau
    }

    fn joint_torques(&self, q: &[f64], qd: &[f64], arms: &[f64], tau: &mut [f64]) {
        for (j, act) in self.actuators.iter().enumerate() {
            tau[j] = act.torque_with_arm(&self.pneumatic[j], arms[j], qd[j]);
            if self.config.effects.soft_limits {
                tau[j] += self
                    .config
                    .effects
                    .soft_limit
                    .torque(q[j], qd[j], self.limits[j]);
            }
        }
        for hose in &self.hoses {
            hose.add_torques(q, tau);
        }
    }

    fn update_grasp(&mut self) {
        let (_, hi) = self.limits[self.hand];
        let closing = self.q[self.hand];
        match (&self.held, &self.presented) {
            (None, Some(rod)) if closing >= 0.8 * hi => {
                let inertia = rod.inertia_in(&self.body_from_grasp);
                if let Ok(held) = self.model.with_attached(self.grasp_body, &inertia) {
                    self.held_model = held;
                    self.held = self.presented.take();
                }
            }
            (Some(_), _) if closing < 0.4 * hi => {
                self.held_model = self.model.clone();
                self.held = None;
            }
            _ => {}
        }
    }

    /// One physics step of `1 / physics_hz` seconds.
    pub fn physics_step(&mut self) -> Result<(), SimError> {
        let h = 1.0 / self.config.physics_hz;
        let n = self.names.len();
        let mut tau = std::mem::take(&mut self.tau);
        let mut arms = std::mem::take(&mut self.arms);
        for (j, act) in self.actuators.iter().enumerate() {
            arms[j] = act.config.linkage.moment_arm(self.q[j]);
        }
        self.joint_torques(&self.q, &self.qd, &arms, &mut tau);
        // Implicit damping: C_jj = η_j − ∂τ_j/∂θ̇_j (the seal friction's slope, soft limits).
        let mut damping = [0.0; 64];
        let mut damping_heap = Vec::new();
        let damping: &mut [f64] = if n <= 64 {
            &mut damping[..n]
        } else {
            damping_heap.resize(n, 0.0);
            &mut damping_heap
        };
        for j in 0..n {
            let (q, qd) = (self.q[j], self.qd[j]);
            damping[j] = self.held_model.joints[j].damping
                // The Stribeck dip has a negative slope; only dissipation goes implicit.
                + self.actuators[j].friction_damping_with_arm(arms[j], qd).max(0.0)
                + if self.config.effects.soft_limits {
                    self.config.effects.soft_limit.damping_at(q, qd, self.limits[j])
                } else {
                    0.0
                };
        }
        let (m, bias) = mass_matrix_and_bias(&self.held_model, &mut self.data, &self.q, &self.qd)?;
        let mut m: DMatrix<f64> = m.clone();
        let rhs = DVector::from_iterator(n, (0..n).map(|j| h * (tau[j] - bias[j])));
        for j in 0..n {
            m[(j, j)] += h * damping[j];
        }
        let chol = m.cholesky().ok_or_else(|| SimError::BlowUp {
            time_secs: self.time,
            what: "smallest diagonal of M + hC (not positive definite)".into(),
            value: (0..n)
                .map(|j| self.data.mass_matrix[(j, j)])
                .fold(f64::INFINITY, f64::min),
        })?;
        let dqd = chol.solve(&rhs);
        for j in 0..n {
            self.qd[j] += dqd[j];
            self.q[j] += h * self.qd[j];
        }
        // The commands enter the lines now and reach the chambers `line_delay_steps` later;
        // without a delay they act at once.
        let (ext, flex): (&[f64], &[f64]) = if self.line_delay_steps == 0 {
            (&self.ext_volts, &self.flex_volts)
        } else {
            let slots = self.line_delay_steps + 1;
            let (write, read) = (
                (self.steps_taken % slots) * n,
                ((self.steps_taken + 1) % slots) * n,
            );
            self.line_ext[write..write + n].copy_from_slice(&self.ext_volts);
            self.line_flex[write..write + n].copy_from_slice(&self.flex_volts);
            (
                &self.line_ext[read..read + n],
                &self.line_flex[read..read + n],
            )
        };
        for (j, act) in self.actuators.iter().enumerate() {
            act.advance(
                &mut self.pneumatic[j],
                h,
                self.q[j],
                self.qd[j],
                ext[j],
                flex[j],
            );
        }
        self.steps_taken += 1;
        self.tau = tau;
        self.arms = arms;
        self.time += h;
        self.check_finite()?;
        self.update_grasp();
        Ok(())
    }

    fn check_finite(&self) -> Result<(), SimError> {
        for j in 0..self.names.len() {
            let s = &self.pneumatic[j];
            let values = [
                ("angle", self.q[j]),
                ("rate", self.qd[j]),
                ("extension pressure", s.p_ext),
                ("flexion pressure", s.p_flex),
            ];
            for (what, v) in values {
                if !v.is_finite() {
                    return Err(SimError::BlowUp {
                        time_secs: self.time,
                        what: format!("{} {what}", self.names[j]),
                        value: v,
                    });
                }
            }
            if self.qd[j].abs() > self.config.max_joint_speed_rad_s {
                return Err(SimError::BlowUp {
                    time_secs: self.time,
                    what: format!(
                        "{} rate beyond {} rad/s",
                        self.names[j], self.config.max_joint_speed_rad_s
                    ),
                    value: self.qd[j],
                });
            }
        }
        Ok(())
    }

    /// Potentiometer reading of joint `j` without noise (what the joint angle stands for).
    pub fn pot_volts_exact(&self, j: usize) -> f64 {
        let p = &self.pots[j];
        p.gain * self.q[j] + p.offset
    }
}

/// The lines' ring of commands for `n` joints and `delay` physics steps (none without a
/// delay): `delay + 1` slots, all at the closed 5 V.
fn line_ring(n: usize, delay: usize) -> Vec<f64> {
    if delay == 0 {
        Vec::new()
    } else {
        vec![5.0; n * (delay + 1)]
    }
}

impl Robot for PneumaticArm {
    type Error = SimError;

    fn joint_names(&self) -> &[String] {
        &self.names
    }

    fn actuation(&self) -> Actuation {
        Actuation::Valves
    }

    fn control_period_secs(&self) -> f64 {
        1.0 / self.config.control_hz
    }

    /// Potentiometer and pressure readings (V); the velocities are the backward difference of
    /// successive potentiometer readings (V/s), as a driver of the real arm, which has no
    /// velocity sensor, would report them.
    fn read_sensors(&mut self) -> SensorFrame {
        let atm = self.config.supply.atmosphere_pa;
        let n = self.names.len();
        let mut positions = Vec::with_capacity(n);
        let mut pressures = ChamberPressures {
            ext_volts: Vec::with_capacity(n),
            flex_volts: Vec::with_capacity(n),
        };
        for j in 0..n {
            positions.push(self.pots[j].read(self.q[j], &mut self.rng));
            let s = self.pneumatic[j];
            pressures
                .ext_volts
                .push(self.pressure.read(s.p_ext - atm, &mut self.rng));
            pressures
                .flex_volts
                .push(self.pressure.read(s.p_flex - atm, &mut self.rng));
        }
        let velocities = backward_difference(
            self.last_reading.as_ref().map(|(t, q)| (*t, q.as_slice())),
            self.time,
            &positions,
        );
        // the previous reading's buffer is reused: one allocation for the arm, not per period
        match &mut self.last_reading {
            Some((t, q)) => {
                *t = self.time;
                q.clone_from(&positions);
            }
            None => self.last_reading = Some((self.time, positions.clone())),
        }
        SensorFrame {
            time_secs: self.time,
            positions,
            velocities,
            pressures: Some(pressures),
            efforts: None,
            accelerations: None,
        }
    }

    fn write(&mut self, command: &Command) -> Result<(), SimError> {
        command
            .check(Actuation::Valves, self.names.len())
            .map_err(|e| SimError::Command {
                reason: match e {
                    CommandError::NonFinite { what, joint, value } => format!(
                        "joint {:?}: {what} valve command {value} is not finite",
                        self.names[joint]
                    ),
                    other => other.to_string(),
                },
            })?;
        if let Some((ext_volts, flex_volts)) = command.valve_volts() {
            for (j, (&e, &f)) in ext_volts.iter().zip(flex_volts).enumerate() {
                self.ext_volts[j] = e.clamp(0.0, 10.0);
                self.flex_volts[j] = f.clamp(0.0, 10.0);
            }
        }
        Ok(())
    }

    fn advance(&mut self) -> Result<(), SimError> {
        let steps = (self.config.physics_hz / self.config.control_hz).round() as usize;
        for _ in 0..steps {
            self.physics_step()?;
        }
        Ok(())
    }
}

/// One semi-implicit Euler step of the rigid-body dynamics under joint torques `tau`:
/// `θ̇ += h ABA(θ, θ̇, τ)`, `θ += h θ̇` (the arm's integrator without the implicit damping).
pub fn semi_implicit_euler_step(
    model: &Model,
    data: &mut Data,
    q: &mut [f64],
    qd: &mut [f64],
    tau: &[f64],
    h: f64,
) -> Result<(), SimError> {
    let qdd = crate::dynamics::aba(model, data, q, qd, tau)?;
    for j in 0..q.len() {
        qd[j] += h * qdd[j];
        q[j] += h * qd[j];
    }
    Ok(())
}

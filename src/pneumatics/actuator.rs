//! One pneumatic joint actuator: a double-acting cylinder on a two-pivot linkage, fed by two
//! proportional valves (one per chamber), with seal friction. Given the joint angle and rate
//! it produces the joint torque `τ = J(θ) F` (seed 5.2) and advances its chamber pressures and
//! valve spools over a time step, sub-stepped so the 1 kHz physics stays accurate.

use super::chamber::{advance_pressure, net_inflow};
use super::cylinder::CylinderConfig;
use super::friction::FrictionConfig;
use super::gas::Gas;
use super::linkage::LinkageConfig;
use super::orifice::OrificeLaw;
use super::supply::SupplyConfig;
use super::valve::ValveConfig;
use super::PneumaticsError;

/// Everything that describes one joint's actuator.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ActuatorConfig {
    /// Cylinder geometry.
    pub cylinder: CylinderConfig,
    /// Linkage geometry.
    pub linkage: LinkageConfig,
    /// Valve of each chamber (both the same).
    pub valve: ValveConfig,
    /// Seal friction; `None` switches it off.
    pub friction: Option<FrictionConfig>,
    /// Longest pneumatic sub-step (s).
    pub max_substep_secs: f64,
}

impl Default for ActuatorConfig {
    fn default() -> Self {
        Self {
            cylinder: CylinderConfig::default(),
            linkage: LinkageConfig::default(),
            valve: ValveConfig::default(),
            friction: Some(FrictionConfig::default()),
            max_substep_secs: 2.5e-4,
        }
    }
}

/// The pneumatic state of one actuator.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ActuatorState {
    /// Extension chamber pressure, absolute (Pa).
    pub p_ext: f64,
    /// Flexion chamber pressure, absolute (Pa).
    pub p_flex: f64,
    /// Extension valve spool position (V).
    pub spool_ext: f64,
    /// Flexion valve spool position (V).
    pub spool_flex: f64,
}

/// A validated actuator for a joint with range `[lo, hi]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Actuator {
    /// The configuration.
    pub config: ActuatorConfig,
    /// Supply and atmosphere.
    pub supply: SupplyConfig,
    /// Working gas.
    pub gas: Gas,
    /// Cylinder length at full retraction (m): rod extension is `L(θ) − retracted_length`.
    pub retracted_length_m: f64,
    law: OrificeLaw,
}

impl Actuator {
    /// Builds and checks an actuator for a joint named `joint` with range `[lo, hi]` (rad):
    /// the joint's travel must fit the cylinder's stroke; the travel is centred in it.
    pub fn new(
        joint: &str,
        config: ActuatorConfig,
        supply: SupplyConfig,
        gas: Gas,
        (lo, hi): (f64, f64),
    ) -> Result<Self, PneumaticsError> {
        config.cylinder.validate(joint)?;
        config.valve.validate(joint)?;
        config.linkage.validate(joint, lo, hi)?;
        supply.validate()?;
        if !(config.max_substep_secs > 0.0 && config.max_substep_secs <= 1e-3) {
            return Err(PneumaticsError::InvalidConfig {
                what: joint.to_string(),
                field: "max_substep_secs",
                value: config.max_substep_secs,
                rule: "must be in (0, 1 ms]: longer pneumatic steps are unstable or inaccurate",
            });
        }
        let (l_lo, l_hi) = (config.linkage.length(lo), config.linkage.length(hi));
        let (l_min, l_max) = (l_lo.min(l_hi), l_lo.max(l_hi));
        let travel = l_max - l_min;
        if travel > config.cylinder.stroke_m {
            return Err(PneumaticsError::InvalidConfig {
                what: joint.to_string(),
                field: "stroke_m",
                value: config.cylinder.stroke_m,
                rule: "is shorter than the rod travel the joint range needs",
            });
        }
        Ok(Self {
            config,
            supply,
            gas,
            retracted_length_m: 0.5 * (l_min + l_max) - 0.5 * config.cylinder.stroke_m,
            law: OrificeLaw::new(&gas),
        })
    }

    /// Both chambers at atmosphere, valves at 5 V (closed).
    pub fn rest_state(&self) -> ActuatorState {
        ActuatorState {
            p_ext: self.supply.atmosphere_pa,
            p_flex: self.supply.atmosphere_pa,
            spool_ext: 5.0,
            spool_flex: 5.0,
        }
    }

    /// Rod extension x(θ) (m from full retraction).
    #[inline]
    pub fn extension(&self, theta: f64) -> f64 {
        self.config.linkage.length(theta) - self.retracted_length_m
    }

    /// Rod force (N) for the state, at rod velocity `rod_velocity` (m/s).
    #[inline]
    pub fn rod_force(&self, state: &ActuatorState, rod_velocity: f64) -> f64 {
        let pressure = self.config.cylinder.pressure_force(
            state.p_ext,
            state.p_flex,
            self.supply.atmosphere_pa,
        );
        let friction = self.config.friction.map_or(0.0, |f| f.force(rod_velocity));
        pressure - friction
    }

    /// Joint torque `τ = J(θ) F` (N·m) at angle `theta` and rate `theta_rate`.
    #[inline]
    pub fn torque(&self, state: &ActuatorState, theta: f64, theta_rate: f64) -> f64 {
        let arm = self.config.linkage.moment_arm(theta);
        self.torque_with_arm(state, arm, theta_rate)
    }

    /// [`Actuator::torque`] with the moment arm `J(θ)` already known.
    #[inline]
    pub fn torque_with_arm(&self, state: &ActuatorState, arm: f64, theta_rate: f64) -> f64 {
        arm * self.rod_force(state, arm * theta_rate)
    }

    /// `−∂τ/∂θ̇ = J² F_f'(J θ̇)` (N·m·s/rad): the damping the seal friction adds at this rate.
    #[inline]
    pub fn friction_damping(&self, theta: f64, theta_rate: f64) -> f64 {
        self.friction_damping_with_arm(self.config.linkage.moment_arm(theta), theta_rate)
    }

    /// [`Actuator::friction_damping`] with the moment arm known.
    #[inline]
    pub fn friction_damping_with_arm(&self, arm: f64, theta_rate: f64) -> f64 {
        self.config
            .friction
            .map_or(0.0, |f| arm * arm * f.slope(arm * theta_rate))
    }

    /// Advances the state by `dt` seconds with valve commands `(u_e, u_f)` (V) while the joint
    /// is at `theta` moving at `theta_rate` (both held over the step).
    pub fn advance(
        &self,
        state: &mut ActuatorState,
        dt: f64,
        theta: f64,
        theta_rate: f64,
        u_e: f64,
        u_f: f64,
    ) {
        let steps = (dt / self.config.max_substep_secs).ceil().max(1.0) as usize;
        let h = dt / steps as f64;
        let cyl = &self.config.cylinder;
        let (length, arm) = self.config.linkage.length_and_arm(theta);
        let x = length - self.retracted_length_m;
        let x_rate = arm * theta_rate;
        let (v1, v2) = cyl.volumes(x);
        // Volume rates vanish once the rod sits against an end of the stroke.
        let inside = x > 0.0 && x < cyl.stroke_m;
        let (dv1, dv2) = if inside {
            (cyl.piston_area() * x_rate, -cyl.annulus_area() * x_rate)
        } else {
            (0.0, 0.0)
        };
        let (ps, pa) = (self.supply.supply_pa, self.supply.atmosphere_pa);
        let valve = &self.config.valve;
        let decay = valve.spool_decay(h);
        let rt = self.gas.gas_constant * self.gas.temperature_k;
        for _ in 0..steps {
            state.spool_ext = valve.follow(state.spool_ext, u_e, decay);
            state.spool_flex = valve.follow(state.spool_flex, u_f, decay);
            let ports_e = valve.port_areas(state.spool_ext);
            let ports_f = valve.port_areas(state.spool_flex);
            state.p_ext =
                advance_pressure(&self.law, rt, &ports_e, state.p_ext, v1, dv1, ps, pa, h);
            state.p_flex =
                advance_pressure(&self.law, rt, &ports_f, state.p_flex, v2, dv2, ps, pa, h);
        }
    }

    /// The steady pressure of a blocked chamber whose valve sits at `volts` (Figure 5.4):
    /// the pressure at which supply inflow equals exhaust outflow, by bisection.
    pub fn equilibrium_pressure(&self, volts: f64) -> f64 {
        let ports = self.config.valve.port_areas(volts);
        let (ps, pa) = (self.supply.supply_pa, self.supply.atmosphere_pa);
        let net = |p: f64| net_inflow(&self.law, &ports, p, ps, pa).0;
        let (mut lo, mut hi) = (pa, ps);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if net(mid) > 0.0 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        0.5 * (lo + hi)
    }
}

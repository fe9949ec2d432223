//! The baseline controller of seed 5.2.1 (Figure 5.5): per joint a PID on the potentiometer
//! error gives a desired pressure difference (5.6), a P controller on the measured pressure
//! difference gives the valve command `u` (5.7), sent as `u^e = 5 + u`, `u^f = 5 − u` (5.8).

pub use crate::robot::PidGains;

/// The cascaded PID of all joints, with its integrator and derivative state.
#[derive(Debug, Clone, PartialEq)]
pub struct CascadedPid {
    gains: Vec<PidGains>,
    dt: f64,
    integral: Vec<f64>,
    previous_error: Vec<Option<f64>>,
}

impl CascadedPid {
    /// A controller for joints with `gains`, run every `dt` seconds.
    pub fn new(gains: Vec<PidGains>, dt: f64) -> Self {
        let n = gains.len();
        Self {
            gains,
            dt,
            integral: vec![0.0; n],
            previous_error: vec![None; n],
        }
    }

    /// The desired pressure difference `d̂` of (5.6) plus an optional feed-forward `d_ff` (V);
    /// updates the integrator.
    pub fn desired_pressure_difference(&mut self, j: usize, q_desired: f64, q: f64) -> f64 {
        let g = &self.gains[j];
        let error = q_desired - q;
        let rate = match self.previous_error[j] {
            Some(prev) => (error - prev) / self.dt,
            None => 0.0,
        };
        self.previous_error[j] = Some(error);
        if g.ki > 0.0 {
            let limit = g.integral_limit_volts / g.ki;
            self.integral[j] = (self.integral[j] + error * self.dt).clamp(-limit, limit);
        }
        g.kp * error + g.kd * rate + g.ki * self.integral[j]
    }

    /// `u = k_u (d̂ − d)` of (5.7), clamped to ±5 V.
    pub fn valve_command(
        &self,
        j: usize,
        desired_difference: f64,
        measured_difference: f64,
    ) -> f64 {
        (self.gains[j].ku * (desired_difference - measured_difference)).clamp(-5.0, 5.0)
    }

    /// One control step for every joint: the commands `u` from desired and measured readings,
    /// with `feed_forward` desired pressure differences added to (5.6) (zero for plain PID).
    pub fn step(
        &mut self,
        q_desired: &[f64],
        q: &[f64],
        pressure_difference: &[f64],
        feed_forward: Option<&[f64]>,
    ) -> Vec<f64> {
        (0..self.gains.len())
            .map(|j| {
                let ff = feed_forward.map_or(0.0, |f| f[j]);
                let d_hat = self.desired_pressure_difference(j, q_desired[j], q[j]) + ff;
                self.valve_command(j, d_hat, pressure_difference[j])
            })
            .collect()
    }
}

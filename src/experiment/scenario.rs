//! Scenarios as data (TOML): what the arm is asked to do, and the runner that drives the
//! simulated arm through one with the control loop (`control::ControlLoop`: the cascaded PID,
//! with or without an inverse model's feed-forward), presenting the rod when the scenario says
//! and recording a 100 Hz trace.
//!
//! - `keyframes`: joint targets (angles in rad, or potentiometer readings in V) at given times,
//!   joined by minimum-jerk motions; e.g. the Mounoud & Bower trial (`scenarios/mounoud_bower.toml`):
//!   the arm rises to horizontal, the rod is presented, the hand closes on it, the arm holds.
//! - `free`: smooth random motions covering the workspace, like the seed's 120 s hand-guided
//!   recordings (`scenarios/free_120s.toml`).

use std::collections::BTreeMap;
use std::path::Path;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::control::{ControlError, ControlLoop, KeyframeTrajectory, SmoothRandomTrajectory};
use crate::objects::Rod;
use crate::robot::{InverseModel, PidOnly, Robot, SensorFrame};
use crate::sim::{PneumaticArm, SimError};

/// One keyframe: targets for some joints at a time; the others keep their previous target.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Keyframe {
    /// When the targets are reached (s).
    pub time_secs: f64,
    /// Joint angle targets (rad).
    #[serde(default)]
    pub angles_rad: BTreeMap<String, f64>,
    /// Potentiometer targets (V, nominal calibration).
    #[serde(default)]
    pub volts: BTreeMap<String, f64>,
}

/// How the desired trajectory is made.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Motion {
    /// Minimum-jerk motion through keyframes.
    Keyframes {
        /// The keyframes, in time order.
        keyframe: Vec<Keyframe>,
    },
    /// Smooth random motion.
    Free {
        /// Fraction of each joint's half-range the motion may use.
        #[serde(default = "default_fraction")]
        range_fraction: f64,
        /// Joints that hold their start angle.
        #[serde(default)]
        hold: Vec<String>,
        /// Joints that move to a fixed angle (rad) over the first 2 s and stay there, e.g.
        /// the hand closed on a held rod.
        #[serde(default)]
        fixed_rad: BTreeMap<String, f64>,
    },
}

fn default_fraction() -> f64 {
    0.8
}

/// A scenario file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Name.
    pub name: String,
    /// What it is.
    #[serde(default)]
    pub description: String,
    /// Length (s).
    pub duration_secs: f64,
    /// When the rod (if any) is presented at the hand (s); it is grasped when the hand closes.
    #[serde(default)]
    pub present_object_at_secs: Option<f64>,
    /// The desired motion.
    pub motion: Motion,
}

impl Scenario {
    /// Reads and checks a scenario file.
    pub fn load(path: &Path) -> Result<Self, SimError> {
        let text = crate::io::read_text(path).map_err(|e| SimError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
        let s: Scenario = toml::from_str(&text).map_err(|e| SimError::Parse {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
        s.validate().map_err(|reason| SimError::Parse {
            path: path.display().to_string(),
            message: reason.0,
        })?;
        Ok(s)
    }

    fn validate(&self) -> Result<(), crate::io::InvalidValue> {
        if !(self.duration_secs.is_finite()
            && self.duration_secs > 0.0
            && self.duration_secs <= 86_400.0)
        {
            return Err(crate::io::InvalidValue::from(format!(
                "duration_secs {} must be in (0, 86400]",
                self.duration_secs
            )));
        }
        if let Motion::Keyframes { keyframe } = &self.motion {
            if keyframe.is_empty() {
                return Err(crate::io::InvalidValue::from(
                    "a keyframes motion needs at least one [[motion.keyframe]]".to_string(),
                ));
            }
            for w in keyframe.windows(2) {
                if w[1].time_secs.partial_cmp(&w[0].time_secs) != Some(std::cmp::Ordering::Greater)
                {
                    return Err(crate::io::InvalidValue::from(format!(
                        "keyframe times must increase: {} then {}",
                        w[0].time_secs, w[1].time_secs
                    )));
                }
            }
            for k in keyframe {
                if let Some((j, v)) = k
                    .angles_rad
                    .iter()
                    .chain(k.volts.iter())
                    .find(|(_, v)| !v.is_finite())
                {
                    return Err(crate::io::InvalidValue::from(format!(
                        "keyframe at {} s: {j} = {v} is not finite",
                        k.time_secs
                    )));
                }
            }
        }
        if let Motion::Free {
            range_fraction,
            fixed_rad,
            ..
        } = &self.motion
        {
            if !(*range_fraction > 0.0 && *range_fraction <= 1.0) {
                return Err(crate::io::InvalidValue::from(format!(
                    "range_fraction {range_fraction} must be in (0, 1]"
                )));
            }
            if let Some((j, v)) = fixed_rad.iter().find(|(_, v)| !v.is_finite()) {
                return Err(crate::io::InvalidValue::from(format!(
                    "fixed_rad: {j} = {v} is not finite"
                )));
            }
        }
        Ok(())
    }
}

/// The recorded run: one row per control period.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct Trace {
    /// Joint names.
    pub joints: Vec<String>,
    /// Time of each row (s).
    pub time_secs: Vec<f64>,
    /// Desired potentiometer readings (V).
    pub q_desired_volts: Vec<Vec<f64>>,
    /// Measured potentiometer readings (V).
    pub q_volts: Vec<Vec<f64>>,
    /// Measured pressure differences (V).
    pub pressure_difference_volts: Vec<Vec<f64>>,
    /// Commands u (V) of (5.3).
    pub u_volts: Vec<Vec<f64>>,
    /// True joint angles (rad), simulation only.
    pub angles_rad: Vec<Vec<f64>>,
    /// Whether the rod is held, as the simulation has it (for reports; no controller sees it).
    pub holding: Vec<bool>,
    /// When the rod was grasped (s).
    pub grasp_time_secs: Option<f64>,
    /// Control periods where the feed-forward model failed (an error, a non-finite value or
    /// the wrong length) and PID ran alone.
    pub feed_forward_fallbacks: usize,
}

/// The desired angles over time for `scenario` on `arm` (seeded for free motion).
pub fn desired_trajectory(
    scenario: &Scenario,
    arm: &PneumaticArm,
    seed: u64,
) -> Result<Box<dyn Fn(f64) -> Vec<f64>>, SimError> {
    let names = arm.joint_names().to_vec();
    let start = arm.q.clone();
    let index = |name: &str| {
        names
            .iter()
            .position(|n| n == name)
            .ok_or_else(|| SimError::Config {
                what: format!("scenario {:?}", scenario.name),
                reason: format!("unknown joint {name:?}"),
            })
    };
    match &scenario.motion {
        Motion::Keyframes { keyframe } => {
            let pots = arm.nominal_potentiometers().to_vec();
            let mut current = start.clone();
            let mut keys = vec![(0.0, start.clone())];
            for k in keyframe {
                for (name, angle) in &k.angles_rad {
                    current[index(name)?] = *angle;
                }
                for (name, volts) in &k.volts {
                    let j = index(name)?;
                    current[j] = pots[j].value_of(*volts);
                }
                if k.time_secs <= 0.0 {
                    keys[0].1 = current.clone();
                } else {
                    keys.push((k.time_secs, current.clone()));
                }
            }
            let trajectory = KeyframeTrajectory::new(keys);
            Ok(Box::new(move |t| trajectory.at(t)))
        }
        Motion::Free {
            range_fraction,
            hold,
            fixed_rad,
        } => {
            let held: Vec<usize> = hold.iter().map(|h| index(h)).collect::<Result<_, _>>()?;
            let fixed: Vec<(usize, f64)> = fixed_rad
                .iter()
                .map(|(name, angle)| Ok((index(name)?, *angle)))
                .collect::<Result<_, SimError>>()?;
            let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5eed_0f7a_1ec7);
            let trajectory =
                SmoothRandomTrajectory::new(arm.limits(), &start, *range_fraction, &mut rng);
            Ok(Box::new(move |t| {
                let mut q = trajectory.at(t);
                for &j in &held {
                    q[j] = start[j];
                }
                let blend = crate::control::minimum_jerk(t / 2.0);
                for &(j, angle) in &fixed {
                    q[j] = start[j] + (angle - start[j]) * blend;
                }
                q
            }))
        }
    }
}

/// What one control period saw and did, for observers of a run (recorders).
#[derive(Debug)]
pub struct Step<'a> {
    /// Time of the sensor reading (s).
    pub time_secs: f64,
    /// The readings.
    pub frame: &'a SensorFrame,
    /// Measured pressure differences (V), as the controller computed them from the readings.
    pub pressure_difference_volts: &'a [f64],
    /// Desired potentiometer readings (V).
    pub q_desired_volts: &'a [f64],
    /// Extension and flexion valve commands sent (V).
    pub ext_volts: &'a [f64],
    /// Flexion valve commands sent (V).
    pub flex_volts: &'a [f64],
    /// A rod presented in this period.
    pub presented: Option<&'a Rod>,
    /// True joint angles (rad), as the simulation has them (what a camera sees).
    pub angles_rad: &'a [f64],
    /// The rod held, if any.
    pub held: Option<&'a Rod>,
}

/// Runs `scenario` on `arm` with the arm's configured PID gains, presenting `object` when the
/// scenario says; `progress` is called with the fraction done after each control period.
pub fn run_scenario(
    arm: &mut PneumaticArm,
    scenario: &Scenario,
    object: Option<Rod>,
    seed: u64,
    progress: impl FnMut(f64),
) -> Result<Trace, SimError> {
    run_scenario_observed(arm, scenario, object, seed, progress, |_| {
        Ok::<(), SimError>(())
    })
}

/// [`run_scenario`] calling `on_step` after each control period's commands are decided; an
/// error from it stops the run.
pub fn run_scenario_observed<E: From<SimError>>(
    arm: &mut PneumaticArm,
    scenario: &Scenario,
    object: Option<Rod>,
    seed: u64,
    progress: impl FnMut(f64),
    on_step: impl FnMut(&Step) -> Result<(), E>,
) -> Result<Trace, E> {
    run_scenario_with(arm, scenario, object, seed, &mut PidOnly, progress, on_step)
}

/// [`run_scenario_observed`] with an inverse model's pressure differences added to the PID's
/// desired ones: computed torque (5.12), DNN computed torque (5.13) or VCT. A model that
/// fails, or answers with the wrong length or a non-finite value, leaves PID alone for that
/// period, counted in [`Trace::feed_forward_fallbacks`].
pub fn run_scenario_with<E: From<SimError>>(
    arm: &mut PneumaticArm,
    scenario: &Scenario,
    object: Option<Rod>,
    seed: u64,
    feed_forward: &mut dyn InverseModel,
    mut progress: impl FnMut(f64),
    mut on_step: impl FnMut(&Step) -> Result<(), E>,
) -> Result<Trace, E> {
    let desired_angles = desired_trajectory(scenario, arm, seed)?;
    let period = arm.control_period_secs();
    let pots = arm.nominal_potentiometers().to_vec();
    let desired = move |t: f64| -> Vec<f64> {
        desired_angles(t)
            .iter()
            .zip(&pots)
            .map(|(angle, pot)| pot.gain * angle + pot.offset)
            .collect()
    };
    let steps = (scenario.duration_secs / period).round() as usize;
    let mut trace = Trace {
        joints: arm.joint_names().to_vec(),
        ..Trace::default()
    };
    let mut control = ControlLoop::new(arm.pid_gains().to_vec(), period, feed_forward);
    let mut object = object;
    for step in 0..steps {
        let t = arm.time();
        let mut presented = None;
        if let (Some(at), Some(_)) = (scenario.present_object_at_secs, &object) {
            if t + 1e-9 >= at {
                if let Some(rod) = object.take() {
                    presented = Some(rod.clone());
                    arm.present(rod);
                }
            }
        }
        let done = control.step(arm, t, &desired).map_err(|e| match e {
            ControlError::Robot(e) => e,
            ControlError::NoPressures => SimError::Command {
                reason: e.to_string(),
            },
        })?;
        let (ext, flex) = done.command.valve_volts().unwrap_or_default();
        on_step(&Step {
            time_secs: t,
            frame: &done.frame,
            pressure_difference_volts: &done.pressure_difference_volts,
            q_desired_volts: &done.q_desired_volts,
            ext_volts: ext,
            flex_volts: flex,
            presented: presented.as_ref(),
            angles_rad: &arm.q,
            held: arm.held(),
        })?;
        trace.time_secs.push(t);
        trace.q_desired_volts.push(done.q_desired_volts);
        trace.q_volts.push(done.frame.positions);
        trace
            .pressure_difference_volts
            .push(done.pressure_difference_volts);
        trace.u_volts.push(done.u_volts);
        trace.angles_rad.push(arm.q.clone());
        let holding = arm.held().is_some();
        if holding && trace.grasp_time_secs.is_none() {
            trace.grasp_time_secs = Some(t);
        }
        trace.holding.push(holding);
        arm.advance()?;
        progress((step + 1) as f64 / steps as f64);
    }
    trace.feed_forward_fallbacks = control.fallbacks();
    Ok(trace)
}

/// One trial's measures among several seeded trials of a scenario.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TrialSummary {
    /// The trial's seed.
    pub seed: u64,
    /// Largest fall of the elbow below its target in the 0.5 s after the grasp (V).
    pub elbow_drop_volts: Option<f64>,
    /// Mean over joints of the RMS tracking error (V).
    pub mean_rms_error_volts: f64,
}

/// Runs `scenario` with `object` on an arm of `config` for each of `seeds`, in parallel: each
/// trial's measures, in the order of `seeds`. An error names the trial's seed.
pub fn run_trials(
    config: &crate::sim::ArmConfig,
    scenario: &Scenario,
    object: Option<&Rod>,
    seeds: &[u64],
) -> Result<Vec<TrialSummary>, super::ExperimentError> {
    use rayon::prelude::*;
    seeds
        .par_iter()
        .map(|&seed| {
            let trial = |error: SimError| super::ExperimentError::Trial { seed, error };
            let mut arm = PneumaticArm::new(config.clone(), seed).map_err(trial)?;
            let trace =
                run_scenario(&mut arm, scenario, object.cloned(), seed, |_| {}).map_err(trial)?;
            Ok(trace.summary(seed))
        })
        .collect()
}

impl Trace {
    /// The trial's measures: the elbow's drop after the grasp (0.5 s) and the mean RMS error.
    pub fn summary(&self, seed: u64) -> TrialSummary {
        TrialSummary {
            seed,
            elbow_drop_volts: self.drop_after_grasp(self.elbow(), 0.5),
            mean_rms_error_volts: self.mean_rms_error(),
        }
    }

    /// Whether every reading and pressure difference is finite.
    pub fn is_finite(&self) -> bool {
        self.q_volts
            .iter()
            .flatten()
            .chain(self.pressure_difference_volts.iter().flatten())
            .all(|v| v.is_finite())
    }

    /// The trace as CSV: time, then per joint the desired and measured readings, the pressure
    /// difference and the command (V), then whether the rod is held.
    pub fn to_csv(&self) -> String {
        use std::fmt::Write as _;
        let mut csv = String::from("time_secs");
        for n in &self.joints {
            let _ = write!(
                csv,
                ",{n}_desired_volts,{n}_volts,{n}_pressure_difference_volts,{n}_u_volts"
            );
        }
        csv.push_str(",holding\n");
        for i in 0..self.time_secs.len() {
            let _ = write!(csv, "{:.3}", self.time_secs[i]);
            for j in 0..self.joints.len() {
                let _ = write!(
                    csv,
                    ",{:.5},{:.5},{:.5},{:.5}",
                    self.q_desired_volts[i][j],
                    self.q_volts[i][j],
                    self.pressure_difference_volts[i][j],
                    self.u_volts[i][j]
                );
            }
            let _ = writeln!(csv, ",{}", u8::from(self.holding[i]));
        }
        csv
    }

    /// Column of joint `j` in a per-row table.
    pub fn column(rows: &[Vec<f64>], j: usize) -> Vec<f64> {
        rows.iter().map(|r| r[j]).collect()
    }

    /// RMS tracking error per joint (V), over rows at or after `from_secs`.
    pub fn rms_error(&self, from_secs: f64) -> Vec<f64> {
        let n = self.joints.len();
        let rows: Vec<usize> = (0..self.time_secs.len())
            .filter(|&i| self.time_secs[i] >= from_secs)
            .collect();
        (0..n)
            .map(|j| {
                let s: f64 = rows
                    .iter()
                    .map(|&i| (self.q_desired_volts[i][j] - self.q_volts[i][j]).powi(2))
                    .sum();
                (s / rows.len().max(1) as f64).sqrt()
            })
            .collect()
    }

    /// The elbow's index (`elbow_flexion`), where the seed measures the arm drop; joint 0 if
    /// the robot has no such joint.
    pub fn elbow(&self) -> usize {
        self.joints
            .iter()
            .position(|j| j == "elbow_flexion")
            .unwrap_or(0)
    }

    /// Mean over joints of the RMS tracking error (V).
    pub fn mean_rms_error(&self) -> f64 {
        let rms = self.rms_error(0.0);
        rms.iter().sum::<f64>() / rms.len().max(1) as f64
    }

    /// Largest fall of joint `j`'s reading below its target in the `window_secs` after the
    /// grasp (V); `None` without a grasp.
    pub fn drop_after_grasp(&self, j: usize, window_secs: f64) -> Option<f64> {
        self.rows_after_grasp(window_secs)?
            .map(|i| self.q_desired_volts[i][j] - self.q_volts[i][j])
            .fold(None, |m: Option<f64>, v| Some(m.map_or(v, |m| m.max(v))))
    }

    /// The rows of the `window_secs` after the grasp, if there was one.
    fn rows_after_grasp(&self, window_secs: f64) -> Option<impl Iterator<Item = usize> + '_> {
        let t0 = self.grasp_time_secs?;
        Some(
            self.time_secs
                .iter()
                .enumerate()
                .filter(move |(_, &t)| t >= t0 && t <= t0 + window_secs)
                .map(|(i, _)| i),
        )
    }

    /// δ of (5.15) for joint `j`: the reading q_t with the largest |q^d − q_t| over the
    /// `window_secs` after the grasp (the seed's dependent measure, with 0.5 s).
    pub fn delta_after_grasp(&self, j: usize, window_secs: f64) -> Option<f64> {
        self.rows_after_grasp(window_secs)?
            .map(|i| {
                let q = self.q_volts[i][j];
                ((self.q_desired_volts[i][j] - q).abs(), q)
            })
            .max_by(|a, b| a.0.total_cmp(&b.0))
            .map(|(_, q)| q)
    }

    /// The tracking error ρ of (5.14): the least over delays s (control periods, up to
    /// `max_delay`) of α·s plus the mean over joints and over t ≥ s of (q_t − q^d_{t−s})²,
    /// from row `from` on. The delay penalty lets a controller lag a little rather than judder.
    pub fn tracking_error(
        &self,
        from: usize,
        alpha: f64,
        max_delay: usize,
    ) -> Option<(f64, usize)> {
        let all: Vec<usize> = (0..self.joints.len()).collect();
        self.tracking_error_of(&all, from, alpha, max_delay)
    }

    /// [`Trace::tracking_error`] over the joints `joints` only (gain tuning's per-joint
    /// objective, seed 5.2.3).
    pub fn tracking_error_of(
        &self,
        joints: &[usize],
        from: usize,
        alpha: f64,
        max_delay: usize,
    ) -> Option<(f64, usize)> {
        let n = self.q_volts.len();
        if joints.is_empty() {
            return None;
        }
        (0..=max_delay)
            .filter(|&s| from + s < n)
            .map(|s| {
                let mut sum = 0.0;
                for t in from + s..n {
                    for &j in joints {
                        let e = self.q_volts[t][j] - self.q_desired_volts[t - s][j];
                        sum += e * e;
                    }
                }
                let mean = sum / ((n - from - s) * joints.len()) as f64;
                (alpha * s as f64 + mean, s)
            })
            .min_by(|a, b| a.0.total_cmp(&b.0))
    }
}

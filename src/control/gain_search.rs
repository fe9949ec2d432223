//! PID gains by grid search (seed 5.2.3): minimise the tracking error ρ of (5.14), with the
//! delay penalty α, joint by joint: each joint's grid is searched with the other joints at
//! their best so far, over seeded trials of one scenario with each training rod. `perceive
//! tune` runs it and writes the tuned arm configuration.

use rayon::prelude::*;
use serde::Serialize;

use super::PidGains;
use crate::sim::scenario::run_scenario_observed;
use crate::sim::{ArmConfig, PneumaticArm, Robot, Rod, Scenario, SimError};

/// What to search.
#[derive(Debug, Clone)]
pub struct GainGrid {
    /// Values of k_p.
    pub kp: Vec<f64>,
    /// Values of k_i.
    pub ki: Vec<f64>,
    /// Values of k_d.
    pub kd: Vec<f64>,
    /// Delay penalty α of (5.14), per control period.
    pub alpha: f64,
    /// Longest delay tried (control periods).
    pub max_delay: usize,
    /// Rows left out at the start of each trial (the arm leaving its rest pose).
    pub skip_rows: usize,
    /// Seed of the first trial; the trial with rod k uses seed + k.
    pub seed: u64,
}

/// One joint's outcome.
#[derive(Debug, Clone, Serialize)]
pub struct JointGains {
    /// Joint.
    pub joint: String,
    /// Gains before the search.
    pub before: PidGains,
    /// Gains chosen.
    pub after: PidGains,
    /// ρ before.
    pub rho_before: f64,
    /// ρ after.
    pub rho_after: f64,
    /// The delay s of (5.14) at the chosen gains (control periods).
    pub delay_after: usize,
}

/// ρ of joint `j` averaged over `rods`; infinity if a trial fails (a blow-up).
fn objective(
    config: &ArmConfig,
    scenario: &Scenario,
    rods: &[Rod],
    j: usize,
    grid: &GainGrid,
) -> (f64, usize) {
    let mut total = 0.0;
    let mut delay = 0;
    for (k, r) in rods.iter().enumerate() {
        let seed = grid.seed + k as u64;
        let Ok(mut arm) = PneumaticArm::new(config.clone(), seed) else {
            return (f64::INFINITY, 0);
        };
        let trace = run_scenario_observed(
            &mut arm,
            scenario,
            Some(r.clone()),
            seed,
            |_| {},
            |_| Ok::<(), SimError>(()),
        );
        let rho = trace
            .ok()
            .and_then(|t| t.tracking_error_of(&[j], grid.skip_rows, grid.alpha, grid.max_delay));
        match rho {
            Some((rho, s)) if rho.is_finite() => {
                total += rho;
                delay = delay.max(s);
            }
            _ => return (f64::INFINITY, 0),
        }
    }
    (total / rods.len() as f64, delay)
}

/// Searches `grid` joint by joint from `config`'s gains; returns the tuned configuration and
/// each joint's outcome. `progress` is called once per grid point tried.
pub fn search_gains(
    config: &ArmConfig,
    scenario: &Scenario,
    rods: &[Rod],
    grid: &GainGrid,
    progress: &(dyn Fn() + Sync),
) -> Result<(ArmConfig, Vec<JointGains>), SimError> {
    let bad = |reason: String| SimError::Config {
        what: "gain grid".into(),
        reason,
    };
    for (name, values) in [("kp", &grid.kp), ("ki", &grid.ki), ("kd", &grid.kd)] {
        if values.is_empty() || values.iter().any(|v| !(v.is_finite() && *v >= 0.0)) {
            return Err(bad(format!(
                "{name} {values:?} needs finite values of at least 0"
            )));
        }
    }
    if rods.is_empty() || !(grid.alpha.is_finite() && grid.alpha >= 0.0) {
        return Err(bad("needs rods and a finite α of at least 0".into()));
    }
    let mut config = config.clone();
    let names = PneumaticArm::new(config.clone(), 0)?.joint_names().to_vec();
    let mut points = Vec::new();
    for &kp in &grid.kp {
        for &ki in &grid.ki {
            for &kd in &grid.kd {
                points.push((kp, ki, kd));
            }
        }
    }
    let mut results = Vec::new();
    for (j, name) in names.iter().enumerate() {
        let entry = config
            .joint
            .iter()
            .position(|c| &c.name == name)
            .ok_or_else(|| bad(format!("joint {name:?} has no [[joint]] entry")))?;
        let before = config.joint[entry].pid;
        let (rho_before, delay_before) = objective(&config, scenario, rods, j, grid);
        let scored: Vec<((f64, usize), PidGains)> = points
            .par_iter()
            .map(|&(kp, ki, kd)| {
                let gains = PidGains {
                    kp,
                    ki,
                    kd,
                    ..before
                };
                let mut trial = config.clone();
                trial.joint[entry].pid = gains;
                let score = objective(&trial, scenario, rods, j, grid);
                progress();
                (score, gains)
            })
            .collect();
        // The best grid point; the current gains stay when nothing on the grid beats them.
        let mut best = ((rho_before, delay_before), before);
        for (score, gains) in scored {
            if score.0 < best.0 .0 {
                best = (score, gains);
            }
        }
        config.joint[entry].pid = best.1;
        results.push(JointGains {
            joint: name.clone(),
            before,
            after: best.1,
            rho_before,
            rho_after: best.0 .0,
            delay_after: best.0 .1,
        });
    }
    Ok((config, results))
}

//! Calibrating the simulated arm's physics to the seed's real arm on PID-only figures (seed
//! Tables 5.4 and 5.6-5.8): for each candidate physics (the pneumatic lines' length, the
//! supply pressure and the valves' flow area, each within physically plausible bounds), the seed's gain procedure
//! ([`super::gain_search::adaptive_search`]) tunes the PID, and PID alone is measured as the
//! experiments measure it: δ of (5.15) with rods 3 and 4 and the decoy on the Mounoud & Bower
//! trial, ρ of (5.14) holding rod 4 along the free trajectory. The candidate whose figures lie
//! nearest the seed's (the largest relative error over the four, smallest) is chosen; no
//! learned controller takes part.

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::gain_search::{adaptive_search, AdaptiveSettings};
use super::scenario::{run_scenario, Scenario, Trace};
use super::ExperimentError;
use crate::objects::{rod, Rod};
use crate::robot::Robot;
use crate::sim::{ArmConfig, PneumaticArm};

/// PID's figures, ours or the seed's.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PidFigures {
    /// δ with rod 3 (V; seed Table 5.6: 0.82).
    pub delta_rod_3: f64,
    /// δ with rod 4 (V; Table 5.7: 0.70).
    pub delta_rod_4: f64,
    /// δ with the decoy (V; Table 5.8: 1.30).
    pub delta_decoy: f64,
    /// ρ holding rod 4 (V²; Table 5.4: 0.066).
    pub rho: f64,
}

impl PidFigures {
    /// The seed's real-arm figures.
    pub const SEED: PidFigures = PidFigures {
        delta_rod_3: 0.82,
        delta_rod_4: 0.70,
        delta_decoy: 1.30,
        rho: 0.066,
    };

    /// The figures in order, with their names.
    pub fn named(&self) -> [(&'static str, f64); 4] {
        [
            ("δ rod 3", self.delta_rod_3),
            ("δ rod 4", self.delta_rod_4),
            ("δ decoy", self.delta_decoy),
            ("ρ", self.rho),
        ]
    }

    /// The largest of the four relative errors against `reference`.
    pub fn max_relative_error(&self, reference: &PidFigures) -> f64 {
        self.named()
            .iter()
            .zip(reference.named())
            .map(|((_, a), (_, b))| ((a - b) / b).abs())
            .fold(0.0, f64::max)
    }
}

/// One candidate physics.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Candidate {
    /// Line tubing per chamber beyond what the dead volumes hold (m).
    pub extra_line_m: f64,
    /// Supply pressure, gauge (Pa).
    pub supply_gauge_pa: f64,
    /// Effective area of every valve's fully open port (m², discharge coefficient included;
    /// PARAMETERS.md §2: 0.72 mm² for a small solenoid valve to 2.0 mm² for an MPYE-M5).
    pub valve_area_m2: f64,
}

/// What a calibration runs.
#[derive(Debug, Clone)]
pub struct CalibrationSettings {
    /// The candidates.
    pub candidates: Vec<Candidate>,
    /// Inner diameter of the extra tubing (m).
    pub inner_diameter_m: f64,
    /// The gain procedure.
    pub gains: AdaptiveSettings,
    /// The Mounoud & Bower trial (tuning and δ).
    pub grasp_scenario: Scenario,
    /// The free-holding trajectory (ρ).
    pub tracking_scenario: Scenario,
    /// Trials per rod for δ.
    pub trials: usize,
    /// Trials for ρ.
    pub tracking_trials: usize,
    /// Seed of the first trial.
    pub seed: u64,
}

/// One candidate's outcome.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CandidateResult {
    /// The physics.
    pub candidate: Candidate,
    /// Joints whose gain search ended at an interior minimum, of all.
    pub interior_joints: (usize, usize),
    /// PID's figures at the tuned gains; `None` when a trial blew up.
    pub figures: Option<PidFigures>,
    /// Their largest relative error against the seed's (infinite, written as null, without
    /// figures).
    pub max_relative_error: Option<f64>,
}

/// The candidate arm: `base` with the candidate's lines and supply.
pub fn candidate_config(base: &ArmConfig, c: &Candidate, inner_diameter_m: f64) -> ArmConfig {
    let mut config = base.clone();
    config.lines.extra_length_m = c.extra_line_m;
    config.lines.inner_diameter_m = inner_diameter_m;
    config.lines.transport_delay = true;
    config.supply.supply_pa = config.supply.atmosphere_pa + c.supply_gauge_pa;
    for j in &mut config.joint {
        j.actuator.valve.max_area_m2 = c.valve_area_m2;
    }
    config
}

fn traces(
    config: &ArmConfig,
    scenario: &Scenario,
    object: &Rod,
    seeds: impl IntoParallelIterator<Item = u64>,
) -> Option<Vec<Trace>> {
    seeds
        .into_par_iter()
        .map(|seed| {
            let mut arm = PneumaticArm::new(config.clone(), seed).ok()?;
            run_scenario(&mut arm, scenario, Some(object.clone()), seed, |_| {}).ok()
        })
        .collect()
}

fn mean(values: &[f64]) -> Option<f64> {
    (!values.is_empty()).then(|| values.iter().sum::<f64>() / values.len() as f64)
}

/// PID's figures on `config` (its own gains), measured as the suite measures them; `None` when
/// a trial blows up or a rod is not grasped.
pub fn pid_figures(config: &ArmConfig, settings: &CalibrationSettings) -> Option<PidFigures> {
    let s0 = settings.seed;
    let delta = |label: &str| -> Option<f64> {
        let r = rod(label)?;
        let seeds = s0..s0 + settings.trials as u64;
        let ts = traces(config, &settings.grasp_scenario, &r, seeds)?;
        let values: Option<Vec<f64>> = ts
            .iter()
            .map(|t| t.delta_after_grasp(t.elbow(), 0.5))
            .collect();
        mean(&values?)
    };
    let rho = {
        let r = rod("4")?;
        let arm = PneumaticArm::new(config.clone(), 0).ok()?;
        let hand = arm.hand_joint();
        let joints: Vec<usize> = (0..arm.joint_names().len())
            .filter(|&j| j != hand)
            .collect();
        let seeds = s0..s0 + settings.tracking_trials as u64;
        let ts = traces(config, &settings.tracking_scenario, &r, seeds)?;
        let values: Option<Vec<f64>> = ts
            .iter()
            .map(|t| {
                t.tracking_error_of(&joints, 300, 0.01, 50)
                    .map(|(rho, _)| rho)
            })
            .collect();
        mean(&values?)?
    };
    Some(PidFigures {
        delta_rod_3: delta("3")?,
        delta_rod_4: delta("4")?,
        delta_decoy: delta("decoy")?,
        rho,
    })
}

/// Runs every candidate of `settings` on `base`: the gain procedure with rods 1-3, then PID's
/// figures; `progress` is called with each candidate's result.
pub fn calibrate(
    base: &ArmConfig,
    settings: &CalibrationSettings,
    progress: &(dyn Fn(&CandidateResult) + Sync),
) -> Result<Vec<CandidateResult>, ExperimentError> {
    let rods: Vec<Rod> = ["1", "2", "3"].iter().filter_map(|r| rod(r)).collect();
    let mut out = Vec::new();
    for c in &settings.candidates {
        let config = candidate_config(base, c, settings.inner_diameter_m);
        config.validate()?;
        let (tuned, joints) = adaptive_search(
            &config,
            &settings.grasp_scenario,
            &rods,
            &settings.gains,
            &|| {},
        )?;
        let figures = pid_figures(&tuned, settings);
        let result = CandidateResult {
            candidate: *c,
            interior_joints: (joints.iter().filter(|j| j.interior).count(), joints.len()),
            max_relative_error: figures.map(|f| f.max_relative_error(&PidFigures::SEED)),
            figures,
        };
        progress(&result);
        out.push(result);
    }
    Ok(out)
}

/// The index of the candidate nearest the seed's figures, if any has figures.
pub fn nearest(results: &[CandidateResult]) -> Option<usize> {
    results
        .iter()
        .enumerate()
        .filter_map(|(i, r)| Some((i, r.max_relative_error?)))
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(i, _)| i)
}

//! The sensitivity analysis of seed 4.4.5 (Figure 4.12): Simulation I repeated with Gaussian noise
//! on one signal at a time (the measured joint accelerations, the measured torques, or the seen
//! geometry), over noise levels and seeds, in parallel.
//!
//! Levels are noise-to-signal power ratios: for accelerations and torques the signal power is the
//! mean square of that signal over a noiseless run of Simulation I; for geometry a level `ρ` is a
//! relative error of standard deviation `√ρ` on each semi-axis. The learning index adds the
//! reduction of the displacement from the first training rod to the last and the increase from the
//! last to the decoy, divided by the same sum without noise and clipped to [0, 1].

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::arm::{GeometryScope, SensorNoise};
use super::experiments::{Lab, Sequence, Simulation1};
use super::AffordanceError;
use crate::shard::Shard;

/// The signal that gets the noise.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum NoisySignal {
    /// Measured joint accelerations (they enter `K_t`, 4.6).
    Acceleration,
    /// Measured joint torques.
    Torque,
    /// Seen semi-axes of the object, in the internal model and the regression alike.
    Geometry,
    /// Seen semi-axes, in the density regression only (the internal model's are exact).
    GeometryInEstimator,
}

/// The signals the analysis perturbs, one curve each.
pub const SIGNALS: [NoisySignal; 4] = [
    NoisySignal::Acceleration,
    NoisySignal::Torque,
    NoisySignal::Geometry,
    NoisySignal::GeometryInEstimator,
];

/// Levels and seeds of the analysis.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Sensitivity {
    /// Noise-to-signal power ratios.
    pub levels: Vec<f64>,
    /// Repetitions per level, each with its own seed.
    pub seeds: usize,
}

impl Default for Sensitivity {
    fn default() -> Self {
        Self {
            levels: vec![
                0.0, 0.001, 0.003, 0.01, 0.03, 0.1, 0.3, 0.5, 1.0, 2.0, 5.0, 10.0,
            ],
            seeds: 8,
        }
    }
}

/// One signal's curve.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct IndexCurve {
    /// The noisy signal.
    pub signal: NoisySignal,
    /// Noise standard deviation at each level (rad/s², N·m, or relative).
    pub noise_sd: Vec<f64>,
    /// Learning index per level and seed.
    pub index: Vec<Vec<f64>>,
    /// Mean index per level.
    pub mean: Vec<f64>,
    /// Standard deviation of the index per level.
    pub sd: Vec<f64>,
}

/// The analysis' results.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SensitivityResult {
    /// Noise-to-signal power ratios.
    pub levels: Vec<f64>,
    /// RMS joint acceleration of the noiseless run (rad/s²).
    pub acceleration_rms: f64,
    /// RMS joint torque of the noiseless run (N·m).
    pub torque_rms: f64,
    /// The noiseless run's raw learning evidence (m).
    pub reference_evidence: f64,
    /// One curve per signal.
    pub curves: Vec<IndexCurve>,
}

/// The raw learning evidence of a Simulation I sequence (m): `(|d₁| − |d_K|) + (|d_decoy| − |d_K|)`.
pub fn learning_evidence(sequence: &Sequence) -> f64 {
    let d: Vec<f64> = sequence
        .trials
        .iter()
        .map(|t| t.displacement.abs())
        .collect();
    match d.as_slice() {
        [first, .., last, decoy] => (first - last) + (decoy - last),
        _ => 0.0,
    }
}

/// The `format` of the sweep's part files ([`crate::shard`]).
pub const PART_FORMAT: &str = "perceive affordance sensitivity part 1";

/// What one shard of the analysis found: the noiseless reference (every shard runs it) and the
/// learning index of its runs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensitivityPart {
    /// The analysis' levels and seeds.
    pub sensitivity: Sensitivity,
    /// The seed of its runs.
    pub seed: u64,
    /// RMS joint acceleration of the noiseless run (rad/s²).
    pub acceleration_rms: f64,
    /// RMS joint torque of the noiseless run (N·m).
    pub torque_rms: f64,
    /// The noiseless run's raw learning evidence (m).
    pub reference_evidence: f64,
    /// (run number, learning index) of this shard's runs; run `(s·L + l)·S + k` is signal s at
    /// level l with seed k.
    pub indices: Vec<(usize, f64)>,
}

/// The noise of `signal` at power ratio `level` for signals of these RMS values.
fn noise_for(
    signal: NoisySignal,
    level: f64,
    acceleration_rms: f64,
    torque_rms: f64,
) -> SensorNoise {
    let mut n = SensorNoise::none();
    match signal {
        NoisySignal::Acceleration => n.acceleration = level.sqrt() * acceleration_rms,
        NoisySignal::Torque => n.torque = level.sqrt() * torque_rms,
        NoisySignal::Geometry => n.geometry = level.sqrt(),
        NoisySignal::GeometryInEstimator => {
            n.geometry = level.sqrt();
            n.geometry_scope = GeometryScope::Estimator;
        }
    }
    n
}

impl Sensitivity {
    /// Number of Simulation I runs [`Sensitivity::run`] makes besides the noiseless one.
    pub fn runs(&self) -> usize {
        SIGNALS.len() * self.levels.len() * self.seeds
    }

    /// Runs the analysis on `sim` with `lab`'s arm; `seed` seeds every run; `tick` is called
    /// after each run (from worker threads).
    pub fn run(
        &self,
        lab: &Lab,
        sim: &Simulation1,
        seed: u64,
        tick: &(dyn Fn() + Sync),
    ) -> Result<SensitivityResult, AffordanceError> {
        let part = self.run_shard(lab, sim, seed, Shard::WHOLE, tick)?;
        assemble(&[("the analysis".into(), Shard::WHOLE, part)])
    }

    /// Runs the noiseless reference and the runs `shard` takes (of [`Sensitivity::runs`],
    /// numbered as in [`SensitivityPart::indices`]); each run keeps its own seed, so the parts
    /// of all shards hold exactly the runs of one whole analysis.
    pub fn run_shard(
        &self,
        lab: &Lab,
        sim: &Simulation1,
        seed: u64,
        shard: Shard,
        tick: &(dyn Fn() + Sync),
    ) -> Result<SensitivityPart, AffordanceError> {
        if self.seeds == 0 || self.levels.is_empty() {
            return Err(AffordanceError::config(
                "sensitivity",
                "needs at least one level and one seed",
            ));
        }
        if let Some(l) = self.levels.iter().find(|l| !(l.is_finite() && **l >= 0.0)) {
            return Err(AffordanceError::config(
                "sensitivity.levels",
                format!("{l} must be ≥ 0"),
            ));
        }
        let quiet = Lab {
            noise: SensorNoise::none(),
            ..lab.clone()
        };
        let reference = sim.run(&quiet, &mut ChaCha8Rng::seed_from_u64(seed))?;
        let reference_evidence = learning_evidence(&reference);
        if reference_evidence <= 0.0 {
            return Err(AffordanceError::config(
                "sim1",
                format!(
                    "the noiseless run shows no learning (evidence {reference_evidence:.4} m); the index needs it"
                ),
            ));
        }
        let rms = |f: fn(&super::experiments::TrialOutcome) -> f64| {
            let n = reference.trials.len().max(1) as f64;
            (reference.trials.iter().map(|t| f(t).powi(2)).sum::<f64>() / n).sqrt()
        };
        let acceleration_rms = rms(|t| t.acceleration_rms);
        let torque_rms = rms(|t| t.torque_rms);
        let jobs: Vec<(usize, (usize, usize, usize))> = (0..SIGNALS.len())
            .flat_map(|s| {
                (0..self.levels.len()).flat_map(move |l| (0..self.seeds).map(move |k| (s, l, k)))
            })
            .enumerate()
            .filter(|(n, _)| shard.takes(*n))
            .collect();
        let indices = jobs
            .par_iter()
            .map(|&(n, (s, l, k))| {
                let lab = Lab {
                    noise: noise_for(SIGNALS[s], self.levels[l], acceleration_rms, torque_rms),
                    ..quiet.clone()
                };
                let job_seed = seed
                    .wrapping_mul(1_000_003)
                    .wrapping_add((s * 10_007 + l * 101 + k) as u64);
                let run = sim
                    .run(&lab, &mut ChaCha8Rng::seed_from_u64(job_seed))
                    .map_err(|e| {
                        AffordanceError::config(
                            format!(
                                "sensitivity ({:?} noise at level {}, seed {k})",
                                SIGNALS[s], self.levels[l]
                            ),
                            e.to_string(),
                        )
                    })?;
                tick();
                Ok((
                    n,
                    (learning_evidence(&run) / reference_evidence).clamp(0.0, 1.0),
                ))
            })
            .collect::<Result<Vec<(usize, f64)>, AffordanceError>>()?;
        Ok(SensitivityPart {
            sensitivity: self.clone(),
            seed,
            acceleration_rms,
            torque_rms,
            reference_evidence,
            indices,
        })
    }
}

/// The analysis' curves from the parts of every shard of one run (one part for a whole run),
/// each with the name it was read from. Parts of different analyses, a missing or repeated
/// shard and a run missing or made twice are errors naming the part.
pub fn assemble(
    parts: &[(String, Shard, SensitivityPart)],
) -> Result<SensitivityResult, AffordanceError> {
    let bad = |reason: String| AffordanceError::config("sensitivity parts", reason);
    crate::shard::check_complete(parts.iter().map(|(name, shard, _)| (name.as_str(), *shard)))
        .map_err(|e| bad(e.to_string()))?;
    let (first_name, _, first) = parts
        .first()
        .ok_or_else(|| bad("no parts to merge".into()))?;
    let levels = first.sensitivity.levels.clone();
    let seeds = first.sensitivity.seeds;
    // Every run is in exactly one part, so the parts' runs bound what is allocated: a part that
    // declares more runs than all the parts carry is refused before anything is allocated.
    let carried: usize = parts.iter().map(|(_, _, part)| part.indices.len()).sum();
    let declared = SIGNALS
        .len()
        .checked_mul(levels.len())
        .and_then(|n| n.checked_mul(seeds));
    if declared != Some(carried) {
        return Err(bad(format!(
            "{first_name} declares {} levels × {seeds} seeds × {} signals of runs, but the parts \
             carry {carried} runs",
            levels.len(),
            SIGNALS.len()
        )));
    }
    let mut indices = vec![None; carried];
    for (name, _, part) in parts {
        let same = part.sensitivity == first.sensitivity
            && part.seed == first.seed
            && part.acceleration_rms == first.acceleration_rms
            && part.torque_rms == first.torque_rms
            && part.reference_evidence == first.reference_evidence;
        if !same {
            return Err(bad(format!(
                "{name} is a part of another analysis than {first_name} (its levels, seeds, seed \
                 or arm differ)"
            )));
        }
        for &(n, index) in &part.indices {
            let slot = indices
                .get_mut(n)
                .ok_or_else(|| bad(format!("{name}: run {n} is out of range")))?;
            if slot.is_some() || !(0.0..=1.0).contains(&index) {
                return Err(bad(format!(
                    "{name}: run {n} appears twice or has an index {index} outside [0, 1]"
                )));
            }
            *slot = Some(index);
        }
    }
    let indices: Vec<f64> = indices
        .iter()
        .enumerate()
        .map(|(n, v)| v.ok_or_else(|| bad(format!("run {n} is in none of the parts"))))
        .collect::<Result<_, _>>()?;
    let mut curves = Vec::with_capacity(SIGNALS.len());
    for (s, &signal) in SIGNALS.iter().enumerate() {
        let index: Vec<Vec<f64>> = (0..levels.len())
            .map(|l| {
                let base = (s * levels.len() + l) * seeds;
                indices[base..base + seeds].to_vec()
            })
            .collect();
        let (mean, sd) = index
            .iter()
            .map(|v| crate::metrics::mean_sd(v).unwrap_or((0.0, 0.0)))
            .unzip();
        let noise_sd = levels
            .iter()
            .map(|&l| {
                let n = noise_for(signal, l, first.acceleration_rms, first.torque_rms);
                n.acceleration + n.torque + n.geometry
            })
            .collect();
        curves.push(IndexCurve {
            signal,
            noise_sd,
            index,
            mean,
            sd,
        });
    }
    Ok(SensitivityResult {
        levels,
        acceleration_rms: first.acceleration_rms,
        torque_rms: first.torque_rms,
        reference_evidence: first.reference_evidence,
        curves,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Found by the sensitivity_part fuzz target: a 274-byte part declaring 888,888,888,882
    /// seeds made `assemble` allocate a slot for every declared run (an abort).
    #[test]
    fn a_part_declaring_more_runs_than_it_carries_is_refused_before_allocating() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("part.json");
        std::fs::write(
            &path,
            include_bytes!(
                "../../fuzz/corpus/sensitivity_part/regression_huge_declared_seeds.json"
            ),
        )
        .unwrap();
        let (shard, part) = crate::shard::read_part::<SensitivityPart>(&path, PART_FORMAT).unwrap();
        let e = assemble(&[("part.json".into(), shard, part)])
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("part.json declares 2 levels × 888888888882 seeds")
                && e.contains("carry 1 runs"),
            "{e}"
        );
    }
}

//! The proprioceptive density estimate of seed 4.3.1 as a run: the arm holds a two-material
//! object in its hand and moves it along random excitation trajectories; after each trial the
//! density belief is updated by Bayesian linear regression (4.19). `perceive identify`
//! reports it.

use nalgebra::{DVector, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::ExperimentError;
use crate::dynamics::density::{simulate_holding_trial, ExcitationTrajectory};
use crate::dynamics::{CompositeObject, DensityBelief, DynamicsError, Model, Part, Transform};

/// The materials of [`hammer`], in order.
pub const MATERIALS: [&str; 2] = ["wood (brown)", "steel (grey)"];
/// Their true densities (kg/m³).
pub const TRUE_DENSITIES: [f64; 2] = [600.0, 7850.0];
/// The prior's mean (kg/m³).
pub const PRIOR_MEAN: [f64; 2] = [1000.0, 1000.0];
/// The prior's standard deviation (kg/m³).
pub const PRIOR_SD: [f64; 2] = [3000.0, 3000.0];

/// A hammer-like object: a wooden handle ellipsoid and a steel head, hanging below the hand.
pub fn hammer() -> Result<CompositeObject, DynamicsError> {
    CompositeObject::new(
        vec![
            Part::ellipsoid(
                Vector3::new(0.0, 0.0, -0.06),
                Vector3::new(0.015, 0.015, 0.08),
                0,
            ),
            Part::ellipsoid(
                Vector3::new(0.0, 0.0, -0.16),
                Vector3::new(0.05, 0.02, 0.02),
                1,
            ),
        ],
        2,
    )
}

/// The run's settings.
#[derive(Debug, Clone, Copy)]
pub struct IdentifySettings {
    /// The body (joint index) that holds the object.
    pub hand: usize,
    /// Trials.
    pub trials: usize,
    /// Length of each trial (s), sampled at 100 Hz.
    pub seconds: f64,
    /// Standard deviation of the torque noise (N·m).
    pub noise: f64,
    /// Observation precision η of (4.19) (1/(N·m)²).
    pub eta: f64,
    /// Seed of the trajectories and the noise.
    pub seed: u64,
}

/// The belief (mean, standard deviations) before any trial and after each.
pub type BeliefRow = (DVector<f64>, DVector<f64>);

/// Runs the trials on `model` and returns the belief before them and after each.
pub fn identify_densities(
    model: &Model,
    settings: &IdentifySettings,
) -> Result<Vec<BeliefRow>, ExperimentError> {
    let trial_error = |what: &str, trial: usize, e: DynamicsError| {
        ExperimentError::Identify(format!("{what} {}: {e}", trial + 1))
    };
    // The object hangs from the grasp point, 0.0945 m below the wrist along the hand.
    let grasp = Transform {
        rotation: nalgebra::Matrix3::identity(),
        translation: Vector3::new(0.0, 0.0, -0.0945),
    };
    let object = hammer()
        .map_err(|e| ExperimentError::Identify(e.to_string()))?
        .placed(&grasp);
    let mut belief = DensityBelief::independent(&PRIOR_MEAN, &PRIOR_SD)
        .map_err(|e| ExperimentError::Identify(e.to_string()))?;
    let mut rng = ChaCha8Rng::seed_from_u64(settings.seed);
    let mut rows = vec![(belief.mean.clone(), belief.std_devs())];
    for trial in 0..settings.trials {
        let trajectory = ExcitationTrajectory::random(model, 0.5, &mut rng);
        let data = simulate_holding_trial(
            model,
            settings.hand,
            &object,
            &TRUE_DENSITIES,
            &trajectory,
            settings.seconds,
            100.0,
            settings.noise,
            &mut rng,
        )
        .map_err(|e| trial_error("simulating trial", trial, e))?;
        belief
            .update(&data.design, &data.object_torques, settings.eta)
            .map_err(|e| trial_error("updating the belief after trial", trial, e))?;
        tracing::info!(trial = trial + 1, mean = ?belief.mean.as_slice(), "belief updated");
        rows.push((belief.mean.clone(), belief.std_devs()));
    }
    Ok(rows)
}

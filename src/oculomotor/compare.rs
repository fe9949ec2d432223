//! The comparison of Figure 3.4: infomax against two earlier accounts of saccades on the same
//! plant, each with its free parameters fitted by the same pattern search, scored by
//! leave-one-amplitude-out cross-validation (fit on every amplitude but one, predict the one left
//! out) on the velocity RSE.
//!
//! - **Minimum endpoint variance** (Harris & Wolpert 1998): the drive carries signal-dependent
//!   noise `σ = k|u|`; the plan minimises the expected squared error `E[(θ − A)² + w_v θ̇²]` over
//!   the post-saccadic fixation, with no effort term: the variance that large drives cause is the
//!   only brake. Solved by iLQG with the noise as a control-dependent term. Fitted: `k`, `w_v`.
//! - **Internal model**: deterministic optimal feedback control through a forward model of the
//!   plant, trading effort `r u²` against the same accuracy over the fixation (the quadratic
//!   saccade, [`SaccadeLq`]). Fitted: `r`, `w_v`.
//! - **Infomax** (3.8): β, γ, Q and the SNR, as [`super::fit`].
//!
//! Every model moves for the same segment `T = 2.2 ms/° · A + 21 ms` and holds for the same
//! fixation.

use super::OculomotorError;
use rayon::prelude::*;
use serde::Serialize;

use super::fit::{model_velocity, pattern_search, published_duration, velocity_rse, FitSettings};
use super::infomax::InfomaxParams;
use super::plant::{EyePlant, SaccadeLq};
use super::recordings::Trial;
use crate::ilqg::{solve, CostDerivatives, NoiseTerm, Problem};
use nalgebra::{DMatrix, DVector};

/// The three models.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SaccadeModel {
    /// Infomax (3.8).
    Infomax,
    /// Harris & Wolpert's minimum endpoint variance.
    MinimumVariance,
    /// Deterministic optimal control through an internal model of the plant.
    InternalModel,
}

impl SaccadeModel {
    /// All three, in report order.
    pub const ALL: [SaccadeModel; 3] = [
        SaccadeModel::Infomax,
        SaccadeModel::MinimumVariance,
        SaccadeModel::InternalModel,
    ];

    /// The model's starting parameters (natural logs).
    pub fn start(&self, base: &InfomaxParams) -> Vec<f64> {
        match self {
            SaccadeModel::Infomax => {
                vec![base.beta.ln(), base.gamma.ln(), base.q.ln(), base.snr.ln()]
            }
            // k = 0.01 per unit drive, w_v = 1e-4 s²
            SaccadeModel::MinimumVariance => vec![0.01f64.ln(), 1e-4f64.ln()],
            // r = 1e-3 (per unit drive², against deg² of error), w_v = 1e-4 s²
            SaccadeModel::InternalModel => vec![1e-3f64.ln(), 1e-4f64.ln()],
        }
    }

    /// Names of the fitted parameters.
    pub fn parameter_names(&self) -> &'static [&'static str] {
        match self {
            SaccadeModel::Infomax => &["beta", "gamma", "q", "snr"],
            SaccadeModel::MinimumVariance => &["k", "w_v"],
            SaccadeModel::InternalModel => &["r", "w_v"],
        }
    }
}

/// Harris & Wolpert's problem: [`SaccadeLq`]'s accuracy cost with signal-dependent drive noise.
struct MinimumVariance {
    lq: SaccadeLq,
    k: f64,
    dt: f64,
}

impl Problem for MinimumVariance {
    fn state_dim(&self) -> usize {
        2
    }
    fn control_dim(&self) -> usize {
        1
    }
    fn horizon(&self) -> usize {
        self.lq.horizon()
    }
    fn dynamics(&self, t: usize, x: &DVector<f64>, u: &DVector<f64>) -> DVector<f64> {
        self.lq.dynamics(t, x, u)
    }
    fn dynamics_jacobians(
        &self,
        t: usize,
        x: &DVector<f64>,
        u: &DVector<f64>,
    ) -> (DMatrix<f64>, DMatrix<f64>) {
        self.lq.dynamics_jacobians(t, x, u)
    }
    fn cost(&self, t: usize, x: &DVector<f64>, u: &DVector<f64>) -> f64 {
        self.lq.cost(t, x, u)
    }
    fn final_cost(&self, x: &DVector<f64>) -> f64 {
        self.lq.final_cost(x)
    }
    fn cost_derivatives(&self, t: usize, x: &DVector<f64>, u: &DVector<f64>) -> CostDerivatives {
        self.lq.cost_derivatives(t, x, u)
    }
    fn final_cost_derivatives(&self, x: &DVector<f64>) -> (DVector<f64>, DMatrix<f64>) {
        self.lq.final_cost_derivatives(x)
    }
    fn noise(&self, _t: usize, _x: &DVector<f64>, u: &DVector<f64>) -> Vec<NoiseTerm> {
        // σ dB = k u B dB over a step: the discrete column (dt B) k u / √dt
        let column = self.lq.input_matrix().column(0) * (self.k / self.dt.sqrt());
        vec![NoiseTerm {
            c: &column * u[0],
            cx: DMatrix::zeros(2, 2),
            cu: DMatrix::from_column_slice(2, 1, column.as_slice()),
        }]
    }
}

/// The velocity profile (°/s, every `dt` s) of `model` with parameters `logs` for a saccade of
/// `amplitude` degrees, or `None` when its solve fails.
pub fn predict(
    model: SaccadeModel,
    logs: &[f64],
    base: &InfomaxParams,
    amplitude: f64,
    settings: &FitSettings,
) -> Option<(Vec<f64>, f64)> {
    let amplitude = amplitude.abs();
    if model == SaccadeModel::Infomax {
        let params = InfomaxParams {
            beta: logs[0].exp(),
            gamma: logs[1].exp(),
            q: logs[2].exp(),
            snr: logs[3].exp(),
            ..base.clone()
        };
        return model_velocity(&params, amplitude, settings);
    }
    let dt = 1e-3;
    let segment = (published_duration(amplitude) / dt).round() as usize;
    let steps = segment + (settings.fixation / dt).round() as usize;
    let (first, second) = (logs[0].exp(), logs[1].exp());
    let plant = EyePlant::default();
    let x0 = DVector::zeros(2);
    let u0 = vec![DVector::zeros(1); steps];
    let solution = match model {
        SaccadeModel::MinimumVariance => {
            let problem = MinimumVariance {
                lq: SaccadeLq::new(
                    &plant, dt, steps, amplitude, 1e-12, 1.0, second, segment, 1.0,
                ),
                k: first,
                dt,
            };
            solve(&problem, &x0, &u0, &settings.solver()).ok()?
        }
        _ => {
            let problem = SaccadeLq::new(
                &plant, dt, steps, amplitude, first, 1.0, second, segment, 1.0,
            );
            solve(&problem, &x0, &u0, &settings.solver()).ok()?
        }
    };
    Some((solution.states.iter().map(|x| x[1]).collect(), dt))
}

/// Summed velocity RSE of `model` at `logs` over `trials` (infinite where a solve fails).
fn error(
    model: SaccadeModel,
    logs: &[f64],
    base: &InfomaxParams,
    trials: &[&Trial],
    settings: &FitSettings,
) -> f64 {
    trials
        .par_iter()
        .map(
            |t| match predict(model, logs, base, t.amplitude(), settings) {
                Some((v, dt)) => velocity_rse(&v, dt, t),
                None => f64::INFINITY,
            },
        )
        .sum()
}

/// One model's result on one held-out amplitude.
#[derive(Debug, Clone, Serialize)]
pub struct HeldOut {
    /// The model.
    pub model: SaccadeModel,
    /// Parameters fitted on the other trials (natural values, in `parameter_names` order).
    pub parameters: Vec<f64>,
    /// Training error after the fit (summed RSE, °/s).
    pub training_error: f64,
    /// RSE on the held-out trial (°/s).
    pub rse: f64,
    /// The predicted velocity profile of the held-out trial (°/s, 1 ms steps).
    pub velocity: Vec<f64>,
}

/// One fold.
#[derive(Debug, Clone, Serialize)]
pub struct Fold {
    /// The held-out trial.
    pub trial: String,
    /// Its amplitude (°).
    pub amplitude: f64,
    /// Each model's result.
    pub models: Vec<HeldOut>,
}

/// A model's cross-validated error.
#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    /// The model.
    pub model: SaccadeModel,
    /// Mean held-out RSE (°/s).
    pub mean: f64,
    /// Its standard error.
    pub sem: f64,
    /// Paired t-test of infomax − this model over the folds (None for infomax itself).
    pub against_infomax: Option<crate::metrics::TTest>,
}

/// The comparison's results.
#[derive(Debug, Clone, Serialize)]
pub struct CrossValidation {
    /// One fold per trial.
    pub folds: Vec<Fold>,
    /// One summary per model.
    pub summaries: Vec<Summary>,
}

/// The number of fits [`cross_validate`] makes (one per fold and model).
pub fn jobs(trials: usize) -> usize {
    trials * SaccadeModel::ALL.len()
}

/// Leave-one-amplitude-out cross-validation of the three models on `trials` (at least three);
/// `tick` is called after each fold's fit of each model (from worker threads).
pub fn cross_validate(
    trials: &[Trial],
    base: &InfomaxParams,
    settings: &FitSettings,
    tick: &(dyn Fn() + Sync),
) -> Result<CrossValidation, OculomotorError> {
    base.validate()?;
    if trials.len() < 3 {
        return Err(OculomotorError::from(format!(
            "cross-validation needs at least 3 trials, got {}",
            trials.len()
        )));
    }
    let jobs: Vec<(usize, SaccadeModel)> = (0..trials.len())
        .flat_map(|k| SaccadeModel::ALL.map(|m| (k, m)))
        .collect();
    let results: Vec<HeldOut> = jobs
        .par_iter()
        .map(|&(k, model)| {
            let training: Vec<&Trial> = trials
                .iter()
                .enumerate()
                .filter(|(i, _)| *i != k)
                .map(|(_, t)| t)
                .collect();
            let search = pattern_search(&model.start(base), settings, |logs| {
                error(model, logs, base, &training, settings)
            });
            let held = &trials[k];
            let (velocity, rse) =
                match predict(model, &search.point, base, held.amplitude(), settings) {
                    Some((v, dt)) => {
                        let rse = velocity_rse(&v, dt, held);
                        (v, rse)
                    }
                    None => (Vec::new(), f64::INFINITY),
                };
            tick();
            HeldOut {
                model,
                parameters: search.point.iter().map(|l| l.exp()).collect(),
                training_error: search.value,
                rse,
                velocity,
            }
        })
        .collect();
    if let Some((i, h)) = results.iter().enumerate().find(|(_, h)| !h.rse.is_finite()) {
        return Err(OculomotorError::from(format!(
            "the {:?} model's solve failed on the held-out trial {:?}",
            h.model,
            trials[i / SaccadeModel::ALL.len()].name
        )));
    }
    let mut folds = Vec::with_capacity(trials.len());
    for (k, chunk) in results.chunks(SaccadeModel::ALL.len()).enumerate() {
        folds.push(Fold {
            trial: trials[k].name.clone(),
            amplitude: trials[k].amplitude().abs(),
            models: chunk.to_vec(),
        });
    }
    let rse = |m: usize| -> Vec<f64> { folds.iter().map(|f| f.models[m].rse).collect() };
    let infomax = rse(0);
    let summaries = SaccadeModel::ALL
        .iter()
        .enumerate()
        .map(|(m, &model)| {
            let values = rse(m);
            let (mean, sd) = crate::metrics::mean_sd(&values).unwrap_or((f64::NAN, 0.0));
            let differences: Vec<f64> = infomax.iter().zip(&values).map(|(a, b)| a - b).collect();
            Summary {
                model,
                mean,
                sem: sd / (values.len() as f64).sqrt(),
                against_infomax: (m > 0)
                    .then(|| crate::metrics::one_sample_t(&differences))
                    .flatten(),
            }
        })
        .collect();
    Ok(CrossValidation { folds, summaries })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::oculomotor::MainSequence;

    #[test]
    fn the_comparison_models_make_saccades_of_the_asked_amplitude() {
        let settings = FitSettings::default();
        let base = InfomaxParams::default();
        for model in [SaccadeModel::MinimumVariance, SaccadeModel::InternalModel] {
            let (v, dt) = predict(model, &model.start(&base), &base, 20.0, &settings).unwrap();
            let travelled: f64 = v.iter().sum::<f64>() * dt;
            assert!((travelled - 20.0).abs() < 1.0, "{model:?}: {travelled}");
            let peak = v.iter().copied().fold(0.0, f64::max);
            assert!(peak > 100.0 && peak < 2000.0, "{model:?}: {peak}");
        }
        // the drive noise shapes the minimum-variance saccade, the effort cost the other
        let peak = |k: f64| {
            let (v, _) = predict(
                SaccadeModel::MinimumVariance,
                &[k.ln(), 1e-4f64.ln()],
                &base,
                20.0,
                &settings,
            )
            .unwrap();
            v.iter().copied().fold(0.0, f64::max)
        };
        assert!((peak(0.01) - peak(1e-4)).abs() > 0.05 * peak(1e-4));
        let lq_peak = |r: f64| {
            let (v, _) = predict(
                SaccadeModel::InternalModel,
                &[r.ln(), 1e-4f64.ln()],
                &base,
                20.0,
                &settings,
            )
            .unwrap();
            v.iter().copied().fold(0.0, f64::max)
        };
        assert!(lq_peak(1e-2) < lq_peak(1e-4));
    }

    #[test]
    fn cross_validation_scores_every_model_on_every_held_out_amplitude() {
        let trials = MainSequence::default().trials(&[10.0, 20.0, 30.0]).unwrap();
        let settings = FitSettings {
            max_evaluations: 12,
            ..FitSettings::default()
        };
        let cv = cross_validate(&trials, &InfomaxParams::default(), &settings, &|| {}).unwrap();
        assert_eq!(cv.folds.len(), 3);
        for f in &cv.folds {
            assert_eq!(f.models.len(), 3);
            assert!(f.models.iter().all(|m| m.rse.is_finite() && m.rse > 0.0));
        }
        assert!(cv.summaries[0].against_infomax.is_none());
        assert!(cv.summaries[1..].iter().all(|s| s.mean.is_finite()));
        assert!(
            cross_validate(&trials[..2], &InfomaxParams::default(), &settings, &|| {}).is_err()
        );
    }
}

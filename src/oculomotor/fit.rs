//! Fitting the infomax eye to measured saccades by pattern search (seed 3.3.1: "we perform a
//! pattern search to minimize the root squared error between the velocity profiles … generated
//! by the optimal controller … and the behavioral data"), Hooke & Jeeves (1961): exploratory
//! moves of each parameter by a step in log space, a pattern move along the improvement, the
//! step halved when nothing improves. The parameters fitted are β, γ, Q and the SNR (positive,
//! searched as logarithms); ρ and the plant stay fixed; each trial's saccade segment T comes
//! from the published duration relation as elsewhere, or is fitted too, as the seed does ("we
//! allow the saccade duration T to change with each amplitude"); [`SaccadeSegments`] carries
//! fitted segments to `perceive oculomotor saccades --segments`.

use super::OculomotorError;
use rayon::prelude::*;

use super::infomax::{InfomaxParams, InfomaxSaccade, SaccadeTask};
use super::recordings::Trial;
use crate::ilqg::Settings;

/// Search settings.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FitSettings {
    /// Initial step in natural-log units.
    pub initial_step: f64,
    /// Stop when the step falls below this.
    pub final_step: f64,
    /// Most objective evaluations.
    pub max_evaluations: usize,
    /// Fixation segment after each saccade (s).
    pub fixation: f64,
    /// Initial target variance (deg²).
    pub initial_variance: f64,
    /// The continuous parameters searched (in log space).
    pub parameters: Vec<FitParameter>,
    /// Even values of ρ to search over (one continuous search each, the best kept); empty keeps
    /// the starting ρ.
    pub rho: Vec<u32>,
    /// Also fit each trial's saccade segment T (log space, from 2.2 ms/° · A + 21 ms).
    pub fit_durations: bool,
    /// The solves' stall window ([`Settings::stall_window`]; 0 solves to the full tolerance).
    pub stall_window: usize,
}

impl FitSettings {
    /// The solver settings of the fit's solves.
    pub fn solver(&self) -> Settings {
        Settings {
            stall_window: self.stall_window,
            ..Settings::default()
        }
    }
}

impl Default for FitSettings {
    fn default() -> Self {
        Self {
            initial_step: 0.5,
            final_step: 0.02,
            max_evaluations: 200,
            fixation: 0.05,
            initial_variance: 1.0,
            parameters: vec![
                FitParameter::Beta,
                FitParameter::Gamma,
                FitParameter::Q,
                FitParameter::Snr,
            ],
            rho: Vec::new(),
            fit_durations: false,
            stall_window: 5,
        }
    }
}

/// A continuous parameter of [`InfomaxParams`] that the search can move.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FitParameter {
    /// Eccentricity fall-off β.
    Beta,
    /// Retinal-slip fall-off γ.
    Gamma,
    /// Control cost Q.
    Q,
    /// Observation SNR.
    Snr,
    /// Signal-dependent drive noise.
    MotorNoise,
    /// Additive drive noise C.
    CNoise,
    /// The drive limit L (must be set in the starting parameters to be fitted).
    DriveLimit,
}

impl FitParameter {
    /// Its name in parameter files.
    pub fn name(&self) -> &'static str {
        match self {
            FitParameter::Beta => "beta",
            FitParameter::Gamma => "gamma",
            FitParameter::Q => "q",
            FitParameter::Snr => "snr",
            FitParameter::MotorNoise => "motor_noise",
            FitParameter::CNoise => "c_noise",
            FitParameter::DriveLimit => "drive_limit",
        }
    }

    /// Parses a name of [`FitParameter::name`].
    pub fn parse(name: &str) -> Result<Self, OculomotorError> {
        [
            FitParameter::Beta,
            FitParameter::Gamma,
            FitParameter::Q,
            FitParameter::Snr,
            FitParameter::MotorNoise,
            FitParameter::CNoise,
            FitParameter::DriveLimit,
        ]
        .into_iter()
        .find(|p| p.name() == name)
        .ok_or_else(|| {
            OculomotorError::Invalid(format!(
                "unknown parameter {name:?}: beta, gamma, q, snr, motor_noise, c_noise or drive_limit"
            ))
        })
    }

    /// Its value in `p`.
    pub fn get(&self, p: &InfomaxParams) -> f64 {
        match self {
            FitParameter::Beta => p.beta,
            FitParameter::Gamma => p.gamma,
            FitParameter::Q => p.q,
            FitParameter::Snr => p.snr,
            FitParameter::MotorNoise => p.motor_noise,
            FitParameter::CNoise => p.c_noise,
            FitParameter::DriveLimit => p.drive_limit.unwrap_or(0.0),
        }
    }

    /// Sets it in `p`.
    pub fn set(&self, p: &mut InfomaxParams, value: f64) {
        match self {
            FitParameter::Beta => p.beta = value,
            FitParameter::Gamma => p.gamma = value,
            FitParameter::Q => p.q = value,
            FitParameter::Snr => p.snr = value,
            FitParameter::MotorNoise => p.motor_noise = value,
            FitParameter::CNoise => p.c_noise = value,
            FitParameter::DriveLimit => p.drive_limit = Some(value),
        }
    }
}

/// The outcome of a fit.
#[derive(Debug, Clone, serde::Serialize)]
pub struct FitResult {
    /// The starting parameters.
    pub initial: InfomaxParams,
    /// The fitted parameters.
    pub fitted: InfomaxParams,
    /// Summed velocity RSE over trials before (deg/s).
    pub initial_error: f64,
    /// After.
    pub fitted_error: f64,
    /// Per trial after the fit: name and RSE.
    pub per_trial: Vec<(String, f64)>,
    /// Objective evaluations used.
    pub evaluations: usize,
    /// Error after each accepted move (of the search that won).
    pub history: Vec<f64>,
    /// Each trial's saccade segment T after the fit (ms).
    pub durations_ms: Vec<f64>,
}

/// Index of the first sample above 5 % of the peak: where profiles are aligned.
pub fn onset(velocity: &[f64]) -> usize {
    let peak = velocity.iter().copied().fold(0.0, f64::max);
    velocity.iter().position(|&v| v > 0.05 * peak).unwrap_or(0)
}

/// `sqrt(Σ (v_model − v_measured)²)` over the measured samples after onset, the model (sampled
/// every `dt` s) interpolated at the measured times, both aligned at their onsets; a leftward
/// trial is compared mirrored.
pub fn velocity_rse(model: &[f64], dt: f64, trial: &Trial) -> f64 {
    let sign = if trial.amplitude() < 0.0 { -1.0 } else { 1.0 };
    let measured: Vec<f64> = trial.velocity.iter().map(|v| v * sign).collect();
    let (m0, r0) = (onset(model), onset(&measured));
    let at = |t: f64| {
        let x = (t - trial.time[r0]) / dt + m0 as f64;
        if x <= 0.0 {
            return model[0];
        }
        let k = x.floor() as usize;
        if k + 1 >= model.len() {
            return *model.last().unwrap_or(&0.0);
        }
        let f = x - k as f64;
        model[k] * (1.0 - f) + model[k + 1] * f
    };
    trial.time[r0..]
        .iter()
        .zip(&measured[r0..])
        .map(|(&t, &v)| (at(t) - v).powi(2))
        .sum::<f64>()
        .sqrt()
}

/// The model's velocity profile for one trial's amplitude, or `None` when the solve fails.
pub fn model_velocity(
    params: &InfomaxParams,
    amplitude: f64,
    settings: &FitSettings,
) -> Option<(Vec<f64>, f64)> {
    model_velocity_for(params, amplitude, published_duration(amplitude), settings)
}

/// Each amplitude's saccade segment T: what `perceive oculomotor fit --fit-durations` fits and
/// writes (`segments.toml`), and what `perceive oculomotor saccades --segments` reads.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SaccadeSegments {
    /// Saccade amplitudes (°, positive).
    pub amplitudes: Vec<f64>,
    /// Each amplitude's segment T (ms), in the same order.
    pub segments_ms: Vec<f64>,
}

impl SaccadeSegments {
    /// The shortest and longest segment accepted (ms).
    pub const RANGE_MS: std::ops::RangeInclusive<f64> = 1.0..=1000.0;

    /// Reads and checks a segments file; errors name the file.
    pub fn load(path: &std::path::Path) -> Result<Self, OculomotorError> {
        let text = crate::io::read_text(path)
            .map_err(|e| OculomotorError::File(format!("reading {}: {e}", path.display())))?;
        let segments: Self = toml::from_str(&text).map_err(|e| {
            OculomotorError::File(format!("{}: saccade segments: {e}", path.display()))
        })?;
        segments
            .validate()
            .map_err(|e| OculomotorError::File(format!("{}: {e}", path.display())))?;
        Ok(segments)
    }

    /// Checks one segment per amplitude, positive finite amplitudes and segments in
    /// [`Self::RANGE_MS`]; the error names the offending amplitude.
    pub fn validate(&self) -> Result<(), OculomotorError> {
        if self.amplitudes.is_empty() || self.segments_ms.len() != self.amplitudes.len() {
            return Err(OculomotorError::from(format!(
                "{} segments for {} amplitudes: give one per amplitude",
                self.segments_ms.len(),
                self.amplitudes.len()
            )));
        }
        for (&a, &t) in self.amplitudes.iter().zip(&self.segments_ms) {
            if !(a.is_finite() && a > 0.0) {
                return Err(OculomotorError::from(format!(
                    "amplitude {a}° is not a positive number"
                )));
            }
            if !Self::RANGE_MS.contains(&t) {
                return Err(OculomotorError::from(format!(
                    "the {a}° saccade's segment {t} ms is not between {} and {} ms",
                    Self::RANGE_MS.start(),
                    Self::RANGE_MS.end()
                )));
            }
        }
        Ok(())
    }

    /// The segments (s) of `amplitudes` (sign ignored), each found in this file (within
    /// 10⁻⁶°); an amplitude the file lacks is an error naming it and the file's amplitudes.
    pub fn for_amplitudes(&self, amplitudes: &[f64]) -> Result<Vec<f64>, OculomotorError> {
        amplitudes
            .iter()
            .map(|&a| {
                self.amplitudes
                    .iter()
                    .position(|&b| (b - a.abs()).abs() <= 1e-6)
                    .map(|i| self.segments_ms[i] * 1e-3)
                    .ok_or_else(|| {
                        OculomotorError::Invalid(format!(
                            "no segment for the {}° saccade (segments are given for {:?}°)",
                            a.abs(),
                            self.amplitudes
                        ))
                    })
            })
            .collect()
    }
}

/// The saccade segment of the published relation, 2.2 ms/° · A + 21 ms (s).
pub fn published_duration(amplitude: f64) -> f64 {
    (2.2 * amplitude.abs() + 21.0) / 1000.0
}

/// [`model_velocity`] with the saccade segment `duration` (s) given.
pub fn model_velocity_for(
    params: &InfomaxParams,
    amplitude: f64,
    duration: f64,
    settings: &FitSettings,
) -> Option<(Vec<f64>, f64)> {
    let amplitude = amplitude.abs();
    let task = SaccadeTask {
        amplitude,
        duration,
        fixation: settings.fixation,
        initial_variance: settings.initial_variance,
        ..SaccadeTask::default()
    };
    let dt = task.dt;
    let problem = InfomaxSaccade::new(params.clone(), task).ok()?;
    let s = problem.solve(&settings.solver()).ok()?;
    Some((s.states.iter().map(|x| x[1]).collect(), dt))
}

/// `base` with the searched parameters set from `logs` (the first `parameters.len()` entries).
pub fn with_logs(base: &InfomaxParams, parameters: &[FitParameter], logs: &[f64]) -> InfomaxParams {
    let mut p = base.clone();
    for (parameter, log) in parameters.iter().zip(logs) {
        parameter.set(&mut p, log.exp());
    }
    p
}

/// Summed RSE with each trial's own segment.
fn error_with_durations(
    params: &InfomaxParams,
    trials: &[Trial],
    durations: &[f64],
    settings: &FitSettings,
) -> (f64, Vec<f64>) {
    let per: Vec<f64> = trials
        .par_iter()
        .zip(durations)
        .map(
            |(t, &d)| match model_velocity_for(params, t.amplitude(), d, settings) {
                Some((v, dt)) => velocity_rse(&v, dt, t),
                None => f64::INFINITY,
            },
        )
        .collect();
    (per.iter().sum(), per)
}

/// The summed RSE of `params` on `trials` with the published segments, solved as the fit
/// solves; a solve that fails is an error naming its trial.
pub fn summed_error(
    params: &InfomaxParams,
    trials: &[Trial],
    settings: &FitSettings,
) -> Result<f64, OculomotorError> {
    let published: Vec<f64> = trials
        .iter()
        .map(|t| published_duration(t.amplitude()))
        .collect();
    let (total, per) = error_with_durations(params, trials, &published, settings);
    match per.iter().position(|e| !e.is_finite()) {
        Some(i) => Err(OculomotorError::from(format!(
            "the solve fails on trial {:?}",
            trials[i].name
        ))),
        None => Ok(total),
    }
}

/// Fits the parameters of `settings.parameters` (and ρ over `settings.rho`, and the segments T
/// when asked) of `initial` to `trials` by Hooke-Jeeves pattern search; `tick` is called after
/// each objective evaluation.
pub fn fit(
    initial: &InfomaxParams,
    trials: &[Trial],
    settings: &FitSettings,
    tick: &(dyn Fn() + Sync),
) -> Result<FitResult, OculomotorError> {
    initial.validate()?;
    if trials.is_empty() {
        return Err(OculomotorError::from("no trials to fit".to_string()));
    }
    if settings.parameters.is_empty() && !settings.fit_durations && settings.rho.len() < 2 {
        return Err(OculomotorError::from(
            "nothing to fit: name parameters, several rho values or the durations".to_string(),
        ));
    }
    if let Some(p) = settings.parameters.iter().find(|p| p.get(initial) <= 0.0) {
        return Err(OculomotorError::from(format!(
            "{} must be positive to be fitted (searched in log space; set it in the parameters file), got {}",
            p.name(),
            p.get(initial)
        )));
    }
    if let Some(r) = settings
        .rho
        .iter()
        .find(|r| **r == 0 || !r.is_multiple_of(2))
    {
        return Err(OculomotorError::from(format!(
            "rho must be a positive even number, got {r}"
        )));
    }
    let published: Vec<f64> = trials
        .iter()
        .map(|t| published_duration(t.amplitude()))
        .collect();
    let k = settings.parameters.len();
    let split = |point: &[f64], rho: u32| {
        let params = InfomaxParams {
            rho,
            ..with_logs(initial, &settings.parameters, &point[..k])
        };
        let durations: Vec<f64> = if settings.fit_durations {
            point[k..].iter().map(|l| l.exp()).collect()
        } else {
            published.clone()
        };
        (params, durations)
    };
    let mut start: Vec<f64> = settings
        .parameters
        .iter()
        .map(|p| p.get(initial).ln())
        .collect();
    if settings.fit_durations {
        start.extend(published.iter().map(|d| d.ln()));
    }
    let rhos = if settings.rho.is_empty() {
        vec![initial.rho]
    } else {
        settings.rho.clone()
    };
    let initial_error = summed_error(initial, trials, settings)
        .map_err(|e| format!("the starting parameters: {e}"))?;
    let mut best: Option<(u32, Search)> = None;
    let mut evaluations = 0;
    for &rho in &rhos {
        let search = pattern_search(&start, settings, |point| {
            let (params, durations) = split(point, rho);
            let e = error_with_durations(&params, trials, &durations, settings).0;
            tick();
            e
        });
        evaluations += search.evaluations;
        if best.as_ref().is_none_or(|(_, b)| search.value < b.value) {
            best = Some((rho, search));
        }
    }
    let Some((rho, search)) = best else {
        return Err(OculomotorError::from("no search ran".to_string()));
    };
    let (fitted, durations) = split(&search.point, rho);
    let (fitted_error, per) = error_with_durations(&fitted, trials, &durations, settings);
    if let Some(i) = per.iter().position(|e| !e.is_finite()) {
        return Err(OculomotorError::from(format!(
            "the fitted parameters' solve fails on trial {:?}",
            trials[i].name
        )));
    }
    Ok(FitResult {
        initial: initial.clone(),
        fitted,
        initial_error,
        fitted_error,
        per_trial: trials.iter().map(|t| t.name.clone()).zip(per).collect(),
        evaluations,
        history: search.history,
        durations_ms: durations.iter().map(|d| d * 1e3).collect(),
    })
}

/// The outcome of a pattern search.
#[derive(Debug, Clone, PartialEq)]
pub struct Search {
    /// The best point found.
    pub point: Vec<f64>,
    /// Its value.
    pub value: f64,
    /// Objective evaluations used.
    pub evaluations: usize,
    /// The value at the start and after each accepted move.
    pub history: Vec<f64>,
}

/// Hooke-Jeeves pattern search minimising `objective` from `start`: exploratory moves of each
/// coordinate by ± the step (the first improvement is kept), a pattern move along an
/// improvement, the step halved when nothing improves; stops below `settings.final_step` or
/// after `settings.max_evaluations`.
pub fn pattern_search(
    start: &[f64],
    settings: &FitSettings,
    mut objective: impl FnMut(&[f64]) -> f64,
) -> Search {
    let mut eval = |p: &[f64]| objective(p);
    let explore = |point: &[f64], value: f64, step: f64, eval: &mut dyn FnMut(&[f64]) -> f64| {
        let (mut p, mut v) = (point.to_vec(), value);
        for i in 0..p.len() {
            for dir in [1.0, -1.0] {
                let mut trial = p.clone();
                trial[i] += dir * step;
                let e = eval(&trial);
                if e < v {
                    p = trial;
                    v = e;
                    break;
                }
            }
        }
        (p, v)
    };
    let mut base = start.to_vec();
    let mut best = eval(&base);
    let mut history = vec![best];
    let mut step = settings.initial_step;
    let mut used = 1usize;
    while step >= settings.final_step && used < settings.max_evaluations {
        let mut counted = |p: &[f64]| {
            used += 1;
            eval(p)
        };
        let (moved, value) = explore(&base, best, step, &mut counted);
        if value < best {
            // pattern move: keep going the way that worked
            let pattern: Vec<f64> = moved.iter().zip(&base).map(|(m, b)| m + (m - b)).collect();
            let pv = counted(&pattern);
            let (next, nv) = explore(&pattern, pv, step, &mut counted);
            if nv < value {
                base = next;
                best = nv;
            } else {
                base = moved;
                best = value;
            }
            history.push(best);
        } else {
            step /= 2.0;
        }
    }
    Search {
        point: base,
        value: best,
        evaluations: used,
        history,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn saccade_segments_are_checked_and_found_by_amplitude() {
        let segments = SaccadeSegments {
            amplitudes: vec![5.0, 10.0],
            segments_ms: vec![29.0, 40.0],
        };
        segments.validate().unwrap();
        let text = toml::to_string(&segments).unwrap();
        assert_eq!(toml::from_str::<SaccadeSegments>(&text).unwrap(), segments);
        // found whatever the order and sign, in seconds
        assert_eq!(
            segments.for_amplitudes(&[10.0, -5.0]).unwrap(),
            vec![0.040, 0.029]
        );
        let missing = segments.for_amplitudes(&[7.5]).unwrap_err().to_string();
        assert!(
            missing.contains("7.5°") && missing.contains("[5.0, 10.0]"),
            "{missing}"
        );
        for (amplitudes, segments_ms, named) in [
            (vec![5.0, 10.0], vec![29.0], "1 segments for 2 amplitudes"),
            (vec![], vec![], "0 segments for 0 amplitudes"),
            (vec![0.0], vec![29.0], "amplitude 0°"),
            (vec![5.0], vec![0.029], "segment 0.029 ms"),
            (vec![5.0], vec![f64::INFINITY], "segment inf ms"),
        ] {
            let e = SaccadeSegments {
                amplitudes,
                segments_ms,
            }
            .validate()
            .unwrap_err()
            .to_string();
            assert!(e.contains(named), "{e}");
        }
    }

    /// Recordings made by the model itself with `params`.
    fn synthetic(params: &InfomaxParams, amplitudes: &[f64]) -> Vec<Trial> {
        let settings = FitSettings::default();
        amplitudes
            .iter()
            .map(|&a| {
                let (v, dt) = model_velocity(params, a, &settings).unwrap();
                let mut position = vec![0.0];
                for w in v.windows(2) {
                    position.push(position.last().unwrap() + 0.5 * (w[0] + w[1]) * dt);
                }
                Trial {
                    name: format!("{a}"),
                    time: (0..v.len()).map(|k| k as f64 * dt).collect(),
                    position,
                    velocity: v,
                }
            })
            .collect()
    }

    #[test]
    fn the_fit_recovers_saccades_made_with_other_parameters() {
        let truth = InfomaxParams {
            q: 4e-4,
            ..InfomaxParams::default()
        };
        let trials = synthetic(&truth, &[10.0, 30.0]);
        let settings = FitSettings {
            max_evaluations: 60,
            ..FitSettings::default()
        };
        let r = fit(&InfomaxParams::default(), &trials, &settings, &|| {}).unwrap();
        assert!(
            r.fitted_error < 0.3 * r.initial_error,
            "error {} → {}",
            r.initial_error,
            r.fitted_error
        );
        assert!(r.history.windows(2).all(|w| w[1] <= w[0]));
        // the same trials, the same fit
        let again = fit(&InfomaxParams::default(), &trials, &settings, &|| {}).unwrap();
        assert_eq!(r.fitted, again.fitted);
    }
}

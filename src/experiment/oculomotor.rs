//! The infomax saccades of seed 3.2 (Figure 3.3) as a run: each amplitude planned in belief
//! space with iLQG, measured (peak velocity, duration, acceleration share), against a
//! recorded trial where one is given, and planned again without information (SNR 0) to show
//! what the information term adds to the shape. `perceive oculomotor saccades` reports it.

use rayon::prelude::*;
use serde::Serialize;

use super::ExperimentError;
use crate::ilqg::{Settings, Status};
use crate::oculomotor::fit::velocity_rse;
use crate::oculomotor::recordings::Trial;
use crate::oculomotor::{InfomaxParams, InfomaxSaccade, ProfileShape, SaccadeTask};

/// One planned saccade.
#[derive(Debug, Clone, Serialize)]
pub struct SaccadeResult {
    /// Amplitude (°).
    pub amplitude: f64,
    /// The planning segment T (ms).
    pub segment_ms: f64,
    /// Peak velocity (°/s).
    pub peak_velocity: f64,
    /// Duration: velocity above 5 % of its peak (ms).
    pub duration_ms: f64,
    /// Share of the duration before the peak.
    pub acceleration_share: f64,
    /// Where the eye ends (°).
    pub end_position: f64,
    /// σ_Z at the end (deg²).
    pub end_variance: f64,
    /// Iterations of the solver.
    pub iterations: usize,
    /// How the solver ended.
    pub status: Status,
    /// Wall time of the solve (printed, not written: outputs are byte-for-byte repeatable).
    #[serde(skip)]
    pub solve_ms: f64,
    /// Sample times (ms).
    pub time_ms: Vec<f64>,
    /// Eye position (°).
    pub position: Vec<f64>,
    /// Eye velocity (°/s).
    pub velocity: Vec<f64>,
    /// Against a measured trial, when recordings were given: its name and the RSE (deg/s).
    pub measured: Option<(String, f64)>,
    /// The acceleration share of the same saccade planned without observations (SNR 0, so σ_Z
    /// stays at its start and only effort and the fixation error remain): what the
    /// information term adds to the shape.
    pub share_without_information: f64,
}

/// The task of every saccade of a run besides its amplitude and segment.
#[derive(Debug, Clone, Copy)]
pub struct SaccadeRun {
    /// Fixation period after the segment (s).
    pub fixation: f64,
    /// Initial target variance (deg²).
    pub initial_variance: f64,
}

/// Plans the saccade of each of `amplitudes` with its segment of `segments` (s), in parallel;
/// `trials[i]`, where there is one, is the recorded saccade the i-th is scored against.
pub fn plan_saccades(
    params: &InfomaxParams,
    amplitudes: &[f64],
    segments: &[f64],
    trials: &[Trial],
    run: SaccadeRun,
) -> Result<Vec<SaccadeResult>, ExperimentError> {
    amplitudes
        .par_iter()
        .enumerate()
        .map(|(index, &amplitude)| {
            let task = SaccadeTask {
                amplitude,
                duration: segments[index],
                fixation: run.fixation,
                initial_variance: run.initial_variance,
                ..SaccadeTask::default()
            };
            plan_one(params, task, trials.get(index))
        })
        .collect()
}

/// One saccade: its plan, its measures, and the plan without information.
fn plan_one(
    params: &InfomaxParams,
    task: SaccadeTask,
    trial: Option<&Trial>,
) -> Result<SaccadeResult, ExperimentError> {
    let amplitude = task.amplitude;
    let failed = |what: &str, reason: String| {
        ExperimentError::Eye(format!("the {amplitude}° saccade{what}: {reason}"))
    };
    let started = std::time::Instant::now();
    let s = InfomaxSaccade::new(params.clone(), task.clone())
        .map_err(|e| failed("", e.to_string()))?
        .solve(&Settings::default())
        .map_err(|e| failed("", e.to_string()))?;
    let solve_ms = started.elapsed().as_secs_f64() * 1e3;
    let position: Vec<f64> = s.states.iter().map(|x| x[0]).collect();
    let velocity: Vec<f64> = s.states.iter().map(|x| x[1]).collect();
    let shape = ProfileShape::of(&velocity)
        .ok_or_else(|| ExperimentError::Eye(format!("the {amplitude}° saccade does not move")))?;
    let duration = shape.duration_samples() as f64 * task.dt;
    let time_ms: Vec<f64> = (0..position.len())
        .map(|k| k as f64 * task.dt * 1e3)
        .collect();
    let measured = trial.map(|trial| (trial.name.clone(), velocity_rse(&velocity, task.dt, trial)));
    let uninformed = InfomaxParams {
        snr: 0.0,
        ..params.clone()
    };
    let without = InfomaxSaccade::new(uninformed, task.clone())
        .map_err(|e| failed(" without information", e.to_string()))?
        .solve(&Settings::default())
        .map_err(|e| failed(" without information", e.to_string()))?;
    let without_velocity: Vec<f64> = without.states.iter().map(|x| x[1]).collect();
    let share_without_information = ProfileShape::of(&without_velocity)
        .ok_or_else(|| {
            ExperimentError::Eye(format!(
                "the {amplitude}° saccade without information does not move"
            ))
        })?
        .acceleration_share();
    Ok(SaccadeResult {
        amplitude,
        segment_ms: task.duration * 1e3,
        peak_velocity: shape.peak,
        duration_ms: duration * 1e3,
        acceleration_share: shape.acceleration_share(),
        end_position: *position.last().unwrap_or(&0.0),
        end_variance: s.states.last().map_or(f64::NAN, |x| x[3]),
        iterations: s.history.len(),
        status: s.status,
        solve_ms,
        time_ms,
        position,
        velocity,
        measured,
        share_without_information,
    })
}

/// One smooth-pursuit run (seed 3.15, Figure 3.5): the eye from an offset after a target
/// moving at a constant speed, with the objective of the target's variance and the effort
/// only.
#[derive(Debug, Clone, Serialize)]
pub struct PursuitResult {
    /// The target's start offset (°).
    pub offset: f64,
    /// The target's speed (°/s).
    pub target_velocity: f64,
    /// The eye's peak velocity (°/s).
    pub peak_velocity: f64,
    /// Whether the eye made a catch-up saccade (faster than three times the target).
    pub catch_up_saccade: bool,
    /// When its peak came (ms).
    pub catch_up_at_ms: Option<f64>,
    /// When the eye first matched the target's speed within 10 %, after any catch-up (ms).
    pub matched_at_ms: Option<f64>,
    /// Iterations of the solver.
    pub iterations: usize,
    /// How the solver ended.
    pub status: Status,
    /// Sample times (ms).
    pub time_ms: Vec<f64>,
    /// Eye position (°).
    pub position: Vec<f64>,
    /// Eye velocity (°/s).
    pub velocity: Vec<f64>,
    /// Target position (°).
    pub target: Vec<f64>,
}

/// Plans pursuit of each `(offset °, speed °/s)` of `runs`, in parallel.
pub fn plan_pursuit(
    params: &InfomaxParams,
    runs: &[(f64, f64)],
) -> Result<Vec<PursuitResult>, ExperimentError> {
    runs.par_iter()
        .map(|&(offset, speed)| pursue(params, offset, speed))
        .collect()
}

fn pursue(
    params: &InfomaxParams,
    offset: f64,
    speed: f64,
) -> Result<PursuitResult, ExperimentError> {
    let task = SaccadeTask::pursuit(offset, speed);
    let dt = task.dt;
    let failed = |reason: String| {
        ExperimentError::Eye(format!("pursuit from {offset}° at {speed}°/s: {reason}"))
    };
    let s = InfomaxSaccade::new(params.clone(), task)
        .map_err(|e| failed(e.to_string()))?
        .solve(&Settings::default())
        .map_err(|e| failed(e.to_string()))?;
    let velocity: Vec<f64> = s.states.iter().map(|x| x[1]).collect();
    let peak = velocity.iter().copied().fold(0.0, f64::max);
    // a catch-up saccade: the eye at more than three times the target's speed
    let catch_up = velocity.iter().position(|&v| v > 3.0 * speed);
    let peak_at = velocity.iter().position(|&v| v == peak);
    let matched = velocity
        .iter()
        .enumerate()
        .skip(catch_up.and(peak_at).unwrap_or(0))
        .find(|(_, v)| (**v - speed).abs() < 0.1 * speed)
        .map(|(k, _)| k as f64 * dt * 1e3);
    Ok(PursuitResult {
        offset,
        target_velocity: speed,
        peak_velocity: peak,
        catch_up_saccade: catch_up.is_some(),
        catch_up_at_ms: catch_up.and(peak_at).map(|k| k as f64 * dt * 1e3),
        matched_at_ms: matched,
        iterations: s.history.len(),
        status: s.status,
        time_ms: (0..velocity.len()).map(|k| k as f64 * dt * 1e3).collect(),
        position: s.states.iter().map(|x| x[0]).collect(),
        target: (0..velocity.len())
            .map(|k| offset + speed * k as f64 * dt)
            .collect(),
        velocity,
    })
}

/// One condition of the eye-hand experiment (seed 3.16, Figure 3.6): where the eye and the
/// hand end when the hand's endpoint is rewarded, or the eye's.
#[derive(Debug, Clone, Serialize)]
pub struct EyeHandResult {
    /// Which endpoint is rewarded.
    pub condition: crate::oculomotor::Condition,
    /// Where the eye ends (°).
    pub eye_end: f64,
    /// How far short of the target it ends (°).
    pub eye_undershoot: f64,
    /// Where the hand ends, when it moves (°).
    pub hand_end: Option<f64>,
    /// σ_Z at the end (deg²).
    pub end_variance: f64,
    /// Iterations of the solver.
    pub iterations: usize,
    /// How the solver ended.
    pub status: Status,
    /// Sample times (ms).
    pub time_ms: Vec<f64>,
    /// Eye position (°).
    pub eye: Vec<f64>,
    /// Hand position (°).
    pub hand: Vec<f64>,
}

/// Plans the reach of `task` under each of `conditions`, in parallel.
pub fn plan_eye_hand(
    params: &InfomaxParams,
    task: &SaccadeTask,
    conditions: &[crate::oculomotor::Condition],
) -> Result<Vec<EyeHandResult>, ExperimentError> {
    use crate::oculomotor::{Condition, EyeHand, Hand};
    conditions
        .par_iter()
        .map(|&condition| {
            let failed =
                |reason: String| ExperimentError::Eye(format!("the {condition:?} reach: {reason}"));
            let problem = EyeHand::new(params.clone(), Hand::default(), task.clone(), condition)
                .map_err(|e| failed(e.to_string()))?;
            let s = problem
                .solve(&Settings::default())
                .map_err(|e| failed(e.to_string()))?;
            let end = s
                .states
                .last()
                .cloned()
                .unwrap_or_else(|| problem.initial_state());
            Ok(EyeHandResult {
                condition,
                eye_end: end[0],
                eye_undershoot: task.amplitude - end[0],
                hand_end: (condition == Condition::EyeAndHand).then_some(end[4]),
                end_variance: end[3],
                iterations: s.history.len(),
                status: s.status,
                time_ms: (0..s.states.len())
                    .map(|k| k as f64 * task.dt * 1e3)
                    .collect(),
                eye: s.states.iter().map(|x| x[0]).collect(),
                hand: s.states.iter().map(|x| x[4]).collect(),
            })
        })
        .collect()
}

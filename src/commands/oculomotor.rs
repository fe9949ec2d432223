//! `perceive oculomotor`: the infomax eye of seed chapter 3, planned in belief space with iLQG.
//!
//! - `saccades`: target-directed saccades (3.8) per amplitude (seed 3.4.1, Figure 3.3), the
//!   saccade segment T of each from the published relation D ≈ 2.2 ms/° · A + 21 ms;
//!   `report.md` (peak velocity, duration, acceleration share, end point, the target variance
//!   left, beside the main-sequence references), `results.json`, `velocity.svg`, `position.svg`.
//! - `pursuit`: the pursuit objective (3.15) from zero offset at 20 °/s and from 5° at 10 °/s,
//!   catch-up saccades detected (Figure 3.5); the same files.
//! - `eye-hand`: a 25° reach within 600 ms with the hand or the eye rewarded (3.16, 3.8): the
//!   eye's endpoints (Figure 3.6); the same files.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use clap::{Args, Subcommand};
use plotters::prelude::*;
use serde::Serialize;

use perceive::experiment::oculomotor::{
    plan_eye_hand, plan_pursuit, plan_saccades, EyeHandResult, PursuitResult, SaccadeResult,
    SaccadeRun,
};
use perceive::oculomotor::fit::{
    fit, published_duration, FitParameter, FitSettings, SaccadeSegments,
};
use perceive::oculomotor::{
    reach_task, Condition, InfomaxParams, MainSequence, ProfileShape, SaccadeTask,
};

/// Arguments of `perceive oculomotor`.
#[derive(Debug, Args)]
pub struct OculomotorArgs {
    /// What to do.
    #[command(subcommand)]
    pub command: OculomotorCommand,
}

/// The `oculomotor` subcommands.
#[derive(Debug, Subcommand)]
pub enum OculomotorCommand {
    /// Target-directed saccades over a range of amplitudes (Figure 3.3).
    Saccades(SaccadeArgs),
    /// Smooth pursuit as information seeking (3.15), from zero and from a 5° offset (Figure 3.5).
    Pursuit(PursuitArgs),
    /// Eye-hand coordination (3.16): eye endpoints when the hand or the eye is rewarded (Figure 3.6).
    EyeHand(PursuitArgs),
    /// Fit the model (β, γ, Q and the SNR by default) to measured saccades by pattern search
    /// (seed 3.3.1).
    Fit(FitCommandArgs),
    /// Compare infomax with minimum-variance and internal-model saccades by
    /// leave-one-amplitude-out cross-validation (Figure 3.4).
    Compare(FitArgs),
}

/// Arguments of `perceive oculomotor fit`.
#[derive(Debug, Args)]
pub struct FitArgs {
    /// Measured saccades (CSV: trial, time_s, position_deg); without it, the published
    /// main-sequence profiles at `--amplitudes`.
    #[arg(long)]
    pub recordings: Option<PathBuf>,
    /// Amplitudes of the main-sequence targets (°), when no recordings are given.
    #[arg(long, value_delimiter = ',', default_value = "5,10,20,30,40,50")]
    pub amplitudes: Vec<f64>,
    /// Starting parameters (TOML, `InfomaxParams`); defaults otherwise.
    #[arg(long)]
    pub params: Option<PathBuf>,
    /// Most objective evaluations (each solves every trial).
    #[arg(long, default_value_t = 200)]
    pub max_evaluations: usize,
    /// Output directory (report.md, fitted.toml for --params, segments.toml for --segments with
    /// --fit-durations, results.json).
    #[arg(short, long)]
    pub out: PathBuf,
}

/// Arguments of `perceive oculomotor fit`: the targets and what to fit.
#[derive(Debug, Args)]
pub struct FitCommandArgs {
    /// Targets, start and output.
    #[command(flatten)]
    pub common: FitArgs,
    /// Continuous parameters to search (log space): beta, gamma, q, snr, motor_noise, c_noise.
    #[arg(long, value_delimiter = ',', default_value = "beta,gamma,q,snr")]
    pub parameters: Vec<String>,
    /// Even values of ρ to try, one search each (the best is kept); the start's ρ otherwise.
    #[arg(long, value_delimiter = ',')]
    pub rho: Vec<u32>,
    /// Also fit each trial's saccade segment T (from 2.2 ms/° · A + 21 ms).
    #[arg(long)]
    pub fit_durations: bool,
}

/// Arguments of `perceive oculomotor pursuit`.
#[derive(Debug, Args)]
pub struct PursuitArgs {
    /// Model parameters (TOML, the fields of `InfomaxParams`); the pursuit defaults otherwise.
    #[arg(long)]
    pub params: Option<PathBuf>,
    /// Output directory.
    #[arg(short, long)]
    pub out: PathBuf,
}

/// Arguments of `perceive oculomotor saccades`.
#[derive(Debug, Args)]
pub struct SaccadeArgs {
    /// Amplitudes in degrees.
    #[arg(long, value_delimiter = ',', default_value = "5,10,20,30,40,50")]
    pub amplitudes: Vec<f64>,
    /// Model parameters (TOML, the fields of `InfomaxParams`); defaults otherwise.
    #[arg(long)]
    pub params: Option<PathBuf>,
    /// Fixation segment F (s).
    #[arg(long, default_value_t = 0.05)]
    pub fixation: f64,
    /// Initial variance of the target's position (deg²).
    #[arg(long, default_value_t = 1.0)]
    pub initial_variance: f64,
    /// Each amplitude's saccade segment T (ms), one per amplitude; 2.2 ms/° · A + 21 ms
    /// otherwise.
    #[arg(long, value_delimiter = ',', conflicts_with = "segments")]
    pub segments_ms: Option<Vec<f64>>,
    /// The saccade segments T that `perceive oculomotor fit --fit-durations` fitted (its
    /// `segments.toml`, seed 3.3.1); every amplitude solved must be in it.
    #[arg(long)]
    pub segments: Option<PathBuf>,
    /// Measured saccades (CSV: trial, time_s, position_deg): the model solves each trial's
    /// amplitude and the report gives the root squared error of the velocity profiles, aligned at
    /// movement onset (replaces --amplitudes).
    #[arg(long)]
    pub recordings: Option<PathBuf>,
    /// Output directory.
    #[arg(short, long)]
    pub out: PathBuf,
}

/// Runs `perceive oculomotor`.
pub fn run(args: OculomotorArgs) -> Result<()> {
    match args.command {
        OculomotorCommand::Saccades(a) => saccades(a),
        OculomotorCommand::Pursuit(a) => pursuit(a),
        OculomotorCommand::EyeHand(a) => eye_hand(a),
        OculomotorCommand::Fit(a) => fit_command(a),
        OculomotorCommand::Compare(a) => compare_command(a),
    }
}

/// The targets of `fit` and `compare`: the recordings, or the main sequence at the amplitudes.
fn targets(args: &FitArgs) -> Result<(Vec<perceive::oculomotor::recordings::Trial>, String)> {
    perceive::oculomotor::targets::fit_targets(args.recordings.as_deref(), &args.amplitudes)
        .map_err(anyhow::Error::msg)
}

fn compare_command(args: FitArgs) -> Result<()> {
    use perceive::oculomotor::compare::cross_validate;
    let base = read_params(args.params.as_deref(), InfomaxParams::default())?;
    if let Some(limit) = base.drive_limit {
        bail!(
            "drive_limit = {limit}: compare's minimum-variance and internal-model saccades have no \
             drive limit, so infomax with one would not be compared like for like; leave it out \
             of --params"
        );
    }
    let (trials, source) = targets(&args)?;
    let settings = FitSettings {
        max_evaluations: args.max_evaluations,
        ..FitSettings::default()
    };
    let bar = super::progress_bar(
        perceive::oculomotor::compare::jobs(trials.len()) as u64,
        "compare [{bar:40}] {pos}/{len} fits (a model on a fold) ETA {eta}",
    );
    let cv =
        cross_validate(&trials, &base, &settings, &|| bar.inc(1)).map_err(anyhow::Error::msg)?;
    bar.finish_and_clear();
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    perceive::io::write_atomic(
        &args.out.join("results.json"),
        &serde_json::to_vec_pretty(&cv)?,
    )?;
    compare_figures(&args, &trials, &cv)?;
    let md = compare_report(&args, &source, &trials, &cv);
    perceive::io::write_atomic(&args.out.join("report.md"), md.as_bytes())?;
    println!("{md}");
    Ok(())
}

/// A comparison model's name in reports and file names.
fn model_name(m: perceive::oculomotor::compare::SaccadeModel) -> &'static str {
    use perceive::oculomotor::compare::SaccadeModel;
    match m {
        SaccadeModel::Infomax => "infomax",
        SaccadeModel::MinimumVariance => "minimum variance",
        SaccadeModel::InternalModel => "internal model",
    }
}

/// Figure 3.4 a, b (and infomax): each model's held-out predictions beside the targets.
fn compare_figures(
    args: &FitArgs,
    trials: &[perceive::oculomotor::recordings::Trial],
    cv: &perceive::oculomotor::compare::CrossValidation,
) -> Result<()> {
    use perceive::oculomotor::compare::SaccadeModel;
    let name = model_name;
    for (m, &model) in SaccadeModel::ALL.iter().enumerate() {
        let times: Vec<Vec<f64>> = cv
            .folds
            .iter()
            .map(|f| (0..f.models[m].velocity.len()).map(|k| k as f64).collect())
            .collect();
        // targets shifted so that their onsets meet the held-out predictions' (as the RSE aligns)
        let onset_ms = |v: &[f64], time_ms: &dyn Fn(usize) -> f64| {
            time_ms(perceive::oculomotor::fit::onset(v))
        };
        let target_times: Vec<Vec<f64>> = trials
            .iter()
            .zip(&cv.folds)
            .map(|(t, f)| {
                let shift = onset_ms(&t.velocity, &|k| t.time[k] * 1e3)
                    - onset_ms(&f.models[m].velocity, &|k| k as f64);
                t.time.iter().map(|s| s * 1e3 - shift).collect()
            })
            .collect();
        let mut traces: Vec<Trace<'_>> = cv
            .folds
            .iter()
            .zip(&times)
            .map(|(f, t)| Trace {
                label: format!("{:.0}° held out", f.amplitude),
                time_ms: t,
                values: &f.models[m].velocity,
            })
            .collect();
        traces.extend(trials.iter().zip(&target_times).map(|(t, tt)| Trace {
            label: format!("target {:.0}°", t.amplitude().abs()),
            time_ms: tt,
            values: &t.velocity,
        }));
        let file = format!("{}.svg", name(model).replace(' ', "_"));
        plot(
            &args.out.join(file),
            &traces,
            &format!("{} velocity (deg/s)", name(model)),
        )?;
    }
    Ok(())
}

/// `report.md` of `compare`: the folds, the models' mean errors with their tests, the shapes.
fn compare_report(
    args: &FitArgs,
    source: &str,
    trials: &[perceive::oculomotor::recordings::Trial],
    cv: &perceive::oculomotor::compare::CrossValidation,
) -> String {
    use perceive::oculomotor::compare::SaccadeModel;
    let name = model_name;
    let mut md = format!(
        "# Infomax against earlier saccade models (seed Figure 3.4)\n\nLeave-one-amplitude-out \
         cross-validation on {source} ({} trials): each model's parameters are fitted by pattern \
         search (at most {} evaluations) on the other trials and it predicts the one left out; the \
         score is the velocity RSE (°/s) aligned at onset. Minimum variance: Harris & Wolpert's \
         signal-dependent noise σ = k|u| and the expected squared error over the fixation (fitted k, \
         w_v); internal model: deterministic optimal control through the plant model with effort \
         r u² (fitted r, w_v); infomax: β, γ, Q, SNR.\n\n| held out |",
        trials.len(),
        args.max_evaluations
    );
    for m in SaccadeModel::ALL {
        md.push_str(&format!(" {} |", name(m)));
    }
    md.push_str(&format!("\n|---|{}\n", "---|".repeat(3)));
    for f in &cv.folds {
        md.push_str(&format!("| {} |", f.trial));
        for h in &f.models {
            md.push_str(&format!(" {:.1} |", h.rse));
        }
        md.push('\n');
    }
    md.push_str(
        "\n| model | mean RSE (°/s) | SEM | infomax − model | t | p |\n|---|---|---|---|---|---|\n",
    );
    for s in &cv.summaries {
        let (d, t, p) = match &s.against_infomax {
            Some(t) => (
                format!("{:+.1}", t.mean),
                format!("{:.2} (df {})", t.t, t.df),
                format!("{:.3}", t.p),
            ),
            None => ("—".into(), "—".into(), "—".into()),
        };
        md.push_str(&format!(
            "| {} | {:.1} | {:.1} | {d} | {t} | {p} |\n",
            name(s.model),
            s.mean,
            s.sem
        ));
    }
    md.push_str(&shape_table(cv, trials, &name));
    md.push_str(
        "\nThe seed: no significant difference between the three (p > 0.1).\n\n\
         ![infomax](infomax.svg)\n\n![minimum variance](minimum_variance.svg)\n\n\
         ![internal model](internal_model.svg)\n",
    );
    md
}

/// Each held-out prediction's acceleration share beside its target's (Figure 3.3's shape
/// feature: symmetric small saccades, left-skewed large ones).
fn shape_table(
    cv: &perceive::oculomotor::compare::CrossValidation,
    trials: &[perceive::oculomotor::recordings::Trial],
    name: &dyn Fn(perceive::oculomotor::compare::SaccadeModel) -> &'static str,
) -> String {
    let share = |v: &[f64]| {
        ProfileShape::of(v).map_or("—".to_string(), |s| {
            format!("{:.2}", s.acceleration_share())
        })
    };
    let mut md = String::from(
        "\nAcceleration share (time to peak ÷ duration, 5 % of peak thresholds) of each held-out \
         prediction and of its target:\n\n| held out | target |",
    );
    for &m in &perceive::oculomotor::compare::SaccadeModel::ALL {
        md.push_str(&format!(" {} |", name(m)));
    }
    md.push_str(&format!("\n|---|---|{}\n", "---|".repeat(3)));
    for (f, t) in cv.folds.iter().zip(trials) {
        md.push_str(&format!("| {} | {} |", f.trial, share(&t.velocity)));
        for h in &f.models {
            md.push_str(&format!(" {} |", share(&h.velocity)));
        }
        md.push('\n');
    }
    md
}

fn fit_command(command: FitCommandArgs) -> Result<()> {
    let args = &command.common;
    let initial = read_params(args.params.as_deref(), InfomaxParams::default())?;
    let (trials, source) = targets(args)?;
    let parameters = command
        .parameters
        .iter()
        .map(|name| FitParameter::parse(name))
        .collect::<Result<Vec<_>, _>>()
        .map_err(anyhow::Error::msg)
        .context("--parameters")?;
    let settings = FitSettings {
        max_evaluations: args.max_evaluations,
        parameters: parameters.clone(),
        rho: command.rho.clone(),
        fit_durations: command.fit_durations,
        ..FitSettings::default()
    };
    let bar = super::progress_bar(
        (settings.max_evaluations * command.rho.len().max(1)) as u64,
        "fit [{bar:40}] {pos}/{len} evaluations (at most) ETA {eta}",
    );
    let r = fit(&initial, &trials, &settings, &|| bar.inc(1)).map_err(anyhow::Error::msg)?;
    bar.finish_and_clear();
    write_fit_files(&command, &trials, &r)?;
    let md = fit_report(&command, &source, trials.len(), &parameters, &r);
    perceive::io::write_atomic(&args.out.join("report.md"), md.as_bytes())?;
    println!("{md}");
    Ok(())
}

/// `results.json`, `fitted.toml` and, with `--fit-durations`, `segments.toml` of a fit.
fn write_fit_files(
    command: &FitCommandArgs,
    trials: &[perceive::oculomotor::recordings::Trial],
    r: &perceive::oculomotor::fit::FitResult,
) -> Result<()> {
    let args = &command.common;
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    perceive::io::write_atomic(
        &args.out.join("results.json"),
        &serde_json::to_vec_pretty(&r)?,
    )?;
    perceive::io::write_atomic(
        &args.out.join("fitted.toml"),
        toml::to_string(&r.fitted)?.as_bytes(),
    )?;
    if command.fit_durations {
        let segments = SaccadeSegments {
            // as `saccades` takes them: the recordings' amplitudes, or the targets' as asked
            amplitudes: if args.recordings.is_some() {
                trials.iter().map(|t| t.amplitude().abs()).collect()
            } else {
                args.amplitudes.clone()
            },
            segments_ms: r.durations_ms.clone(),
        };
        perceive::io::write_atomic(
            &args.out.join("segments.toml"),
            toml::to_string(&segments)?.as_bytes(),
        )?;
    }
    Ok(())
}

/// `report.md` of a fit: the search, the parameters before and after, each trial's error.
fn fit_report(
    command: &FitCommandArgs,
    source: &str,
    trials: usize,
    parameters: &[FitParameter],
    r: &perceive::oculomotor::fit::FitResult,
) -> String {
    let names: Vec<&str> = parameters.iter().map(|p| p.name()).collect();
    let mut md = format!(
        "# Infomax eye fitted to {} ({} trials)\n\nHooke-Jeeves pattern search in log space over {}{}{}, \
         {} evaluations; error: the velocity RSE summed over trials (°/s).\n\n\
         | | ρ | β | γ | Q | SNR | drive noise k | C | drive limit (°) | error |\n|---|---|---|---|---|---|---|---|---|---|\n",
        source,
        trials,
        names.join(", "),
        if command.rho.is_empty() {
            String::new()
        } else {
            format!(", ρ ∈ {:?}", command.rho)
        },
        if command.fit_durations {
            ", each trial's segment T"
        } else {
            ""
        },
        r.evaluations
    );
    for (name, p, e) in [
        ("start", &r.initial, r.initial_error),
        ("fitted", &r.fitted, r.fitted_error),
    ] {
        md.push_str(&format!(
            "| {name} | {} | {:.4} | {:.3e} | {:.3e} | {:.3} | {:.4} | {:.4} | {} | {e:.1} |\n",
            p.rho,
            p.beta,
            p.gamma,
            p.q,
            p.snr,
            p.motor_noise,
            p.c_noise,
            p.drive_limit
                .map_or("none".to_string(), |l| format!("{l:.1}"))
        ));
    }
    md.push_str("\n| trial | T (ms) | RSE after the fit (°/s) |\n|---|---|---|\n");
    for ((name, e), t) in r.per_trial.iter().zip(&r.durations_ms) {
        md.push_str(&format!("| {name} | {t:.1} | {e:.1} |\n"));
    }
    if command.fit_durations {
        md.push_str(
            "\n`fitted.toml` feeds `perceive oculomotor saccades --params`, and `segments.toml` \
             its `--segments` (the fitted segments T).\n",
        );
    } else {
        md.push_str(
            "\n`fitted.toml` feeds `perceive oculomotor saccades --params` (with the published \
             segments, as fitted).\n",
        );
    }
    md
}

fn eye_hand(args: PursuitArgs) -> Result<()> {
    let params = read_params(args.params.as_deref(), InfomaxParams::default())?;
    let task = reach_task();
    let runs = plan_eye_hand(
        &params,
        &task,
        &[Condition::EyeAndHand, Condition::EyesOnly],
    )?;
    let mut position = Vec::new();
    for r in &runs {
        position.push(Trace {
            label: format!("eye, {:?}", r.condition),
            time_ms: &r.time_ms,
            values: &r.eye,
        });
        if r.condition == Condition::EyeAndHand {
            position.push(Trace {
                label: "hand, EyeAndHand".into(),
                time_ms: &r.time_ms,
                values: &r.hand,
            });
        }
    }
    let velocity: Vec<Vec<f64>> = runs
        .iter()
        .map(|r| r.eye.windows(2).map(|w| (w[1] - w[0]) / task.dt).collect())
        .collect();
    let velocity_traces: Vec<Trace<'_>> = runs
        .iter()
        .zip(&velocity)
        .map(|(r, v)| Trace {
            label: format!("eye, {:?}", r.condition),
            time_ms: &r.time_ms[..v.len()],
            values: v,
        })
        .collect();
    write_outputs(&args.out, &runs, &velocity_traces, &position)?;
    let md = eye_hand_report(&task, &runs);
    perceive::io::write_atomic(&args.out.join("report.md"), md.as_bytes())?;
    println!("{md}");
    Ok(())
}

/// `report.md` of `eye-hand`: the reach and a row per condition.
fn eye_hand_report(task: &SaccadeTask, runs: &[EyeHandResult]) -> String {
    let mut md = format!(
        "# Eye-hand coordination (seed 3.16, Figure 3.6)\n\nA reach to {}° within {} ms (the first {} ms \
         moving). Eye + hand: the hand's endpoint is rewarded, (p − Ẑ)² + σ_Z (3.16); eyes only: the eye's, \
         (3.8). Hand: point mass 1 kg, muscle filter τ1 = τ2 = 40 ms.\n\n\
         | condition | eye end (°) | eye undershoot (°) | hand end (°) | σ_Z end (deg²) | iterations | status |\n\
         |---|---|---|---|---|---|---|\n",
        task.amplitude,
        (task.duration + task.fixation) * 1e3,
        task.duration * 1e3
    );
    for r in runs {
        md.push_str(&format!(
            "| {:?} | {:.2} | {:.2} | {} | {:.3} | {} | {:?} |\n",
            r.condition,
            r.eye_end,
            r.eye_undershoot,
            r.hand_end.map_or("—".into(), |h| format!("{h:.2}")),
            r.end_variance,
            r.iterations,
            r.status
        ));
    }
    md.push_str(
        "\nThe seed: the eyes undershoot the target more when only the hand is rewarded than when \
         the eye's endpoint is.\n\n![position](position.svg)\n\n![velocity](velocity.svg)\n",
    );
    md
}

/// Amplitudes must be degrees in (0, 90].
fn check_amplitudes(amplitudes: &[f64]) -> Result<()> {
    perceive::oculomotor::targets::check_amplitudes(amplitudes).map_err(anyhow::Error::msg)
}

fn read_params(path: Option<&Path>, default: InfomaxParams) -> Result<InfomaxParams> {
    match path {
        Some(p) => InfomaxParams::load(p).map_err(anyhow::Error::msg),
        None => {
            default
                .validate()
                .map_err(anyhow::Error::msg)
                .context("parameters")?;
            Ok(default)
        }
    }
}

fn pursuit(args: PursuitArgs) -> Result<()> {
    let params = read_params(args.params.as_deref(), InfomaxParams::pursuit())?;
    let runs = plan_pursuit(&params, &[(0.0, 20.0), (5.0, 10.0)])?;
    let traces = |values: fn(&PursuitResult) -> &[f64]| -> Vec<Trace<'_>> {
        runs.iter()
            .map(|r| Trace {
                label: format!("{}° at {} °/s", r.offset, r.target_velocity),
                time_ms: &r.time_ms,
                values: values(r),
            })
            .collect()
    };
    write_outputs(
        &args.out,
        &runs,
        &traces(|r| &r.velocity),
        &traces(|r| &r.position),
    )?;
    let mut md = format!(
        "# Smooth pursuit as information seeking (seed 3.15, Figure 3.5)\n\nObjective: the target \
         variance σ_Z and Q u² only. ρ = {}, β = {}, γ = {}, Q = {}, target diffusion n = {}, SNR {}.\n\n\
         | start offset (°) | target (°/s) | peak eye velocity (°/s) | catch-up saccade | its peak (ms) | velocity matched (ms) | iterations | status |\n\
         |---|---|---|---|---|---|---|---|\n",
        params.rho, params.beta, params.gamma, params.q, params.target_noise, params.snr
    );
    let ms = |v: Option<f64>| v.map_or("—".to_string(), |x| format!("{x:.0}"));
    for r in &runs {
        md.push_str(&format!(
            "| {} | {} | {:.0} | {} | {} | {} | {} | {:?} |\n",
            r.offset,
            r.target_velocity,
            r.peak_velocity,
            if r.catch_up_saccade { "yes" } else { "no" },
            ms(r.catch_up_at_ms),
            ms(r.matched_at_ms),
            r.iterations,
            r.status
        ));
    }
    md.push_str(
        "\nThe seed: from zero offset the eye reaches the target's 20 °/s about 40 ms after onset and \
         pursues; from 5° at 10 °/s it makes a catch-up saccade (about 150 ms) and then pursues. \
         Curves are labelled by start offset.\n\n![velocity](velocity.svg)\n\n![position](position.svg)\n",
    );
    perceive::io::write_atomic(&args.out.join("report.md"), md.as_bytes())?;
    println!("{md}");
    Ok(())
}

/// Each amplitude's saccade segment T (s): from `--segments-ms` or `--segments` where given,
/// the published relation otherwise.
fn saccade_segments(amplitudes: &[f64], args: &SaccadeArgs) -> Result<Vec<f64>> {
    if let Some(path) = &args.segments {
        let segments = SaccadeSegments::load(path).map_err(anyhow::Error::msg)?;
        return segments
            .for_amplitudes(amplitudes)
            .map_err(|e| anyhow::anyhow!("{}: {e}", path.display()));
    }
    let Some(segments_ms) = &args.segments_ms else {
        return Ok(amplitudes.iter().map(|&a| published_duration(a)).collect());
    };
    let segments = SaccadeSegments {
        amplitudes: amplitudes.iter().map(|a| a.abs()).collect(),
        segments_ms: segments_ms.clone(),
    };
    segments
        .validate()
        .map_err(anyhow::Error::msg)
        .context("--segments-ms")?;
    // in order, one per amplitude (a lookup by value would give repeated amplitudes one T)
    Ok(segments.segments_ms.iter().map(|t| t * 1e-3).collect())
}

fn saccades(args: SaccadeArgs) -> Result<()> {
    let params = read_params(args.params.as_deref(), InfomaxParams::default())?;
    let trials = match &args.recordings {
        Some(p) => perceive::oculomotor::recordings::read_trials(p)?,
        None => Vec::new(),
    };
    let amplitudes: Vec<f64> = if trials.is_empty() {
        args.amplitudes.clone()
    } else {
        trials.iter().map(|t| t.amplitude().abs()).collect()
    };
    check_amplitudes(&amplitudes)?;
    let segments = saccade_segments(&amplitudes, &args)?;
    let trials = if trials.is_empty() {
        MainSequence::default().trials(&amplitudes)?
    } else {
        trials
    };
    let run = SaccadeRun {
        fixation: args.fixation,
        initial_variance: args.initial_variance,
    };
    let results = plan_saccades(&params, &amplitudes, &segments, &trials, run)?;
    let traces = |values: fn(&SaccadeResult) -> &[f64]| -> Vec<Trace<'_>> {
        results
            .iter()
            .map(|r| Trace {
                label: format!("{}°", r.amplitude),
                time_ms: &r.time_ms,
                values: values(r),
            })
            .collect()
    };
    write_outputs(
        &args.out,
        &results,
        &traces(|r| &r.velocity),
        &traces(|r| &r.position),
    )?;
    let md = saccade_report(&args, &params, &results);
    perceive::io::write_atomic(&args.out.join("report.md"), md.as_bytes())?;
    println!("{md}");
    for r in &results {
        eprintln!("{:>4}°: solved in {:.1} ms", r.amplitude, r.solve_ms);
    }
    Ok(())
}

/// `report.md` of `saccades`: the settings, a row per saccade beside the main sequence, the
/// trend of the acceleration share, the recorded trials' errors and the references.
fn saccade_report(args: &SaccadeArgs, params: &InfomaxParams, results: &[SaccadeResult]) -> String {
    let main_sequence = MainSequence::default();
    let mut md = format!(
        "# Infomax saccades (seed Figure 3.3)\n\nρ = {}, β = {}, γ = {}, Q = {}, drive noise {} + {}·u, SNR {}, {}; plant τ1 = {} s, τ2 = {} s; \
         saccade segment T {}, fixation {} s, initial target variance {} deg².\n\n\
         | amplitude (°) | T (ms) | peak velocity (°/s) | duration (ms) | acceleration share | end (°) | σ_Z end (deg²) | iterations | status | main-sequence peak (°/s) | 2.2A+21 (ms) | main-sequence share | share without information (SNR 0) |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
        params.rho, params.beta, params.gamma, params.q, params.c_noise, params.motor_noise, params.snr,
        params.drive_limit.map_or("no drive limit".to_string(), |l| format!("drive limit |u| ≤ {l}°")),
        params.plant.tau1,
        params.plant.tau2,
        if let Some(path) = &args.segments {
            format!("as fitted per amplitude ({})", path.display())
        } else if args.segments_ms.is_some() {
            "as given per amplitude (--segments-ms)".to_string()
        } else {
            "= 2.2 ms/° · A + 21 ms".to_string()
        },
        args.fixation,
        args.initial_variance
    );
    for r in results {
        md.push_str(&format!(
            "| {} | {:.0} | {:.0} | {:.0} | {:.2} | {:.2} | {:.3} | {} | {:?} | {:.0} | {:.0} | {:.2} | {:.2} |\n",
            r.amplitude,
            r.segment_ms,
            r.peak_velocity,
            r.duration_ms,
            r.acceleration_share,
            r.end_position,
            r.end_variance,
            r.iterations,
            r.status,
            main_sequence.peak_velocity(r.amplitude),
            published_duration(r.amplitude) * 1e3,
            main_sequence.acceleration_share(r.amplitude),
            r.share_without_information
        ));
    }
    md.push_str(&share_trend(results, &main_sequence));
    md.push_str(&measured_rows(results));
    md.push_str(
        "\nReferences (the default targets, `oculomotor::MainSequence`): peak velocity in Baloh's form \
         500·(1 − e^(−A/8)) °/s, saturating near 500 °/s for large saccades (Collewijn, Erkelens & \
         Steinman 1988; C = 8° as in Dai et al. 2016's MATLAB code); duration ≈ 2.2 ms/° · A + 21 ms; \
         the acceleration share falls from ≈ 0.45 at 10° to ≈ 0.2 at 50°. Without recordings the \
         velocity RSE is against these profiles. Duration here: velocity above 5 % of its peak.\n\n![velocity](velocity.svg)\n\n![position](position.svg)\n",
    );
    md
}

/// How the acceleration share goes with amplitude, against the main sequence and without
/// information (for three saccades or more).
fn share_trend(results: &[SaccadeResult], main_sequence: &MainSequence) -> String {
    if results.len() <= 2 {
        return String::new();
    }
    let amplitudes: Vec<f64> = results.iter().map(|r| r.amplitude).collect();
    let shares: Vec<f64> = results.iter().map(|r| r.acceleration_share).collect();
    let published: Vec<f64> = amplitudes
        .iter()
        .map(|&a| main_sequence.acceleration_share(a))
        .collect();
    let trend = |rho: f64| if rho < 0.0 { "falls" } else { "rises" };
    let (model, target) = (
        perceive::metrics::spearman(&amplitudes, &shares),
        perceive::metrics::spearman(&amplitudes, &published),
    );
    let without: Vec<f64> = results
        .iter()
        .map(|r| r.share_without_information)
        .collect();
    let uninformed = perceive::metrics::spearman(&amplitudes, &without);
    format!(
        "\nThe acceleration share {} with amplitude (Spearman's ρ {model:+.2}); the main \
         sequence's {} (ρ {target:+.2}); planned without information (SNR 0) it {} (ρ \
         {uninformed:+.2}).\n",
        trend(model),
        trend(target),
        trend(uninformed)
    )
}

/// The recorded trials' velocity errors, when recordings were given.
fn measured_rows(results: &[SaccadeResult]) -> String {
    if !results.iter().any(|r| r.measured.is_some()) {
        return String::new();
    }
    let mut md = String::from("\n| trial | amplitude (°) | velocity RSE (°/s) |\n|---|---|---|\n");
    for r in results {
        if let Some((name, rse)) = &r.measured {
            md.push_str(&format!("| {name} | {:.2} | {rse:.1} |\n", r.amplitude));
        }
    }
    md
}

/// One curve of a figure: its label, times (ms) and values.
struct Trace<'a> {
    label: String,
    time_ms: &'a [f64],
    values: &'a [f64],
}

/// Creates `out` and writes `results.json`, `velocity.svg` and `position.svg`.
fn write_outputs(
    out: &Path,
    results: &impl Serialize,
    velocity: &[Trace<'_>],
    position: &[Trace<'_>],
) -> Result<()> {
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    perceive::io::write_atomic(
        &out.join("results.json"),
        &serde_json::to_vec_pretty(results)?,
    )?;
    plot(&out.join("velocity.svg"), velocity, "eye velocity (deg/s)")?;
    plot(&out.join("position.svg"), position, "eye position (deg)")?;
    Ok(())
}

fn plot(path: &Path, traces: &[Trace<'_>], y_desc: &str) -> Result<()> {
    perceive::report::write_svg(path, (800, 420), |root| {
        let t_max = traces
            .iter()
            .filter_map(|r| r.time_ms.last().copied())
            .fold(1.0, f64::max);
        let (lo, hi) = traces
            .iter()
            .flat_map(|r| r.values.iter().copied())
            .fold((0.0f64, 1.0f64), |(a, b), v| (a.min(v), b.max(v)));
        let mut chart = ChartBuilder::on(root)
            .margin(12)
            .x_label_area_size(36)
            .y_label_area_size(56)
            .build_cartesian_2d(0.0..t_max, lo * 1.05..hi * 1.05)?;
        chart
            .configure_mesh()
            .x_desc("time (ms)")
            .y_desc(y_desc)
            .draw()?;
        for (i, r) in traces.iter().enumerate() {
            let colour = Palette99::pick(i).to_rgba();
            chart
                .draw_series(LineSeries::new(
                    r.time_ms.iter().copied().zip(r.values.iter().copied()),
                    colour.stroke_width(2),
                ))?
                .label(r.label.clone())
                .legend(perceive::report::line_swatch(colour.stroke_width(2)));
        }
        perceive::report::draw_legend(&mut chart, SeriesLabelPosition::UpperRight)?;
        Ok(())
    })
}

//! `perceive-train`: trains the inverse-dynamics experts and the vision gating network.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;
use clap::{Parser, Subcommand};
use perceive_train::config::RunConfig;
use perceive_train::fit::Session;

#[derive(Parser)]
#[command(
    name = "perceive-train",
    version,
    about = "Train inverse-dynamics experts and the vision gating network (burn)"
)]
struct Cli {
    /// More log output (-v info, -vv debug).
    #[arg(short, long, action = clap::ArgAction::Count, global = true)]
    verbose: u8,
    #[command(subcommand)]
    command: Command,
}

/// What every training run takes.
#[derive(clap::Args)]
struct RunArgs {
    /// Run configuration (TOML).
    #[arg(long)]
    config: PathBuf,
    /// Run directory.
    #[arg(long)]
    out: PathBuf,
    /// Continue an interrupted run in `out`.
    #[arg(long)]
    resume: bool,
    /// Stop after this many epochs, keeping the state for --resume (preemptible jobs).
    #[arg(long)]
    pause_after: Option<usize>,
    /// Compute device (flex, wgpu[:N], cuda[:N]); overrides training.device.
    #[arg(long, conflicts_with = "devices")]
    device: Option<String>,
    /// Data-parallel training on these devices, comma-separated (cuda:0,cuda:1; flex,flex
    /// runs CPU workers); the first holds the model. Overrides training.devices.
    #[arg(long, value_delimiter = ',', num_args = 1..)]
    devices: Vec<String>,
    /// Training seed (initial weights, shuffling, validation blocks); overrides
    /// training.seed.
    #[arg(long)]
    seed: Option<u64>,
}

impl RunArgs {
    /// The run configuration with the device override (and the thread count set).
    fn config(&self) -> anyhow::Result<RunConfig> {
        let mut cfg = RunConfig::load(&self.config)?;
        if let Some(d) = &self.device {
            cfg.training.device = d.clone();
            cfg.training.devices.clear();
        }
        if !self.devices.is_empty() {
            cfg.training.devices = self.devices.clone();
        }
        if let Some(seed) = self.seed {
            cfg.training.seed = seed;
        }
        cfg.validate().with_context(|| {
            format!(
                "config {} with the command line's devices",
                self.config.display()
            )
        })?;
        perceive_train::set_threads(cfg.training.threads);
        Ok(cfg)
    }

    fn session(&self) -> Session {
        Session {
            resume: self.resume,
            pause_after: self.pause_after,
        }
    }
}

#[derive(Subcommand)]
enum Command {
    /// Train one expert on recordings (seed Figure 5.6).
    Expert {
        /// Recording(s) (MCAP).
        #[arg(long, required = true, num_args = 1..)]
        dataset: Vec<PathBuf>,
        #[command(flatten)]
        run: RunArgs,
        /// Give the network the rod's length and radius as extra inputs (the baseline to gating).
        #[arg(long)]
        with_features: bool,
        /// Stream the windows from the recordings each epoch (datasets larger than memory);
        /// sets data.stream.
        #[arg(long)]
        stream: bool,
    },
    /// Train the vision gating network over frozen experts (seed Figure 5.7).
    Gating {
        /// Expert run directories, in mixture order.
        #[arg(long, required = true, num_args = 1..)]
        expert: Vec<PathBuf>,
        /// Recordings (the union of the experts' datasets).
        #[arg(long, required = true, num_args = 1..)]
        dataset: Vec<PathBuf>,
        #[command(flatten)]
        run: RunArgs,
    },
    /// Evaluate checkpoints on recordings (Pearson r, nMSE, gate weights) and print a table.
    Evaluate {
        /// Checkpoint run directories.
        #[arg(long, required = true, num_args = 1..)]
        checkpoint: Vec<PathBuf>,
        /// Recordings.
        #[arg(long, required = true, num_args = 1..)]
        dataset: Vec<PathBuf>,
        /// Write `results.json` and `report.md` into this directory.
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Fit EMI's parameters (η_w, η_θ, pooling σ, channel weights) to human fixations by
    /// gradient descent through the differentiable EMI layer (seed chapter 2).
    Emi {
        /// Fixation dataset (stimuli/ with fixations.csv).
        #[arg(long)]
        dataset: PathBuf,
        /// A second dataset scored before and after (not fitted on).
        #[arg(long)]
        held_out: Option<PathBuf>,
        /// Fit configuration (TOML, `EmiFitConfig`); defaults otherwise.
        #[arg(long)]
        config: Option<PathBuf>,
        /// Output directory (report.md, emi.toml, metrics.json, loss.svg).
        #[arg(long)]
        out: PathBuf,
    },
    /// Fit the infomax eye's parameters (seed chapter 3) by gradient descent through a batched
    /// iLQG solve on tensors, beside the core's pattern search from the same start.
    OculomotorFit {
        /// Measured saccades (CSV: trial, time_s, position_deg); without it, the published
        /// main-sequence profiles at --amplitudes.
        #[arg(long)]
        recordings: Option<PathBuf>,
        /// Amplitudes of the main-sequence targets (°), when no recordings are given.
        #[arg(long, value_delimiter = ',', default_value = "5,10,20,30,40,50")]
        amplitudes: Vec<f64>,
        /// Starting parameters (TOML, `InfomaxParams`); defaults otherwise.
        #[arg(long)]
        params: Option<PathBuf>,
        /// Parameters to fit (beta, gamma, q, snr, motor_noise, c_noise).
        #[arg(long, value_delimiter = ',', default_value = "beta,gamma,q,snr")]
        parameters: Vec<String>,
        /// Adam steps.
        #[arg(long, default_value_t = 40)]
        steps: usize,
        /// Adam's learning rate on the log-parameters (annealed to a tenth).
        #[arg(long, default_value_t = 0.2)]
        learning_rate: f64,
        /// How the error is differentiated through the solve.
        #[arg(long, value_enum, default_value = "unrolled")]
        differentiation: perceive_train::oculomotor::Differentiation,
        /// Start each step's solve from the previous step's controls instead of the core's warm
        /// start (faster; the error then depends on the path).
        #[arg(long)]
        warm_start: bool,
        /// Most objective evaluations of the pattern search run beside it.
        #[arg(long, default_value_t = 200)]
        pattern_evaluations: usize,
        /// Output directory (report.md, results.json, fitted.toml, error.svg).
        #[arg(long)]
        out: PathBuf,
    },
}

fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Expert {
            run,
            dataset,
            with_features,
            stream,
        } => expert(&run, &dataset, with_features, stream),
        Command::Gating {
            run,
            expert,
            dataset,
        } => gating(&run, &expert, &dataset),
        Command::Evaluate {
            checkpoint,
            dataset,
            out,
        } => evaluate(&checkpoint, &dataset, out.as_deref()),
        Command::Emi {
            dataset,
            held_out,
            config,
            out,
        } => emi(&dataset, held_out.as_deref(), config.as_deref(), &out),
        Command::OculomotorFit {
            recordings,
            amplitudes,
            params,
            parameters,
            steps,
            learning_rate,
            differentiation,
            warm_start,
            pattern_evaluations,
            out,
        } => oculomotor_fit(
            recordings,
            &amplitudes,
            params,
            &parameters,
            perceive_train::oculomotor::GradientFitSettings {
                steps,
                learning_rate,
                differentiation,
                warm_start,
                ..perceive_train::oculomotor::GradientFitSettings::with_pattern_evaluations(
                    pattern_evaluations,
                )
            },
            &out,
        ),
    }
}

/// `perceive-train expert`: trains an expert and prints its validation figures.
fn expert(
    run: &RunArgs,
    dataset: &[PathBuf],
    with_features: bool,
    stream: bool,
) -> anyhow::Result<()> {
    let (mut cfg, out) = (run.config()?, &run.out);
    cfg.data.stream |= stream;
    let r = perceive_train::expert::train_expert(&cfg, dataset, out, run.session(), with_features)?;
    println!(
        "{}: validation Pearson r {:.4}, nMSE {:.4}{} (best epoch {} of {})",
        out.display(),
        r.network.overall_r,
        r.network.overall_nmse,
        r.physics
            .as_ref()
            .map(|p| format!(
                "; physics model r {:.4}, nMSE {:.4}",
                p.overall_r, p.overall_nmse
            ))
            .unwrap_or_default(),
        r.best_epoch + 1,
        r.epochs
    );
    Ok(())
}

/// `perceive-train gating`: trains the gate over frozen experts and prints its figures.
fn gating(run: &RunArgs, expert: &[PathBuf], dataset: &[PathBuf]) -> anyhow::Result<()> {
    let (cfg, out) = (run.config()?, &run.out);
    let r = perceive_train::gating::train_gating(&cfg, expert, dataset, out, run.session())?;
    println!(
        "{}: validation Pearson r {:.4}, nMSE {:.4} (best epoch {} of {})",
        out.display(),
        r.mixture.overall_r,
        r.mixture.overall_nmse,
        r.best_epoch + 1,
        r.epochs
    );
    for d in &r.per_dataset {
        println!(
            "  {}: weights {:.3?}, r {:.4}",
            d.dataset, d.mean_weights, d.metrics.overall_r
        );
    }
    Ok(())
}

/// `perceive-train evaluate`: every checkpoint on every recording, as a table.
fn evaluate(
    checkpoint: &[PathBuf],
    dataset: &[PathBuf],
    out: Option<&std::path::Path>,
) -> anyhow::Result<()> {
    perceive_train::set_threads(1);
    let mut results = Vec::new();
    for c in checkpoint {
        for d in dataset {
            results.push((c.clone(), perceive_train::gating::evaluate(c, d)?));
        }
    }
    let table = perceive_train::report::evaluation_table(&results);
    println!("{table}");
    if let Some(dir) = out {
        perceive_train::report::write_evaluation(dir, &results)?;
    }
    Ok(())
}

/// `perceive-train emi`: fits EMI's settings to fixations through the differentiable layer.
fn emi(
    dataset: &std::path::Path,
    held_out: Option<&std::path::Path>,
    config: Option<&std::path::Path>,
    out: &std::path::Path,
) -> anyhow::Result<()> {
    let cfg = match config {
        Some(p) => perceive_train::emi::EmiFitConfig::load(p)?,
        None => perceive_train::emi::EmiFitConfig::default(),
    };
    let r = perceive_train::emi::fit(dataset, held_out, &cfg, out)?;
    for (k, b, a) in &r.metrics {
        println!("{k:<10} {b:.4} → {a:.4}");
    }
    println!("wrote {}", out.join("report.md").display());
    Ok(())
}

#[allow(clippy::too_many_arguments)]
fn oculomotor_fit(
    recordings: Option<PathBuf>,
    amplitudes: &[f64],
    params: Option<PathBuf>,
    parameters: &[String],
    mut settings: perceive_train::oculomotor::GradientFitSettings,
    out: &std::path::Path,
) -> anyhow::Result<()> {
    use anyhow::Context as _;
    use perceive::oculomotor::fit::FitParameter;
    use perceive::oculomotor::InfomaxParams;
    settings.parameters = parameters
        .iter()
        .map(|n| FitParameter::parse(n))
        .collect::<Result<Vec<_>, _>>()
        .map_err(anyhow::Error::msg)
        .context("--parameters")?;
    let initial = match &params {
        Some(p) => InfomaxParams::load(p).map_err(anyhow::Error::msg)?,
        None => InfomaxParams::default(),
    };
    let (trials, source) =
        perceive::oculomotor::targets::fit_targets(recordings.as_deref(), amplitudes)
            .map_err(anyhow::Error::msg)?;
    let bar =
        indicatif::ProgressBar::new((settings.steps + settings.pattern.max_evaluations) as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "oculomotor fit [{bar:40}] {pos}/{len} (Adam steps, then pattern evaluations at most) ETA {eta}",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let r = perceive_train::oculomotor::fit(&initial, &trials, &source, &settings, &|| bar.inc(1))?;
    bar.finish_and_clear();
    let md = perceive_train::oculomotor::write_report(out, &r)?;
    println!("{md}");
    println!(
        "wall time: gradient descent {:.1} s ({} batched solves), pattern search {:.1} s ({} evaluations)",
        r.seconds.0,
        r.gradient_steps.len(),
        r.seconds.1,
        r.pattern.evaluations
    );
    Ok(())
}

fn main() -> ExitCode {
    perceive::io::restore_sigpipe();
    let cli = Cli::parse();
    let level = match cli.verbose {
        0 => "warn",
        1 => "info",
        _ => "debug",
    };
    tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env()
                .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new(level)),
        )
        .with_writer(std::io::stderr)
        .init();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

//! `perceive oculomotor saccades`: the infomax eye's saccades (seed 3.4.1, Figure 3.3), one
//! iLQG solve per amplitude in belief space, with the saccade segment T of each amplitude from
//! the published duration relation D ≈ 2.2 ms/° · A + 21 ms. Writes `report.md` (peak velocity,
//! duration, acceleration share, end point, the target variance left, beside the main-sequence
//! references), `results.json`, `velocity.svg` and `position.svg` (Figure 3.3 b, c).

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use clap::{Args, Subcommand};
use plotters::prelude::*;
use rayon::prelude::*;
use serde::Serialize;

use perceive::ilqg::{Settings, Status};
use perceive::oculomotor::{InfomaxParams, InfomaxSaccade, SaccadeTask};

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
    /// Output directory.
    #[arg(short, long)]
    pub out: PathBuf,
}

#[derive(Debug, Serialize)]
struct SaccadeResult {
    amplitude: f64,
    segment_ms: f64,
    peak_velocity: f64,
    duration_ms: f64,
    acceleration_share: f64,
    end_position: f64,
    end_variance: f64,
    iterations: usize,
    status: Status,
    /// Wall time of the solve (printed, not written: outputs are byte-for-byte repeatable).
    #[serde(skip)]
    solve_ms: f64,
    time_ms: Vec<f64>,
    position: Vec<f64>,
    velocity: Vec<f64>,
}

/// Runs `perceive oculomotor`.
pub fn run(args: OculomotorArgs) -> Result<()> {
    match args.command {
        OculomotorCommand::Saccades(a) => saccades(a),
    }
}

fn saccades(args: SaccadeArgs) -> Result<()> {
    let params: InfomaxParams = match &args.params {
        Some(p) => {
            let text =
                std::fs::read_to_string(p).with_context(|| format!("reading {}", p.display()))?;
            toml::from_str(&text).with_context(|| format!("{}: infomax parameters", p.display()))?
        }
        None => InfomaxParams::default(),
    };
    params
        .validate()
        .map_err(anyhow::Error::msg)
        .with_context(|| {
            args.params
                .as_ref()
                .map_or("parameters".into(), |p| p.display().to_string())
        })?;
    if args.amplitudes.is_empty()
        || args
            .amplitudes
            .iter()
            .any(|a| !(a.is_finite() && *a > 0.0 && *a <= 90.0))
    {
        anyhow::bail!(
            "--amplitudes: degrees in (0, 90], got {:?}",
            args.amplitudes
        );
    }
    let results: Vec<SaccadeResult> =
        args.amplitudes
            .par_iter()
            .map(|&amplitude| {
                let task = SaccadeTask {
                    amplitude,
                    duration: (2.2 * amplitude + 21.0) / 1000.0,
                    fixation: args.fixation,
                    initial_variance: args.initial_variance,
                    ..SaccadeTask::default()
                };
                let problem = InfomaxSaccade::new(params.clone(), task.clone())
                    .map_err(anyhow::Error::msg)?;
                let started = std::time::Instant::now();
                let s = problem
                    .solve(&Settings::default())
                    .with_context(|| format!("the {amplitude}° saccade"))?;
                let solve_ms = started.elapsed().as_secs_f64() * 1e3;
                let position: Vec<f64> = s.states.iter().map(|x| x[0]).collect();
                let velocity: Vec<f64> = s.states.iter().map(|x| x[1]).collect();
                let (peak_at, peak) = velocity.iter().copied().enumerate().fold(
                    (0, f64::NEG_INFINITY),
                    |a, (i, v)| if v > a.1 { (i, v) } else { a },
                );
                let threshold = 0.05 * peak;
                let start = velocity.iter().position(|&v| v > threshold).unwrap_or(0);
                let stop = velocity[peak_at..]
                    .iter()
                    .position(|&v| v < threshold)
                    .map_or(velocity.len() - 1, |k| peak_at + k);
                let duration = (stop - start) as f64 * task.dt;
                Ok(SaccadeResult {
                    amplitude,
                    segment_ms: task.duration * 1e3,
                    peak_velocity: peak,
                    duration_ms: duration * 1e3,
                    acceleration_share: (peak_at - start) as f64 / (stop - start).max(1) as f64,
                    end_position: *position.last().unwrap_or(&0.0),
                    end_variance: s.states.last().map_or(f64::NAN, |x| x[3]),
                    iterations: s.history.len(),
                    status: s.status,
                    solve_ms,
                    time_ms: (0..position.len())
                        .map(|k| k as f64 * task.dt * 1e3)
                        .collect(),
                    position,
                    velocity,
                })
            })
            .collect::<Result<_>>()?;
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    perceive::io::write_atomic(
        &args.out.join("results.json"),
        &serde_json::to_vec_pretty(&results)?,
    )?;
    plot(
        &args.out.join("velocity.svg"),
        &results,
        "eye velocity (deg/s)",
        |r| &r.velocity,
    )?;
    plot(
        &args.out.join("position.svg"),
        &results,
        "eye position (deg)",
        |r| &r.position,
    )?;
    let mut md = format!(
        "# Infomax saccades (seed Figure 3.3)\n\nρ = {}, β = {}, γ = {}, Q = {}, drive noise {} + {}·u, SNR {}; plant τ1 = {} s, τ2 = {} s; \
         saccade segment T = 2.2 ms/° · A + 21 ms, fixation {} s, initial target variance {} deg².\n\n\
         | amplitude (°) | T (ms) | peak velocity (°/s) | duration (ms) | acceleration share | end (°) | σ_Z end (deg²) | iterations | status | Baloh peak (°/s) | 2.2A+21 (ms) |\n\
         |---|---|---|---|---|---|---|---|---|---|---|\n",
        params.rho, params.beta, params.gamma, params.q, params.c_noise, params.motor_noise, params.snr,
        params.plant.tau1, params.plant.tau2, args.fixation, args.initial_variance
    );
    for r in &results {
        md.push_str(&format!(
            "| {} | {:.0} | {:.0} | {:.0} | {:.2} | {:.2} | {:.3} | {} | {:?} | {:.0} | {:.0} |\n",
            r.amplitude,
            r.segment_ms,
            r.peak_velocity,
            r.duration_ms,
            r.acceleration_share,
            r.end_position,
            r.end_variance,
            r.iterations,
            r.status,
            600.0 * (1.0 - (-r.amplitude / 6.0).exp()),
            2.2 * r.amplitude + 21.0
        ));
    }
    md.push_str(
        "\nReferences: peak velocity saturating near 500 °/s for large saccades (Collewijn, Erkelens & \
         Steinman 1988); the Baloh form 600·(1 − e^(−A/6)) °/s (Dai et al. 2016 defaults); duration \
         ≈ 2.2 ms/° · A + 21 ms; the acceleration share falls from ≈ 0.45 at 10° to ≈ 0.2 at 50°. \
         Duration here: velocity above 5 % of its peak.\n\n![velocity](velocity.svg)\n\n![position](position.svg)\n",
    );
    perceive::io::write_atomic(&args.out.join("report.md"), md.as_bytes())?;
    println!("{md}");
    for r in &results {
        eprintln!("{:>4}°: solved in {:.1} ms", r.amplitude, r.solve_ms);
    }
    Ok(())
}

fn plot(
    path: &Path,
    results: &[SaccadeResult],
    y_desc: &str,
    series: impl Fn(&SaccadeResult) -> &Vec<f64>,
) -> Result<()> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (800, 420)).into_drawing_area();
        root.fill(&WHITE)?;
        let t_max = results
            .iter()
            .filter_map(|r| r.time_ms.last().copied())
            .fold(1.0, f64::max);
        let (lo, hi) = results
            .iter()
            .flat_map(|r| series(r).iter().copied())
            .fold((0.0f64, 1.0f64), |(a, b), v| (a.min(v), b.max(v)));
        let mut chart = ChartBuilder::on(&root)
            .margin(12)
            .x_label_area_size(36)
            .y_label_area_size(56)
            .build_cartesian_2d(0.0..t_max, lo * 1.05..hi * 1.05)?;
        chart
            .configure_mesh()
            .x_desc("time (ms)")
            .y_desc(y_desc)
            .draw()?;
        for (i, r) in results.iter().enumerate() {
            let colour = Palette99::pick(i).to_rgba();
            chart
                .draw_series(LineSeries::new(
                    r.time_ms.iter().copied().zip(series(r).iter().copied()),
                    colour.stroke_width(2),
                ))?
                .label(format!("{}°", r.amplitude))
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 16, y)], colour.stroke_width(2))
                });
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()?;
        root.present()?;
    }
    perceive::io::write_atomic(path, svg.as_bytes())?;
    Ok(())
}

//! `perceive sim --scenario FILE --object N`: runs a scenario on the simulated pneumatic arm
//! under the baseline cascaded PID and writes `summary.md`, `results.json`, `trace.csv` and a
//! plot of the elbow potentiometer trace (`elbow.svg`).

use std::fmt::Write as _;
use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use clap::Args;
use plotters::prelude::*;

use perceive::experiment::{run_scenario, run_trials, Scenario, Trace, TrialSummary};
use perceive::io::write_atomic;
use perceive::sim::{parse_object, ArmConfig, PneumaticArm};

/// Arguments of `perceive sim`.
#[derive(Debug, Args)]
pub struct SimArgs {
    /// Scenario file (TOML), e.g. scenarios/mounoud_bower.toml.
    #[arg(long)]
    pub scenario: PathBuf,
    /// Rod presented: 1, 2, 3, decoy, 4, or none.
    #[arg(long, default_value = "none")]
    pub object: String,
    /// Arm configuration (TOML).
    #[arg(long, default_value = "robots/pneumatic_arm.toml")]
    pub arm: PathBuf,
    /// Seed of sensor noise, calibration offsets and free motions.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Output directory.
    #[arg(short, long, default_value = "reports/sim")]
    pub out: PathBuf,
    /// Run this many trials (seeds `seed`, `seed + 1`, ...) in parallel across cores and add a
    /// table of their results; the plot and trace are the first trial's.
    #[arg(long, default_value_t = 1)]
    pub trials: u64,
    /// Stream the (first) run to a spawned Rerun viewer: the arm, the rod, the camera's images
    /// and its point cloud.
    #[cfg(feature = "rerun")]
    #[arg(long)]
    pub rerun: bool,
    /// Save that stream to an `.rrd` file instead (open it with `rerun FILE`).
    #[cfg(feature = "rerun")]
    #[arg(long)]
    pub rerun_save: Option<PathBuf>,
}

/// Runs the subcommand.
pub fn run(args: SimArgs) -> Result<()> {
    let object = parse_object(&args.object)?;
    let scenario = Scenario::load(&args.scenario).context("loading the scenario")?;
    let config = ArmConfig::load(&args.arm).context("loading the arm configuration")?;
    if args.trials == 0 {
        bail!("--trials must be at least 1");
    }
    let mut arm = PneumaticArm::new(config.clone(), args.seed)
        .with_context(|| format!("building the arm of {}", args.arm.display()))?;
    let bar = super::progress_bar(1000, "{msg} [{bar:40}] {percent}% ETA {eta}");
    bar.set_message(format!("sim {}", scenario.name));
    let started = std::time::Instant::now();
    let trace = run_scenario(&mut arm, &scenario, object.clone(), args.seed, |f| {
        bar.set_position((f * 1000.0) as u64)
    })
    .with_context(|| format!("running scenario {:?}", scenario.name))?;
    bar.finish_and_clear();
    let wall = started.elapsed().as_secs_f64();
    #[cfg(feature = "rerun")]
    stream_to_viewer(&args, &config, &trace, object.as_ref())?;
    let seeds: Vec<u64> = (1..args.trials)
        .map(|k| args.seed.wrapping_add(k))
        .collect();
    let extra = run_trials(&config, &scenario, object.as_ref(), &seeds)?;
    if !trace.is_finite() {
        bail!("the trace holds non-finite values; nothing written");
    }
    let md = summary(&args, &scenario, object.as_ref(), &trace, &extra);
    let svg = plot_joint(&trace, trace.elbow())?;
    let rms = trace.rms_error(0.0);
    let json = serde_json::json!({
        "scenario": scenario.name,
        "object": object,
        "seed": args.seed,
        "grasp_time_secs": trace.grasp_time_secs,
        "elbow_drop_volts": trace.drop_after_grasp(trace.elbow(), 0.5),
        "rms_error_volts": trace.joints.iter().zip(&rms).map(|(n, e)| (n.clone(), *e)).collect::<std::collections::BTreeMap<_, _>>(),
    });
    write_atomic(&args.out.join("elbow.svg"), svg.as_bytes())?;
    write_atomic(&args.out.join("trace.csv"), trace.to_csv().as_bytes())?;
    write_atomic(
        &args.out.join("results.json"),
        serde_json::to_string_pretty(&json)?.as_bytes(),
    )?;
    write_atomic(&args.out.join("summary.md"), md.as_bytes())?;
    print!("{md}");
    println!(
        "\nfirst trial: {:.1} s simulated in {:.2} s ({:.0}× real time)",
        scenario.duration_secs,
        wall,
        scenario.duration_secs / wall.max(1e-9)
    );
    println!("wrote {}", args.out.join("summary.md").display());
    Ok(())
}

/// The run in the Rerun viewer or its `.rrd` file, when asked.
#[cfg(feature = "rerun")]
fn stream_to_viewer(
    args: &SimArgs,
    config: &ArmConfig,
    trace: &Trace,
    object: Option<&perceive::sim::Rod>,
) -> Result<()> {
    let sink = match (&args.rerun_save, args.rerun) {
        (Some(path), _) => super::viewer::Sink::Save(path),
        (None, true) => super::viewer::Sink::Spawn,
        (None, false) => return Ok(()),
    };
    let urdf = perceive::io::read_text(&config.urdf)
        .with_context(|| format!("reading {}", config.urdf.display()))?;
    super::viewer::stream(sink, &urdf, &config.grasp_frame, trace, object, args.seed)
}

/// `summary.md`: the run, the grasp, the RMS errors per joint and, for several trials, each
/// trial's measures.
fn summary(
    args: &SimArgs,
    scenario: &Scenario,
    object: Option<&perceive::sim::Rod>,
    trace: &Trace,
    extra: &[TrialSummary],
) -> String {
    let drop = trace.drop_after_grasp(trace.elbow(), 0.5);
    let mut md = String::new();
    let _ = writeln!(
        md,
        "# Scenario `{}` on the simulated pneumatic arm\n",
        scenario.name
    );
    let _ = writeln!(
        md,
        "{}. Object: {}. Seed {}. {:.1} s simulated under the cascaded PID (5.6)-(5.8).\n",
        scenario.description,
        object.map_or("none".to_string(), |r| format!(
            "rod {} ({:.1} cm, {:.0} g)",
            r.label,
            r.length_m * 100.0,
            r.mass_kg * 1000.0
        )),
        args.seed,
        scenario.duration_secs,
    );
    if let Some(t) = trace.grasp_time_secs {
        let _ = writeln!(
            md,
            "Grasped at {t:.2} s; elbow drop in the 0.5 s after: {:.3} V.\n",
            drop.unwrap_or(0.0)
        );
    }
    let mut rms = perceive::report::Table::new(["joint", "RMS tracking error (V)"]);
    for (name, e) in trace.joints.iter().zip(trace.rms_error(0.0)) {
        rms.row([name.clone(), format!("{e:.4}")]);
    }
    md.push_str(&rms.to_markdown());
    if !extra.is_empty() {
        let all: Vec<TrialSummary> = std::iter::once(trace.summary(args.seed))
            .chain(extra.iter().copied())
            .collect();
        md.push_str(&trials_section(&all));
    }
    let _ = writeln!(md, "\n![elbow potentiometer](elbow.svg)");
    md
}

/// The trials' table and the elbow drop's mean ± sd.
fn trials_section(all: &[TrialSummary]) -> String {
    let mut md = format!("\n{} trials (run in parallel):\n\n", all.len());
    let mut table =
        perceive::report::Table::new(["seed", "elbow drop after grasp (V)", "mean RMS error (V)"]);
    for t in all {
        let d = t
            .elbow_drop_volts
            .map_or("—".to_string(), |d| format!("{d:.3}"));
        table.row([
            t.seed.to_string(),
            d,
            format!("{:.4}", t.mean_rms_error_volts),
        ]);
    }
    md.push_str(&table.to_markdown());
    let drops: Vec<f64> = all.iter().filter_map(|t| t.elbow_drop_volts).collect();
    if !drops.is_empty() {
        let mean = drops.iter().sum::<f64>() / drops.len() as f64;
        let sd = (drops.iter().map(|d| (d - mean).powi(2)).sum::<f64>()
            / (drops.len().max(2) - 1) as f64)
            .sqrt();
        let _ = writeln!(md, "\nElbow drop: {mean:.3} ± {sd:.3} V (mean ± sd).");
    }
    md
}

fn plot_joint(trace: &Trace, j: usize) -> Result<String> {
    let t = &trace.time_secs;
    let desired = Trace::column(&trace.q_desired_volts, j);
    let measured = Trace::column(&trace.q_volts, j);
    let readings = perceive::report::padded_range(
        &format!("{}: potentiometer readings", trace.joints[j]),
        desired.iter().chain(&measured).copied(),
        0.05,
        0.1,
    )?;
    let t_end = t.last().copied().unwrap_or(1.0).max(1e-3);
    perceive::report::render_svg((900, 400), |root| {
        let mut chart = ChartBuilder::on(root)
            .caption(
                format!("{}: potentiometer (V)", trace.joints[j]),
                ("sans-serif", 18),
            )
            .margin(12)
            .x_label_area_size(36)
            .y_label_area_size(56)
            .build_cartesian_2d(0.0..t_end, readings.clone())?;
        chart
            .configure_mesh()
            .x_desc("time (s)")
            .y_desc("volts")
            .draw()?;
        chart
            .draw_series(LineSeries::new(
                t.iter().copied().zip(desired),
                RED.stroke_width(2),
            ))?
            .label("desired")
            .legend(perceive::report::line_swatch(RED));
        chart
            .draw_series(LineSeries::new(t.iter().copied().zip(measured), BLUE))?
            .label("measured")
            .legend(perceive::report::line_swatch(BLUE));
        if let Some(g) = trace.grasp_time_secs {
            chart
                .draw_series(LineSeries::new(
                    [(g, readings.start), (g, readings.end)],
                    BLACK.mix(0.5),
                ))?
                .label("grasp")
                .legend(perceive::report::line_swatch(BLACK.mix(0.5)));
        }
        perceive::report::draw_legend(&mut chart, SeriesLabelPosition::MiddleRight)?;
        Ok(())
    })
}

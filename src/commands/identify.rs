//! `perceive identify`: the proprioceptive density estimate of seed 4.3.1 on a simulated arm.
//! The arm holds a two-material object (ellipsoids of wood and steel) in its hand and moves it
//! along random excitation trajectories; after each trial the density belief is updated by
//! Bayesian linear regression (4.19). Writes `report.md`, `densities.svg` and `results.json`.

use std::fmt::Write as _;
use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use clap::Args;
use plotters::prelude::*;

use perceive::dynamics::load_urdf_file;
use perceive::experiment::identify::{
    identify_densities, IdentifySettings, MATERIALS, TRUE_DENSITIES,
};
use perceive::io::write_atomic;

/// Arguments of `perceive identify`.
#[derive(Debug, Args)]
pub struct IdentifyArgs {
    /// Robot description.
    #[arg(long, default_value = "robots/human_arm_7dof.urdf")]
    pub urdf: PathBuf,
    /// Joint whose body holds the object.
    #[arg(long, default_value = "wrist_deviation")]
    pub hand_joint: String,
    /// Number of trials.
    #[arg(long, default_value_t = 6)]
    pub trials: usize,
    /// Length of each trial (s), sampled at 100 Hz.
    #[arg(long, default_value_t = 2.0)]
    pub seconds: f64,
    /// Standard deviation of the torque noise (N·m).
    #[arg(long, default_value_t = 0.2)]
    pub noise: f64,
    /// Observation precision η of (4.19) in 1/(N·m)²; by default 1/noise².
    #[arg(long)]
    pub eta: Option<f64>,
    /// Seed of the trajectories and the noise.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Output directory.
    #[arg(short, long, default_value = "reports/identify")]
    pub out: PathBuf,
}

/// Runs the subcommand.
pub fn run(args: IdentifyArgs) -> Result<()> {
    if args.trials == 0 {
        bail!("--trials must be at least 1");
    }
    if !(args.seconds.is_finite() && args.seconds > 0.0) {
        bail!("--seconds {} must be positive", args.seconds);
    }
    if !(args.noise.is_finite() && args.noise > 0.0) {
        bail!("--noise {} must be positive", args.noise);
    }
    let model = load_urdf_file(&args.urdf)
        .with_context(|| format!("loading robot {}", args.urdf.display()))?;
    let hand = model
        .joint_index(&args.hand_joint)
        .with_context(|| format!("no joint {:?} in {}", args.hand_joint, args.urdf.display()))?;
    let settings = IdentifySettings {
        hand,
        trials: args.trials,
        seconds: args.seconds,
        noise: args.noise,
        eta: args.eta.unwrap_or(1.0 / (args.noise * args.noise)),
        seed: args.seed,
    };
    let rows = identify_densities(&model, &settings)?;
    for (t, (mean, sd)) in rows.iter().enumerate() {
        if mean.iter().chain(sd.iter()).any(|v| !v.is_finite()) {
            bail!("the belief after trial {t} is not finite; nothing written");
        }
    }
    let md = report(&args, settings.eta, &rows);
    let svg = plot(&rows)?;
    let json = serde_json::json!({
        "materials": MATERIALS,
        "true_densities": TRUE_DENSITIES,
        "eta": settings.eta,
        "seed": args.seed,
        "trials": rows.iter().map(|(m, s)| serde_json::json!({
            "mean": m.as_slice(), "std_dev": s.as_slice()
        })).collect::<Vec<_>>(),
    });
    write_atomic(&args.out.join("densities.svg"), svg.as_bytes())?;
    write_atomic(
        &args.out.join("results.json"),
        serde_json::to_string_pretty(&json)?.as_bytes(),
    )?;
    write_atomic(&args.out.join("report.md"), md.as_bytes())?;
    print!("{md}");
    println!("\nwrote {}", args.out.join("report.md").display());
    Ok(())
}

/// `report.md`: the run and the belief after each trial beside the truth.
fn report(args: &IdentifyArgs, eta: f64, rows: &[Row]) -> String {
    let mut md = String::new();
    let _ = writeln!(
        md,
        "# Density of a held object from joint torques (seed 4.3.1, eq. 4.19)\n"
    );
    let _ = writeln!(
        md,
        "Robot `{}`, object held by `{}`: a wooden handle and a steel head (two ellipsoids). \
         {} trials of {} s at 100 Hz, torque noise σ = {} N·m, η = {:.4} (N·m)⁻², seed {}.\n",
        args.urdf.display(),
        args.hand_joint,
        args.trials,
        args.seconds,
        args.noise,
        eta,
        args.seed
    );
    let mut table = perceive::report::Table::new([
        "trial".to_string(),
        format!("{} mean ± σ (kg/m³)", MATERIALS[0]),
        format!("{} mean ± σ (kg/m³)", MATERIALS[1]),
    ]);
    for (t, (mean, sd)) in rows.iter().enumerate() {
        let label = if t == 0 {
            "prior".to_string()
        } else {
            t.to_string()
        };
        table.row([
            label,
            format!("{:.1} ± {:.1}", mean[0], sd[0]),
            format!("{:.1} ± {:.1}", mean[1], sd[1]),
        ]);
    }
    table.row([
        "truth".to_string(),
        format!("{:.1}", TRUE_DENSITIES[0]),
        format!("{:.1}", TRUE_DENSITIES[1]),
    ]);
    md.push_str(&table.to_markdown());
    let _ = writeln!(md, "\n![densities](densities.svg)");
    md
}

type Row = perceive::experiment::identify::BeliefRow;

fn plot(rows: &[Row]) -> Result<String> {
    perceive::report::render_svg((900, 420), |root| {
        let panels = root.split_evenly((1, 2));
        for (k, panel) in panels.iter().enumerate() {
            let lo = rows
                .iter()
                .map(|(m, s)| m[k] - 2.0 * s[k])
                .fold(TRUE_DENSITIES[k], f64::min);
            let hi = rows
                .iter()
                .map(|(m, s)| m[k] + 2.0 * s[k])
                .fold(TRUE_DENSITIES[k], f64::max);
            let mut chart = ChartBuilder::on(panel)
                .caption(MATERIALS[k], ("sans-serif", 18))
                .margin(12)
                .x_label_area_size(36)
                .y_label_area_size(60)
                .build_cartesian_2d(-0.3f64..(rows.len() as f64 - 0.7), lo..hi)?;
            chart
                .configure_mesh()
                .x_desc("trial (0 = prior)")
                .y_desc("density (kg/m³)")
                .draw()?;
            let truth = TRUE_DENSITIES[k];
            chart
                .draw_series(LineSeries::new(
                    [(-0.3, truth), (rows.len() as f64 - 0.7, truth)],
                    RED.stroke_width(2),
                ))?
                .label("truth")
                .legend(perceive::report::line_swatch(RED));
            chart.draw_series(rows.iter().enumerate().map(|(t, (m, s))| {
                PathElement::new(
                    [(t as f64, m[k] - 2.0 * s[k]), (t as f64, m[k] + 2.0 * s[k])],
                    BLUE.stroke_width(2),
                )
            }))?;
            chart
                .draw_series(
                    rows.iter()
                        .enumerate()
                        .map(|(t, (m, _))| Circle::new((t as f64, m[k]), 4, BLUE.filled())),
                )?
                .label("posterior mean ± 2σ")
                .legend(|(x, y)| Circle::new((x + 8, y), 4, BLUE.filled()));
            perceive::report::draw_legend(&mut chart, SeriesLabelPosition::MiddleRight)?;
        }
        Ok(())
    })
}

//! `perceive calibrate`: the simulated arm's physics calibrated to the seed's real arm on
//! PID-only figures (`experiment::calibration`): for every candidate line length, supply
//! pressure and valve flow area, the seed's gain procedure, then PID's δ with rods 3 and 4 and the decoy
//! and its ρ holding rod 4, beside the seed's (Tables 5.4, 5.6-5.8). Writes `report.md`,
//! `results.json` and the nearest candidate's arm (`arm.toml`, with the starting gains).

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;

use perceive::experiment::calibration::{
    calibrate, candidate_config, nearest, CalibrationSettings, Candidate, CandidateResult,
    PidFigures,
};
use perceive::experiment::gain_search::AdaptiveSettings;
use perceive::experiment::Scenario;
use perceive::sim::ArmConfig;

/// Arguments of `perceive calibrate`.
#[derive(Debug, Args)]
pub struct CalibrateArgs {
    /// The arm whose physics is calibrated.
    #[arg(long, default_value = "robots/pneumatic_arm.toml")]
    pub arm: PathBuf,
    /// Extra line lengths per chamber to try (m; valves on the body to valves off it: 0-3 m).
    #[arg(long, value_delimiter = ',', default_value = "0,0.5,1,2,3")]
    pub extra_line_m: Vec<f64>,
    /// Supply pressures to try (MPa gauge; a lab's range, PARAMETERS.md §1: 0.4-0.7).
    #[arg(long, value_delimiter = ',', default_value = "0.4,0.5,0.6")]
    pub supply_mpa: Vec<f64>,
    /// Valve flow areas to try (mm², discharge coefficient included; PARAMETERS.md §2: 0.72
    /// for a small solenoid valve to 2.0 for a Festo MPYE-M5, the arm's).
    #[arg(long, value_delimiter = ',', default_value = "0.72,1,1.4,2")]
    pub valve_mm2: Vec<f64>,
    /// Inner diameter of the extra tubing (m): 4 mm, the 6/4 tube of valve manifolds.
    #[arg(long, default_value_t = 0.004)]
    pub inner_diameter_m: f64,
    /// Trials per rod for δ.
    #[arg(long, default_value_t = 6)]
    pub trials: usize,
    /// Trials for ρ.
    #[arg(long, default_value_t = 3)]
    pub tracking_trials: usize,
    /// Seed of the first trial (the gain search's too).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Output directory.
    #[arg(short, long)]
    pub out: PathBuf,
}

/// Runs the subcommand.
pub fn run(args: CalibrateArgs) -> Result<()> {
    anyhow::ensure!(
        args.trials >= 1 && args.tracking_trials >= 1,
        "--trials and --tracking-trials must be at least 1"
    );
    for &v in &args.valve_mm2 {
        anyhow::ensure!(
            v.is_finite() && (0.1..=20.0).contains(&v),
            "--valve-mm2 {v}: an area between 0.1 and 20 mm²"
        );
    }
    for &m in &args.supply_mpa {
        anyhow::ensure!(
            m.is_finite() && (0.1..=1.0).contains(&m),
            "--supply-mpa {m}: a supply between 0.1 and 1 MPa gauge"
        );
    }
    let base = ArmConfig::load(&args.arm).context("loading the arm configuration")?;
    let mut candidates = Vec::new();
    for &l in &args.extra_line_m {
        for &p in &args.supply_mpa {
            for &v in &args.valve_mm2 {
                candidates.push(Candidate {
                    extra_line_m: l,
                    supply_gauge_pa: p * 1e6,
                    valve_area_m2: v * 1e-6,
                });
            }
        }
    }
    let settings = CalibrationSettings {
        candidates,
        inner_diameter_m: args.inner_diameter_m,
        gains: AdaptiveSettings {
            rounds: 4,
            ratio: 2.0,
            alpha: 0.01,
            max_delay: 50,
            skip_rows: 100,
            seed: args.seed,
        },
        grasp_scenario: Scenario::load("scenarios/mounoud_bower.toml".as_ref())
            .context("loading scenarios/mounoud_bower.toml")?,
        tracking_scenario: Scenario::load("scenarios/free_holding_120s.toml".as_ref())
            .context("loading scenarios/free_holding_120s.toml")?,
        trials: args.trials,
        tracking_trials: args.tracking_trials,
        seed: args.seed,
    };
    let bar = super::progress_bar(
        settings.candidates.len() as u64,
        "calibrate [{bar:30}] {pos}/{len} candidates {elapsed} {msg}",
    );
    let results = calibrate(&base, &settings, &|r| {
        bar.set_message(format!(
            "{} m, {} MPa: {}",
            r.candidate.extra_line_m,
            r.candidate.supply_gauge_pa / 1e6,
            r.max_relative_error
                .map_or("blew up".into(), |e| format!("{:.0} %", 100.0 * e))
        ));
        bar.inc(1);
    })?;
    bar.finish_and_clear();
    write(&args, &base, &settings, &results)
}

fn write(
    args: &CalibrateArgs,
    base: &ArmConfig,
    settings: &CalibrationSettings,
    results: &[CandidateResult],
) -> Result<()> {
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    let mut table = perceive::report::Table::new([
        "extra line (m)",
        "supply (MPa gauge)",
        "valve (mm²)",
        "interior gain minima",
        "δ rod 3",
        "δ rod 4",
        "δ decoy",
        "ρ (V²)",
        "largest error",
    ]);
    let seed = PidFigures::SEED;
    table.row([
        "seed (Diego)".to_string(),
        "–".into(),
        "–".into(),
        "–".into(),
        format!("{:.3}", seed.delta_rod_3),
        format!("{:.3}", seed.delta_rod_4),
        format!("{:.3}", seed.delta_decoy),
        format!("{:.4}", seed.rho),
        "–".into(),
    ]);
    for r in results {
        let f = |v: Option<f64>, d: usize| v.map_or("blew up".to_string(), |v| format!("{v:.d$}"));
        table.row([
            format!("{}", r.candidate.extra_line_m),
            format!("{}", r.candidate.supply_gauge_pa / 1e6),
            format!("{}", r.candidate.valve_area_m2 * 1e6),
            format!("{} of {}", r.interior_joints.0, r.interior_joints.1),
            f(r.figures.map(|x| x.delta_rod_3), 3),
            f(r.figures.map(|x| x.delta_rod_4), 3),
            f(r.figures.map(|x| x.delta_decoy), 3),
            f(r.figures.map(|x| x.rho), 4),
            r.max_relative_error
                .map_or("–".into(), |e| format!("{:.0} %", 100.0 * e)),
        ]);
    }
    let chosen = nearest(results);
    let verdict = match chosen.map(|i| &results[i]) {
        Some(r) => {
            let e = r.max_relative_error.unwrap_or(f64::INFINITY);
            let c = candidate_config(base, &r.candidate, settings.inner_diameter_m);
            let mut text = format!(
                "# Written by `perceive calibrate` from {}: the candidate nearest the seed's PID figures\n# (largest relative error {:.0} %).\n",
                args.arm.display(),
                100.0 * e
            );
            let mut c = c;
            c.urdf = std::fs::canonicalize(&c.urdf)
                .with_context(|| format!("finding {}", c.urdf.display()))?;
            text.push_str(&toml::to_string(&c).context("writing the calibrated arm")?);
            perceive::io::write_atomic(&args.out.join("arm.toml"), text.as_bytes())?;
            format!(
                "Nearest the seed: {} m of extra line at {} MPa gauge, valves of {} mm², largest relative error {:.0} % ({}).",
                r.candidate.extra_line_m,
                r.candidate.supply_gauge_pa / 1e6,
                r.candidate.valve_area_m2 * 1e6,
                100.0 * e,
                if e <= 0.3 { "within the 30 % asked" } else { "outside the 30 % asked: the bounds of the candidates are reached" }
            )
        }
        None => "Every candidate blew up under its tuned gains.".to_string(),
    };
    let md = format!(
        "# Calibrating the simulated arm to the seed's PID figures\n\nPer candidate, the seed's gain procedure (Mounoud & Bower, rods 1-3, each joint in isolation, at most four rounds), then PID alone: δ (5.15) with rods 3 and 4 and the decoy over {} trials each, ρ (5.14) holding rod 4 on the 120 s free trajectory over {} trials, the hand left out. Lines: {} mm tubing per chamber beyond the 0.3 m the dead volumes hold, with the transport delay L/c. No learned controller takes part.\n\n{}\n{verdict}\n",
        settings.trials,
        settings.tracking_trials,
        1e3 * settings.inner_diameter_m,
        table.to_markdown()
    );
    perceive::io::write_atomic(&args.out.join("report.md"), md.as_bytes())?;
    perceive::io::write_atomic(
        &args.out.join("results.json"),
        &serde_json::to_vec_pretty(results)?,
    )?;
    println!(
        "{verdict}\nreport in {}",
        args.out.join("report.md").display()
    );
    Ok(())
}

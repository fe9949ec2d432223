//! `perceive tune`: PID gains by grid search (seed 5.2.3), minimising the tracking error ρ of
//! (5.14) with delay penalty α, joint by joint (each joint's grid searched with the others at
//! their best so far), over trials with rods 1-3 only (never the decoy or rod 4, which the
//! experiments hold out). Writes the arm configuration with the chosen gains (`arm.toml`,
//! used by PID and VDNN alike), `report.md` and `gains.json`.

use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use serde::Serialize;

use perceive::control::PidGains;
use perceive::sim::scenario::run_scenario_observed;
use perceive::sim::{rod, ArmConfig, PneumaticArm, Robot, Rod, Scenario, SimError};

/// Arguments of `perceive tune`.
#[derive(Debug, Args)]
pub struct TuneArgs {
    /// Arm configuration to start from.
    #[arg(long, default_value = "robots/pneumatic_arm.toml")]
    pub arm: PathBuf,
    /// Scenario the gains must track.
    #[arg(long, default_value = "scenarios/mounoud_bower.toml")]
    pub scenario: PathBuf,
    /// Rods held in the trials (the seed tunes on objects 1-3 only).
    #[arg(long, num_args = 1.., default_values = ["1", "2", "3"])]
    pub objects: Vec<String>,
    /// Grid of k_p.
    #[arg(long, value_delimiter = ',', default_value = "3,6,9")]
    pub kp: Vec<f64>,
    /// Grid of k_i.
    #[arg(long, value_delimiter = ',', default_value = "1,3,5")]
    pub ki: Vec<f64>,
    /// Grid of k_d.
    #[arg(long, value_delimiter = ',', default_value = "0.1,0.3,0.6")]
    pub kd: Vec<f64>,
    /// Delay penalty α of (5.14), per control period.
    #[arg(long, default_value_t = 0.01)]
    pub alpha: f64,
    /// Longest delay tried (control periods).
    #[arg(long, default_value_t = 50)]
    pub max_delay: usize,
    /// Seed of the trials.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Output directory.
    #[arg(short, long)]
    pub out: PathBuf,
}

#[derive(Debug, Clone, Serialize)]
struct JointResult {
    joint: String,
    before: PidGains,
    after: PidGains,
    rho_before: f64,
    rho_after: f64,
    delay_after: usize,
}

/// ρ of joint `j` averaged over `rods`, or infinity if a trial blows up.
fn objective(
    config: &ArmConfig,
    scenario: &Scenario,
    rods: &[Rod],
    j: usize,
    args: &TuneArgs,
) -> (f64, usize) {
    let mut total = 0.0;
    let mut delay = 0;
    for (k, r) in rods.iter().enumerate() {
        let seed = args.seed + k as u64;
        let Ok(mut arm) = PneumaticArm::new(config.clone(), seed) else {
            return (f64::INFINITY, 0);
        };
        let trace = run_scenario_observed(
            &mut arm,
            scenario,
            Some(r.clone()),
            seed,
            |_| {},
            |_| Ok::<(), SimError>(()),
        );
        // From 1 s on: the first second is the arm leaving its rest pose.
        match trace
            .ok()
            .and_then(|t| t.tracking_error_of(&[j], 100, args.alpha, args.max_delay))
        {
            Some((rho, s)) if rho.is_finite() => {
                total += rho;
                delay = delay.max(s);
            }
            _ => return (f64::INFINITY, 0),
        }
    }
    (total / rods.len() as f64, delay)
}

/// Runs the subcommand.
pub fn run(args: TuneArgs) -> Result<()> {
    for label in &args.objects {
        if label == "decoy" || label == "4" {
            bail!("--objects {label}: the seed tunes on objects 1-3 only; the decoy and rod 4 are held out");
        }
    }
    let rods: Vec<Rod> = args
        .objects
        .iter()
        .map(|l| rod(l).with_context(|| format!("--objects {l:?}: not one of 1, 2, 3")))
        .collect::<Result<_>>()?;
    for (name, grid) in [("--kp", &args.kp), ("--ki", &args.ki), ("--kd", &args.kd)] {
        if grid.is_empty() || grid.iter().any(|v| !(v.is_finite() && *v >= 0.0)) {
            bail!("{name} {grid:?}: the grid needs finite values of at least 0");
        }
    }
    anyhow::ensure!(
        args.alpha.is_finite() && args.alpha >= 0.0,
        "--alpha {} must be at least 0",
        args.alpha
    );
    let scenario = Scenario::load(&args.scenario).context("loading the scenario")?;
    let mut config = ArmConfig::load(&args.arm).context("loading the arm configuration")?;
    let names = PneumaticArm::new(config.clone(), 0)?.joint_names().to_vec();
    let mut grid: Vec<(f64, f64, f64)> = Vec::new();
    for &kp in &args.kp {
        for &ki in &args.ki {
            for &kd in &args.kd {
                grid.push((kp, ki, kd));
            }
        }
    }
    let bar = ProgressBar::new((names.len() * grid.len()) as u64);
    bar.set_style(
        ProgressStyle::with_template("tune {msg} [{bar:40}] {pos}/{len} ETA {eta}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let mut results = Vec::new();
    for (j, name) in names.iter().enumerate() {
        bar.set_message(name.clone());
        let entry = config
            .joint
            .iter()
            .position(|c| &c.name == name)
            .with_context(|| format!("joint {name:?} has no [[joint]] entry"))?;
        let before = config.joint[entry].pid;
        let (rho_before, _) = objective(&config, &scenario, &rods, j, &args);
        let scored: Vec<((f64, usize), PidGains)> = grid
            .par_iter()
            .map(|&(kp, ki, kd)| {
                let gains = PidGains {
                    kp,
                    ki,
                    kd,
                    ..before
                };
                let mut trial = config.clone();
                trial.joint[entry].pid = gains;
                let score = objective(&trial, &scenario, &rods, j, &args);
                bar.inc(1);
                (score, gains)
            })
            .collect();
        // The best grid point; the current gains stay when nothing on the grid beats them.
        let mut best = ((rho_before, 0), before);
        for (score, gains) in scored {
            if score.0 < best.0 .0 {
                best = (score, gains);
            }
        }
        config.joint[entry].pid = best.1;
        results.push(JointResult {
            joint: name.clone(),
            before,
            after: best.1,
            rho_before,
            rho_after: best.0 .0,
            delay_after: best.0 .1,
        });
    }
    bar.finish_and_clear();
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    let urdf = std::fs::canonicalize(&config.urdf)
        .with_context(|| format!("finding {}", config.urdf.display()))?;
    config.urdf = urdf;
    let mut toml_text = format!(
        "# Written by `perceive tune` from {} on {} with rods {:?}: grid kp {:?}, ki {:?}, kd {:?},\n# α = {}, joint by joint (seed 5.2.3).\n",
        args.arm.display(),
        args.scenario.display(),
        args.objects,
        args.kp,
        args.ki,
        args.kd,
        args.alpha
    );
    toml_text.push_str(&toml::to_string(&config).context("writing the tuned configuration")?);
    perceive::io::write_atomic(&args.out.join("arm.toml"), toml_text.as_bytes())?;
    perceive::io::write_atomic(
        &args.out.join("gains.json"),
        &serde_json::to_vec_pretty(&results)?,
    )?;
    let mut md = format!(
        "# PID gains by grid search (seed 5.2.3)\n\nScenario {}, rods {:?}, ρ of (5.14) with α = {} per control period, joint by joint.\n\n| joint | kp, ki, kd before | ρ before | kp, ki, kd after | ρ after | delay (periods) |\n|---|---|---|---|---|---|\n",
        args.scenario.display(),
        args.objects,
        args.alpha
    );
    for r in &results {
        md.push_str(&format!(
            "| {} | {}, {}, {} | {:.5} | {}, {}, {} | {:.5} | {} |\n",
            r.joint,
            r.before.kp,
            r.before.ki,
            r.before.kd,
            r.rho_before,
            r.after.kp,
            r.after.ki,
            r.after.kd,
            r.rho_after,
            r.delay_after
        ));
        println!(
            "{:<20} ρ {:.5} → {:.5}  (kp {}, ki {}, kd {})",
            r.joint, r.rho_before, r.rho_after, r.after.kp, r.after.ki, r.after.kd
        );
    }
    perceive::io::write_atomic(&args.out.join("report.md"), md.as_bytes())?;
    println!("tuned arm in {}", args.out.join("arm.toml").display());
    Ok(())
}

//! `perceive tune`: PID gains by grid search (seed 5.2.3), minimising the tracking error ρ of
//! (5.14) with delay penalty α, joint by joint (each joint's grid searched with the others at
//! their best so far), over trials with rods 1-3 only (never the decoy or rod 4, which the
//! experiments hold out). Writes the arm configuration with the chosen gains (`arm.toml`,
//! used by PID and VDNN alike), `report.md` and `gains.json`.

use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use perceive::control::{search_gains, GainGrid};
use perceive::sim::{rod, ArmConfig, Rod, Scenario};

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
    let scenario = Scenario::load(&args.scenario).context("loading the scenario")?;
    let config = ArmConfig::load(&args.arm).context("loading the arm configuration")?;
    let grid = GainGrid {
        kp: args.kp.clone(),
        ki: args.ki.clone(),
        kd: args.kd.clone(),
        alpha: args.alpha,
        max_delay: args.max_delay,
        // From 1 s on: the first second is the arm leaving its rest pose.
        skip_rows: 100,
        seed: args.seed,
    };
    let joints = config.joint.len();
    let bar = ProgressBar::new((joints * args.kp.len() * args.ki.len() * args.kd.len()) as u64);
    bar.set_style(
        ProgressStyle::with_template("tune [{bar:40}] {pos}/{len} grid points ETA {eta}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let (mut config, results) = search_gains(&config, &scenario, &rods, &grid, &|| bar.inc(1))?;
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

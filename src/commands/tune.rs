//! `perceive tune`: PID gains by grid search (seed 5.2.3), minimising the tracking error ρ of
//! (5.14) with delay penalty α, joint by joint (each joint's grid searched with the others at
//! their best so far), over trials with rods 1-3 only (never the decoy or rod 4, which the
//! experiments hold out). Writes the arm configuration with the chosen gains (`arm.toml`,
//! used by PID and VDNN alike), `report.md` and `gains.json`.
//!
//! On a cluster the search runs joint by joint: `perceive tune --joint J --shard K/N [--after
//! STAGE] -o PARTS` scores shard K's share of joint J's grid, and `perceive tune-merge PARTS
//! -o STAGE` picks joint J's gains, writing `STAGE/stage.json` for joint J + 1, or after the
//! last joint the same outputs, byte for byte, as one unsharded `perceive tune`.

use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use perceive::experiment::gain_search::{self, merge_parts, score_points, PART_FORMAT};
use perceive::experiment::Scenario;
use perceive::experiment::{search_gains, GainGrid, JointGains, TunePart, TuneSettings, TuneStage};
use perceive::shard::Shard;
use perceive::sim::{rod, ArmConfig, Rod};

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
    /// Score only shard K of N (K from 0) of one joint's grid and write the part,
    /// `OUT/part-K-of-N.json`, for `perceive tune-merge`.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<String>,
    /// With --shard: the joint whose grid is scored (0 for the first); checked against the
    /// stage.
    #[arg(long, requires = "shard")]
    pub joint: Option<usize>,
    /// With --shard: the directory whose `stage.json` (written by `tune-merge`) holds the
    /// gains chosen for the joints before.
    #[arg(long, requires = "shard")]
    pub after: Option<PathBuf>,
    /// Output directory (with --shard, of the part).
    #[arg(short, long)]
    pub out: PathBuf,
}

/// Arguments of `perceive tune-merge`.
#[derive(Debug, Args)]
pub struct TuneMergeArgs {
    /// Part files, or directories whose `part-*.json` files are taken.
    #[arg(required = true)]
    pub parts: Vec<PathBuf>,
    /// Output directory: the next stage, or after the last joint the tuned arm and report.
    #[arg(short, long)]
    pub out: PathBuf,
}

/// The rods, scenario, starting configuration and grid of a search.
fn load(settings: &TuneSettings) -> Result<(Vec<Rod>, Scenario, ArmConfig, GainGrid)> {
    for label in &settings.objects {
        if label == "decoy" || label == "4" {
            bail!("--objects {label}: the seed tunes on objects 1-3 only; the decoy and rod 4 are held out");
        }
    }
    let rods: Vec<Rod> = settings
        .objects
        .iter()
        .map(|l| rod(l).with_context(|| format!("--objects {l:?}: not one of 1, 2, 3")))
        .collect::<Result<_>>()?;
    let scenario = Scenario::load(settings.scenario.as_ref()).context("loading the scenario")?;
    let config = ArmConfig::load(settings.arm.as_ref()).context("loading the arm configuration")?;
    let grid = settings.grid();
    gain_search::check_grid(&grid, &rods)?;
    Ok((rods, scenario, config, grid))
}

/// Runs the subcommand.
pub fn run(args: TuneArgs) -> Result<()> {
    let settings = TuneSettings {
        arm: args.arm.display().to_string(),
        scenario: args.scenario.display().to_string(),
        objects: args.objects.clone(),
        kp: args.kp.clone(),
        ki: args.ki.clone(),
        kd: args.kd.clone(),
        alpha: args.alpha,
        max_delay: args.max_delay,
        seed: args.seed,
    };
    let (rods, scenario, config, grid) = load(&settings)?;
    if let Some(shard) = &args.shard {
        return run_shard(
            &args,
            Shard::parse(shard)?,
            settings,
            &rods,
            &scenario,
            config,
            &grid,
        );
    }
    let points = grid.kp.len() * grid.ki.len() * grid.kd.len();
    let bar = ProgressBar::new((config.joint.len() * points) as u64);
    bar.set_style(
        ProgressStyle::with_template("tune [{bar:40}] {pos}/{len} grid points ETA {eta}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let (config, results) = search_gains(&config, &scenario, &rods, &grid, &|| bar.inc(1))?;
    bar.finish_and_clear();
    write_outputs(&settings, config, &results, &args.out)
}

/// `tune --shard`: this shard's share of the next joint's grid into `OUT/part-K-of-N.json`.
fn run_shard(
    args: &TuneArgs,
    shard: Shard,
    settings: TuneSettings,
    rods: &[Rod],
    scenario: &Scenario,
    config: ArmConfig,
    grid: &GainGrid,
) -> Result<()> {
    let stage = match &args.after {
        Some(dir) => read_stage(dir, &settings)?,
        None => TuneStage {
            settings,
            config,
            results: Vec::new(),
        },
    };
    let j = stage.results.len();
    let joints = gain_search::joint_names(&stage.config)?.len();
    anyhow::ensure!(
        j < joints,
        "every joint of the arm is tuned: run `perceive tune-merge`"
    );
    if let Some(asked) = args.joint {
        let hint = match asked.checked_sub(1) {
            Some(before) => format!("give --after the stage tune-merge wrote for joint {before}"),
            None => "joint 0 takes no --after".into(),
        };
        anyhow::ensure!(
            asked == j,
            "--joint {asked}: the stage's next joint is {j} ({hint})"
        );
    }
    let indices: Vec<usize> = (0..gain_search::grid_points(grid).len())
        .filter(|&p| shard.takes(p))
        .collect();
    let bar = ProgressBar::new(indices.len() as u64);
    let (at_before, scored) =
        score_points(&stage.config, scenario, rods, j, grid, &indices, &|| {
            bar.inc(1)
        })?;
    bar.finish_and_clear();
    let part = TunePart {
        stage,
        at_before,
        scored,
    };
    let path = perceive::shard::write_part(&args.out, PART_FORMAT, shard, &part)?;
    println!("joint {j}, shard {shard}: {}", path.display());
    Ok(())
}

/// The stage `tune-merge` wrote in `dir`, which must be of the search of `settings`.
fn read_stage(dir: &std::path::Path, settings: &TuneSettings) -> Result<TuneStage> {
    let path = dir.join("stage.json");
    let bytes = perceive::io::read_bounded(&path, perceive::io::MAX_INPUT_BYTES)
        .with_context(|| format!("reading {}", path.display()))?;
    let stage: TuneStage = serde_json::from_slice(&bytes).map_err(|e| {
        anyhow::anyhow!(
            "{}: not a stage written by `perceive tune-merge`: {e}",
            path.display()
        )
    })?;
    anyhow::ensure!(
        stage.settings == *settings,
        "{}: a stage of another search (its arm, scenario, rods, grid, α or seed differ)",
        path.display()
    );
    Ok(stage)
}

/// Runs `perceive tune-merge`.
pub fn merge(args: TuneMergeArgs) -> Result<()> {
    let parts = perceive::shard::read_parts::<TunePart>(&args.parts, PART_FORMAT)?;
    let stage = merge_parts(&parts)?;
    let joints = gain_search::joint_names(&stage.config)?.len();
    let j = stage.results.len();
    if j < joints {
        let path = args.out.join("stage.json");
        perceive::io::write_atomic(&path, &serde_json::to_vec(&stage)?)?;
        println!(
            "joint {} tuned; next: perceive tune … --joint {j} --after {}",
            j - 1,
            args.out.display()
        );
        return Ok(());
    }
    write_outputs(&stage.settings, stage.config, &stage.results, &args.out)
}

/// Writes the tuned arm, `gains.json` and `report.md` into `out`.
fn write_outputs(
    settings: &TuneSettings,
    mut config: ArmConfig,
    results: &[JointGains],
    out: &std::path::Path,
) -> Result<()> {
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let urdf = std::fs::canonicalize(&config.urdf)
        .with_context(|| format!("finding {}", config.urdf.display()))?;
    config.urdf = urdf;
    let mut toml_text = format!(
        "# Written by `perceive tune` from {} on {} with rods {:?}: grid kp {:?}, ki {:?}, kd {:?},\n# α = {}, joint by joint (seed 5.2.3).\n",
        settings.arm,
        settings.scenario,
        settings.objects,
        settings.kp,
        settings.ki,
        settings.kd,
        settings.alpha
    );
    toml_text.push_str(&toml::to_string(&config).context("writing the tuned configuration")?);
    perceive::io::write_atomic(&out.join("arm.toml"), toml_text.as_bytes())?;
    perceive::io::write_atomic(
        &out.join("gains.json"),
        &serde_json::to_vec_pretty(results)?,
    )?;
    let mut md = format!(
        "# PID gains by grid search (seed 5.2.3)\n\nScenario {}, rods {:?}, ρ of (5.14) with α = {} per control period, joint by joint.\n\n| joint | kp, ki, kd before | ρ before | kp, ki, kd after | ρ after | delay (periods) |\n|---|---|---|---|---|---|\n",
        settings.scenario,
        settings.objects,
        settings.alpha
    );
    for r in results {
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
    perceive::io::write_atomic(&out.join("report.md"), md.as_bytes())?;
    println!("tuned arm in {}", out.join("arm.toml").display());
    Ok(())
}

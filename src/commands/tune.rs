//! `perceive tune`: PID gains by grid search (seed 5.2.3), minimising the tracking error ρ of
//! (5.14) with delay penalty α, joint by joint (each joint's grid searched with the others at
//! their best so far), over trials with rods 1-3 only (never the decoy or rod 4, which the
//! experiments hold out). Writes the arm configuration with the chosen gains (`arm.toml`,
//! used by PID and VDNN alike), `report.md` and `gains.json`.
//!
//! `--adaptive` runs the seed's procedure instead: each joint in isolation, its grids adapted
//! by a written rule until the minimum is interior (at most `--rounds` rounds; see
//! `gain_search::AdaptiveSettings`), and writes each joint's rounds as well (`rounds.json` and
//! the report's table).
//!
//! On a cluster the fixed-grid search runs joint by joint: `perceive tune --joint J --shard K/N [--after
//! STAGE] -o PARTS` scores shard K's share of joint J's grid, and `perceive tune-merge PARTS
//! -o STAGE` picks joint J's gains, writing `STAGE/stage.json` for joint J + 1, or after the
//! last joint the same outputs, byte for byte, as one unsharded `perceive tune`.

use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use perceive::experiment::gain_search::{
    self, adaptive_search, merge_parts, score_points, AdaptiveJoint, AdaptiveSettings, PART_FORMAT,
};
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
    /// The seed's procedure: each joint in isolation on grids around the arm's gains, adapted
    /// until the minimum is interior (--kp, --ki and --kd are not used).
    #[arg(long, conflicts_with = "shard")]
    pub adaptive: bool,
    /// With --adaptive: most rounds per joint.
    #[arg(long, default_value_t = 4, requires = "adaptive")]
    pub rounds: usize,
    /// With --adaptive: the first rounds' ratio between neighbouring grid values.
    #[arg(long, default_value_t = 2.0, requires = "adaptive")]
    pub ratio: f64,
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
    if args.adaptive {
        let adaptive = AdaptiveSettings {
            rounds: args.rounds,
            ratio: args.ratio,
            alpha: args.alpha,
            max_delay: args.max_delay,
            skip_rows: grid.skip_rows,
            seed: args.seed,
        };
        let bar = ProgressBar::new_spinner();
        bar.set_style(
            ProgressStyle::with_template("tune (adaptive) {spinner} {pos} points scored {elapsed}")
                .unwrap_or_else(|_| ProgressStyle::default_spinner()),
        );
        let (config, joints) =
            adaptive_search(&config, &scenario, &rods, &adaptive, &|| bar.inc(1))?;
        bar.finish_and_clear();
        let results: Vec<JointGains> = joints.iter().map(|j| j.gains.clone()).collect();
        return write_outputs(
            &settings,
            config,
            &results,
            Some((&adaptive, &joints)),
            &args.out,
        );
    }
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
    write_outputs(&settings, config, &results, None, &args.out)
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
    write_outputs(
        &stage.settings,
        stage.config,
        &stage.results,
        None,
        &args.out,
    )
}

/// Writes the tuned arm, `gains.json` and `report.md` into `out` (and, for the adaptive
/// search, `rounds.json` and its rounds in the report).
fn write_outputs(
    settings: &TuneSettings,
    mut config: ArmConfig,
    results: &[JointGains],
    adaptive: Option<(&AdaptiveSettings, &[AdaptiveJoint])>,
    out: &std::path::Path,
) -> Result<()> {
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let urdf = std::fs::canonicalize(&config.urdf)
        .with_context(|| format!("finding {}", config.urdf.display()))?;
    config.urdf = urdf;
    let procedure = match adaptive {
        Some((a, _)) => format!(
            "each joint in isolation, grids adapted from the arm's gains (ratio {}, at most {} rounds)",
            a.ratio, a.rounds
        ),
        None => format!(
            "grid kp {:?}, ki {:?}, kd {:?}, joint by joint",
            settings.kp, settings.ki, settings.kd
        ),
    };
    let mut toml_text = format!(
        "# Written by `perceive tune` from {} on {} with rods {:?}: {procedure},\n# α = {} (seed 5.2.3).\n",
        settings.arm, settings.scenario, settings.objects, settings.alpha
    );
    toml_text.push_str(&toml::to_string(&config).context("writing the tuned configuration")?);
    perceive::io::write_atomic(&out.join("arm.toml"), toml_text.as_bytes())?;
    perceive::io::write_atomic(
        &out.join("gains.json"),
        &serde_json::to_vec_pretty(results)?,
    )?;
    let mut md = format!(
        "# PID gains by grid search (seed 5.2.3)\n\nScenario {}, rods {:?}, ρ of (5.14) with α = {} per control period; {procedure}.\n\n| joint | kp, ki, kd before | ρ before | kp, ki, kd after | ρ after | delay (periods) |\n|---|---|---|---|---|---|\n",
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
    if let Some((_, joints)) = adaptive {
        md.push_str(&adaptive_rounds(joints));
        perceive::io::write_atomic(
            &out.join("rounds.json"),
            &serde_json::to_vec_pretty(joints)?,
        )?;
    }
    perceive::io::write_atomic(&out.join("report.md"), md.as_bytes())?;
    println!("tuned arm in {}", out.join("arm.toml").display());
    Ok(())
}

/// The adaptive search's rounds per joint, and which joints ended at a border.
fn adaptive_rounds(joints: &[AdaptiveJoint]) -> String {
    let mut table = perceive::report::Table::new([
        "joint",
        "round",
        "kp grid",
        "ki grid",
        "kd grid",
        "best",
        "ρ",
        "at border",
        "then",
    ]);
    let grid = |g: &[f64; 3]| {
        g.iter()
            .map(|v| format!("{v:.3}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    for j in joints {
        for (k, r) in j.rounds.iter().enumerate() {
            table.row([
                j.gains.joint.clone(),
                (k + 1).to_string(),
                grid(&r.grids[0]),
                grid(&r.grids[1]),
                grid(&r.grids[2]),
                grid(&r.best),
                format!("{:.5}", r.rho),
                if r.at_border.is_empty() {
                    "–".to_string()
                } else {
                    r.at_border.join(", ")
                },
                r.step.clone(),
            ]);
        }
    }
    let border: Vec<&str> = joints
        .iter()
        .filter(|j| !j.interior)
        .map(|j| j.gains.joint.as_str())
        .collect();
    format!(
        "\n## The adaptive search's rounds\n\nEach joint in isolation (the others at their starting gains): three-value grids around a centre; a minimum at a border moves the centre to it, an interior one is refined once (ratio √r) and ends the search.\n\n{}\n{}\n",
        table.to_markdown(),
        if border.is_empty() {
            "Every joint's minimum is interior.".to_string()
        } else {
            format!("Kept at a border after the last round: {}.", border.join(", "))
        }
    )
}

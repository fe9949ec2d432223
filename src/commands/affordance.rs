//! `perceive affordance`: the inertial-affordance simulations of seed chapter 4 on the 7-DoF arm.
//!
//! - `sim1`: Mounoud & Bower's rods (Figures 4.3, 4.4); `sim2`: centre of mass (Figures 4.6, 4.7);
//!   `sim3` / `sim4`: grasp choice for hammering / tapping (Figures 4.10, 4.11); `sensitivity`:
//!   the learning index under noise (Figure 4.12); `all`: every one of them into one report.
//! - Each writes `results.json`, `report.md` and its figures as SVG into `--out`.
//! - On a cluster, `sensitivity --shard K/N -o DIR` runs one shard of the sweep into
//!   `DIR/part-K-of-N.json`, and `merge DIR -o OUT` writes the same report as one whole run.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use clap::{Args, Subcommand};
use plotters::prelude::*;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use perceive::affordance::grasp::{Grasp, GraspLearning, TaskLearning};
use perceive::affordance::sensitivity::{self, NoisySignal, SensitivityResult};
use perceive::affordance::{AffordanceConfig, Lab, Sequence};

/// Arguments of `perceive affordance`.
#[derive(Debug, Args)]
pub struct AffordanceArgs {
    /// What to run.
    #[command(subcommand)]
    pub command: AffordanceCommand,
}

/// The `affordance` subcommands.
#[derive(Debug, Subcommand)]
pub enum AffordanceCommand {
    /// Simulation I: rods of one material by length, then a light decoy (Figures 4.3, 4.4).
    Sim1(RunArgs),
    /// Simulation II: equal masses, different centres of mass (Figures 4.6, 4.7).
    Sim2(RunArgs),
    /// Simulation III: the grasp for hammering with a novel tool (Figure 4.10).
    Sim3(RunArgs),
    /// Simulation IV: the grasp for tapping with the same tool (Figure 4.11).
    Sim4(RunArgs),
    /// The learning index under acceleration, torque and geometry noise (Figure 4.12).
    Sensitivity(SensitivityArgs),
    /// All of the above, with one report.
    All(RunArgs),
    /// Merge the parts of a sharded `sensitivity` run into its report.
    Merge(MergeArgs),
}

/// Arguments of `perceive affordance sensitivity`.
#[derive(Debug, Args)]
pub struct SensitivityArgs {
    /// Configuration, seed and output directory.
    #[command(flatten)]
    pub run: RunArgs,
    /// Run only shard K of N (K from 0) and write its part, `OUT/part-K-of-N.json`, for
    /// `perceive affordance merge`.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<String>,
}

/// Arguments of `perceive affordance merge`.
#[derive(Debug, Args)]
pub struct MergeArgs {
    /// Part files, or directories whose `part-*.json` files are taken.
    #[arg(required = true)]
    pub parts: Vec<PathBuf>,
    /// Output directory of the report.
    #[arg(short, long)]
    pub out: PathBuf,
}

/// Arguments shared by every simulation.
#[derive(Debug, Args)]
pub struct RunArgs {
    /// Configuration (TOML, `AffordanceConfig`); the documented defaults otherwise.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Seed of every random draw (sensor noise, sampled densities).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Output directory.
    #[arg(short, long)]
    pub out: PathBuf,
}

/// Runs `perceive affordance`.
pub fn run(args: AffordanceArgs) -> Result<()> {
    let (which, a) = match args.command {
        AffordanceCommand::Sim1(a) => (Which::Sim1, a),
        AffordanceCommand::Sim2(a) => (Which::Sim2, a),
        AffordanceCommand::Sim3(a) => (Which::Sim3, a),
        AffordanceCommand::Sim4(a) => (Which::Sim4, a),
        AffordanceCommand::Sensitivity(SensitivityArgs { run, shard: None }) => {
            (Which::Sensitivity, run)
        }
        AffordanceCommand::Sensitivity(SensitivityArgs {
            run,
            shard: Some(shard),
        }) => return sensitivity_shard(&run, &shard),
        AffordanceCommand::All(a) => (Which::All, a),
        AffordanceCommand::Merge(m) => return merge(&m),
    };
    let config = match &a.config {
        Some(p) => AffordanceConfig::read(p)?,
        None => AffordanceConfig::default(),
    };
    let lab = config.lab()?;
    std::fs::create_dir_all(&a.out).with_context(|| format!("creating {}", a.out.display()))?;
    let mut sections = Vec::new();
    if matches!(which, Which::Sim1 | Which::All) {
        sections.push(sim1(&config, &lab, a.seed, &sub(&a.out, which, "sim1")?)?);
    }
    if matches!(which, Which::Sim2 | Which::All) {
        sections.push(sim2(&config, &lab, a.seed, &sub(&a.out, which, "sim2")?)?);
    }
    if matches!(which, Which::Sim3 | Which::Sim4 | Which::All) {
        let learning = config
            .grasp
            .run(&lab, &config.sim2, |i| {
                ChaCha8Rng::seed_from_u64(a.seed.wrapping_add(100 + i as u64))
            })
            .context("simulations III-IV")?;
        for (k, name) in [(0, "sim3"), (1, "sim4")] {
            let wanted = match which {
                Which::Sim3 => k == 0,
                Which::Sim4 => k == 1,
                _ => true,
            };
            if wanted {
                sections.push(grasp_section(&learning, k, &sub(&a.out, which, name)?)?);
            }
        }
    }
    if matches!(which, Which::Sensitivity | Which::All) {
        sections.push(sensitivity(
            &config,
            &lab,
            a.seed,
            &sub(&a.out, which, "sensitivity")?,
        )?);
    }
    if which == Which::All {
        perceive::io::write_atomic(&a.out.join("report.md"), whole_report(&sections).as_bytes())?;
    }
    println!("{}", a.out.join("report.md").display());
    Ok(())
}

/// The report of `affordance all`: every simulation's section, one heading level down.
fn whole_report(sections: &[String]) -> String {
    let mut md = String::from(
        "# Visual perception of inertial affordances (seed chapter 4)\n\n\
         The 7-DoF arm (`robots/human_arm_7dof.urdf`), RK4 on the articulated-body dynamics, a \
         receding-horizon minimum-angular-acceleration controller through the internal model, \
         and Bayesian density regression (4.19).\n\n",
    );
    for s in sections {
        md.push_str(&perceive::report::nest_headings(s.lines(), 1));
        md.push('\n');
    }
    md
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Which {
    Sim1,
    Sim2,
    Sim3,
    Sim4,
    Sensitivity,
    All,
}

/// The directory for one simulation: `out` itself, or `out/name` under `all`.
fn sub(out: &Path, which: Which, name: &str) -> Result<PathBuf> {
    let dir = if which == Which::All {
        out.join(name)
    } else {
        out.to_path_buf()
    };
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    Ok(dir)
}

fn write_json(dir: &Path, value: &impl Serialize) -> Result<()> {
    perceive::io::write_atomic(
        &dir.join("results.json"),
        &serde_json::to_vec_pretty(value)?,
    )?;
    Ok(())
}

/// Writes `report.md` and returns it with its figure links prefixed by the directory name, for
/// the combined report of `all`.
fn write_report(dir: &Path, md: String) -> Result<String> {
    perceive::io::write_atomic(&dir.join("report.md"), md.as_bytes())?;
    let name = dir.file_name().map(|n| n.to_string_lossy().to_string());
    Ok(match name {
        Some(n) => md.replace("](", &format!("]({n}/")),
        None => md,
    })
}

fn sim1(config: &AffordanceConfig, lab: &Lab, seed: u64, dir: &Path) -> Result<String> {
    let s = config
        .sim1
        .run(lab, &mut ChaCha8Rng::seed_from_u64(seed))
        .context("simulation I")?;
    write_json(dir, &s)?;
    sequence_figures(dir, &s)?;
    let k = s.trials.len() - 1;
    let mut md = format!(
        "# Simulation I: Mounoud & Bower's rods (seed 4.4.1)\n\n{} training rods of {} in order of \
         length, then a decoy of the last's look at {} kg/m³. η = {:e}, prior N({}, {}²) kg/m³.\n\n",
        k, config.sim1.material.name, config.sim1.decoy_density, config.sim1.eta,
        config.sim1.prior_mean, config.sim1.prior_sd
    );
    md.push_str(&sequence_table(&s));
    let drops: Vec<f64> = s.trials[..k].iter().map(|t| t.displacement.abs()).collect();
    let falling = drops.windows(2).all(|w| w[1] < w[0]);
    let decoy = s.trials[k].displacement;
    md.push_str(&format!(
        "\nSeed findings: the drop falls from trial to trial although the rods get heavier — **{}** \
         ({}); the decoy is lifted above the target — **{}** ({:+.1} cm, trial {k}: {:+.1} cm).\n\n\
         ![belief](belief.svg)\n\n![displacement](displacement.svg)\n\n![decoy](decoy.svg)\n",
        yes(falling),
        drops.iter().map(|d| format!("{:.1}", d * 100.0)).collect::<Vec<_>>().join(" → ") + " cm",
        yes(decoy > 0.0 && decoy > s.trials[k - 1].displacement),
        decoy * 100.0,
        s.trials[k - 1].displacement * 100.0
    ));
    write_report(dir, md)
}

fn sim2(config: &AffordanceConfig, lab: &Lab, seed: u64, dir: &Path) -> Result<String> {
    let s = config
        .sim2
        .run(lab, &mut ChaCha8Rng::seed_from_u64(seed))
        .context("simulation II")?;
    write_json(dir, &s)?;
    sequence_figures(dir, &s)?;
    let k = s.trials.len() - 1;
    // the belief after the last training trial, before the decoy misleads it
    let last = s.beliefs[k].clone();
    let mut md = format!(
        "# Simulation II: centre of mass (seed 4.4.2)\n\nObject 1 (wood-wood-steel) and object 2 \
         (steel-wood-wood), {} times each in alternation, then the decoy (object 1's colours, \
         object 2's materials). η = {:e}.\n\n",
        config.sim2.repeats, config.sim2.eta
    );
    md.push_str(&sequence_table(&s));
    let learned: Vec<String> = s
        .materials
        .iter()
        .enumerate()
        .map(|(i, m)| {
            format!(
                "{m} {:.0} ± {:.0} (true {:.0})",
                last.mean[i], last.sd[i], s.true_densities[i]
            )
        })
        .collect();
    md.push_str(&format!(
        "\nSeed findings: both densities are learned though neither material is shown alone — {} \
         after trial {k}; the decoy is over-lifted — **{}** ({:+.1} cm against trial {k}'s {:+.1} cm).\n\n\
         ![belief](belief.svg)\n\n![displacement](displacement.svg)\n\n![decoy](decoy.svg)\n",
        learned.join(", "),
        yes(s.trials[k].displacement > s.trials[k - 1].displacement.abs()),
        s.trials[k].displacement * 100.0,
        s.trials[k - 1].displacement * 100.0
    ));
    write_report(dir, md)
}

fn yes(b: bool) -> &'static str {
    if b {
        "yes"
    } else {
        "no"
    }
}

fn sequence_table(s: &Sequence) -> String {
    let mut md = String::from("| trial | object | true mass (kg) | believed mass (kg) | displacement (cm) | belief after (kg/m³) |\n|---|---|---|---|---|---|\n");
    md.push_str(&format!("| 0 | prior | | | | {} |\n", belief_cell(s, 0)));
    for (i, t) in s.trials.iter().enumerate() {
        md.push_str(&format!(
            "| {} | {} | {:.3} | {:.3} | {:+.2} | {} |\n",
            i + 1,
            t.object,
            t.true_mass,
            t.believed_mass,
            t.displacement * 100.0,
            belief_cell(s, i + 1)
        ));
    }
    md
}

fn belief_cell(s: &Sequence, k: usize) -> String {
    s.materials
        .iter()
        .enumerate()
        .map(|(i, m)| {
            format!(
                "{m} {:.0} ± {:.0}",
                s.beliefs[k].mean[i], s.beliefs[k].sd[i]
            )
        })
        .collect::<Vec<_>>()
        .join(", ")
}

/// `belief.svg` (mean ± σ per trial against the truth), `displacement.svg` (|displacement| per
/// trial), `decoy.svg` (height through time of the last training trial and the decoy).
fn sequence_figures(dir: &Path, s: &Sequence) -> Result<()> {
    chart(
        &dir.join("belief.svg"),
        "density belief after each trial",
        "trial",
        "density (kg/m³)",
        &belief_curves(s),
    )?;
    let points: Vec<(f64, f64)> = s
        .trials
        .iter()
        .enumerate()
        .map(|(k, t)| ((k + 1) as f64, t.displacement.abs() * 100.0))
        .collect();
    chart(
        &dir.join("displacement.svg"),
        "magnitude of the displacement per trial (the last is the decoy)",
        "trial",
        "|displacement| (cm)",
        &[Curve::points("|displacement|".into(), points, 0)],
    )?;
    let k = s.trials.len();
    let trace = |t: &perceive::affordance::TrialOutcome, c: usize, label: String| {
        Curve::line(
            label,
            t.time
                .iter()
                .copied()
                .zip(t.height.iter().map(|h| h * 100.0))
                .collect(),
            c,
        )
    };
    chart(
        &dir.join("decoy.svg"),
        "height of the object after the hand-over",
        "time (s)",
        "height (cm)",
        &[
            trace(
                &s.trials[k - 2],
                0,
                format!("trial {} ({})", k - 1, s.trials[k - 2].object),
            ),
            trace(&s.trials[k - 1], 1, format!("trial {} (decoy)", k)),
        ],
    )
}

/// The curves of `belief.svg`: per material the mean, the band of ± σ and the truth.
fn belief_curves(s: &Sequence) -> Vec<Curve> {
    let mut curves = Vec::new();
    for (i, m) in s.materials.iter().enumerate() {
        let mean: Vec<(f64, f64)> = s
            .beliefs
            .iter()
            .enumerate()
            .map(|(k, b)| (k as f64, b.mean[i]))
            .collect();
        let band = |sign: f64| -> Vec<(f64, f64)> {
            s.beliefs
                .iter()
                .enumerate()
                .map(|(k, b)| (k as f64, b.mean[i] + sign * b.sd[i]))
                .collect()
        };
        curves.push(Curve::line(format!("{m} μ"), mean, i));
        curves.push(Curve::dashed(format!("{m} μ ± σ"), band(1.0), i));
        curves.push(Curve::dashed(String::new(), band(-1.0), i));
        let n = s.beliefs.len() as f64 - 1.0;
        curves.push(Curve::thin(
            format!("{m} true"),
            vec![(0.0, s.true_densities[i]), (n, s.true_densities[i])],
            i,
        ));
    }
    curves
}

fn grasp_section(learning: &GraspLearning, k: usize, dir: &Path) -> Result<String> {
    let task: &TaskLearning = &learning.tasks[k];
    #[derive(Serialize)]
    struct Out<'a> {
        task: &'a TaskLearning,
        steel_prior_mean: f64,
        sequences: &'a [(f64, Sequence)],
    }
    write_json(
        dir,
        &Out {
            task,
            steel_prior_mean: learning.steel_prior_mean,
            sequences: &learning.sequences,
        },
    )?;
    choice_chart(dir, task)?;
    let grasp_name = |g: Grasp| match g {
        Grasp::WoodEnd => "g_w (wooden end in the hand)",
        Grasp::SteelEnd => "g_s (steel end in the hand)",
    };
    let (number, seed_correct) = if k == 0 {
        ("III", Grasp::WoodEnd)
    } else {
        ("IV", Grasp::SteelEnd)
    };
    let mut md = format!(
        "# Simulation {number}: choosing a grip for {} (seed 4.4.{})\n\nUnder the true densities the \
         swing costs ∫Στ²dt = {:.1} (g_w, strike speed {:.2} m/s through {:.3} kg) and {:.1} (g_s, \
         {:.2} m/s through {:.3} kg) N²·m²·s: the correct grasp is {} (the seed: {}). The steel \
         colour's prior mean {:.0} kg/m³ makes hammering start at p = 0.5.\n\n| trial |",
        task.task,
        3 + k,
        task.true_costs[0].cost,
        task.true_costs[0].strike_speed,
        task.true_costs[0].effective_mass,
        task.true_costs[1].cost,
        task.true_costs[1].strike_speed,
        task.true_costs[1].effective_mass,
        grasp_name(task.correct),
        grasp_name(seed_correct),
        learning.steel_prior_mean
    );
    for (eta, _) in &task.curves {
        md.push_str(&format!(" p, η = {eta:e} |"));
    }
    md.push_str(&format!("\n|---|{}\n", "---|".repeat(task.curves.len())));
    let trials = task.curves.first().map_or(0, |c| c.1.len());
    for t in 0..trials {
        md.push_str(&format!("| {t} |"));
        for (_, c) in &task.curves {
            md.push_str(&format!(" {:.3} |", c[t].p_correct));
        }
        md.push('\n');
    }
    md.push_str("\n![choice](choice.svg)\n");
    write_report(dir, md)
}

/// `choice.svg`: p(correct grasp) over the trials, a curve per η.
fn choice_chart(dir: &Path, task: &TaskLearning) -> Result<()> {
    let curves: Vec<Curve> = task
        .curves
        .iter()
        .enumerate()
        .map(|(i, (eta, c))| {
            Curve::line(
                format!("η = {eta:e}"),
                c.iter()
                    .enumerate()
                    .map(|(t, c)| (t as f64, c.p_correct))
                    .collect(),
                i,
            )
        })
        .collect();
    chart(
        &dir.join("choice.svg"),
        &format!("p(correct grasp) for {}", task.task),
        "trial",
        "p(correct)",
        &curves,
    )
}

fn sensitivity(config: &AffordanceConfig, lab: &Lab, seed: u64, dir: &Path) -> Result<String> {
    let bar = super::progress_bar(
        config.sensitivity.runs() as u64,
        "sensitivity [{bar:40}] {pos}/{len} runs of simulation I ETA {eta}",
    );
    let r: SensitivityResult = config
        .sensitivity
        .run(lab, &config.sim1, seed, &|| bar.inc(1))
        .context("the sensitivity analysis")?;
    bar.finish_and_clear();
    sensitivity_report(&r, config.sensitivity.seeds, dir)
}

/// `sensitivity --shard K/N`: this shard's runs into `OUT/part-K-of-N.json`.
fn sensitivity_shard(a: &RunArgs, shard: &str) -> Result<()> {
    let shard = perceive::shard::Shard::parse(shard)?;
    let config = match &a.config {
        Some(p) => AffordanceConfig::read(p)?,
        None => AffordanceConfig::default(),
    };
    let lab = config.lab()?;
    let runs = (0..config.sensitivity.runs())
        .filter(|&n| shard.takes(n))
        .count();
    let bar = super::progress_bar(
        runs as u64,
        "sensitivity shard [{bar:40}] {pos}/{len} runs of simulation I ETA {eta}",
    );
    let part = config
        .sensitivity
        .run_shard(&lab, &config.sim1, a.seed, shard, &|| bar.inc(1))
        .context("the sensitivity analysis")?;
    bar.finish_and_clear();
    let path = perceive::shard::write_part(&a.out, sensitivity::PART_FORMAT, shard, &part)?;
    println!(
        "shard {shard} of the sensitivity analysis in {}",
        path.display()
    );
    Ok(())
}

/// `merge PARTS -o OUT`: the sensitivity report of a sharded run.
fn merge(m: &MergeArgs) -> Result<()> {
    let parts = perceive::shard::read_parts(&m.parts, sensitivity::PART_FORMAT)?;
    let r = sensitivity::assemble(&parts)?;
    let seeds = r
        .curves
        .first()
        .and_then(|c| c.index.first())
        .map_or(0, Vec::len);
    std::fs::create_dir_all(&m.out).with_context(|| format!("creating {}", m.out.display()))?;
    sensitivity_report(&r, seeds, &m.out)?;
    println!("{}", m.out.join("report.md").display());
    Ok(())
}

/// Writes the sensitivity analysis' `results.json`, figure and `report.md` into `dir`; returns
/// the report's text.
fn sensitivity_report(r: &SensitivityResult, seeds: usize, dir: &Path) -> Result<String> {
    write_json(dir, r)?;
    chart(
        &dir.join("sensitivity.svg"),
        "learning index of simulation I under noise (level 0 drawn at 10⁻³)",
        "log₁₀ noise-to-signal power",
        "learning index",
        &sensitivity_curves(r),
    )?;
    let mut md = format!(
        "# Sensitivity of the learning effect (seed 4.4.5, Figure 4.12)\n\nSimulation I, {} seeds per \
         level; signal RMS of the noiseless run: accelerations {:.3} rad/s², torques {:.3} N·m; its \
         evidence (drop reduction + decoy increase) {:.1} cm.\n\n| noise / signal power |",
        seeds,
        r.acceleration_rms,
        r.torque_rms,
        r.reference_evidence * 100.0
    );
    for c in &r.curves {
        md.push_str(&format!(" {} |", signal_name(c.signal)));
    }
    md.push_str(&format!("\n|---|{}\n", "---|".repeat(r.curves.len())));
    for (l, level) in r.levels.iter().enumerate() {
        md.push_str(&format!("| {level} |"));
        for c in &r.curves {
            md.push_str(&format!(" {:.2} ± {:.2} |", c.mean[l], c.sd[l]));
        }
        md.push('\n');
    }
    md.push_str(
        "\nThe seed: the effect fades as acceleration noise grows and is gone near half the \
         signal's power; torque and geometry noise matter less.\n\n![sensitivity](sensitivity.svg)\n",
    );
    write_report(dir, md)
}

/// The curves of `sensitivity.svg`: per noisy signal the mean learning index and its ± sd
/// band over the noise levels (log scale).
fn sensitivity_curves(r: &SensitivityResult) -> Vec<Curve> {
    r.curves
        .iter()
        .enumerate()
        .flat_map(|(i, c)| {
            let x = |l: f64| l.max(1e-3).log10();
            let name = signal_name(c.signal);
            [
                Curve::line(
                    format!("{name} (mean)"),
                    r.levels
                        .iter()
                        .zip(&c.mean)
                        .map(|(&l, &m)| (x(l), m))
                        .collect(),
                    i,
                ),
                Curve::dashed(
                    format!("{name} ± sd"),
                    r.levels
                        .iter()
                        .zip(c.mean.iter().zip(&c.sd))
                        .map(|(&l, (&m, &s))| (x(l), (m + s).min(1.0)))
                        .collect(),
                    i,
                ),
                Curve::dashed(
                    String::new(),
                    r.levels
                        .iter()
                        .zip(c.mean.iter().zip(&c.sd))
                        .map(|(&l, (&m, &s))| (x(l), (m - s).max(0.0)))
                        .collect(),
                    i,
                ),
            ]
        })
        .collect()
}

fn signal_name(s: NoisySignal) -> &'static str {
    match s {
        NoisySignal::Acceleration => "accelerations",
        NoisySignal::Torque => "torques",
        NoisySignal::Geometry => "geometry",
        NoisySignal::GeometryInEstimator => "geometry, regression only",
    }
}

/// One curve of a chart.
struct Curve {
    label: String,
    points: Vec<(f64, f64)>,
    colour: usize,
    kind: CurveKind,
}

enum CurveKind {
    Line,
    Dashed,
    Thin,
    Points,
}

impl Curve {
    fn line(label: String, points: Vec<(f64, f64)>, colour: usize) -> Self {
        Self {
            label,
            points,
            colour,
            kind: CurveKind::Line,
        }
    }
    fn dashed(label: String, points: Vec<(f64, f64)>, colour: usize) -> Self {
        Self {
            label,
            points,
            colour,
            kind: CurveKind::Dashed,
        }
    }
    fn thin(label: String, points: Vec<(f64, f64)>, colour: usize) -> Self {
        Self {
            label,
            points,
            colour,
            kind: CurveKind::Thin,
        }
    }
    fn points(label: String, points: Vec<(f64, f64)>, colour: usize) -> Self {
        Self {
            label,
            points,
            colour,
            kind: CurveKind::Points,
        }
    }
}

fn chart(path: &Path, title: &str, x_desc: &str, y_desc: &str, curves: &[Curve]) -> Result<()> {
    perceive::report::write_svg(path, (800, 440), |root| {
        let all = || curves.iter().flat_map(|c| c.points.iter().copied());
        let (x0, x1) = all().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), (x, _)| {
            (a.min(x), b.max(x))
        });
        let (y0, y1) = all().fold((0.0f64, f64::NEG_INFINITY), |(a, b), (_, y)| {
            (a.min(y), b.max(y))
        });
        let (x0, x1) = if x1 > x0 {
            (x0, x1)
        } else {
            (x0 - 1.0, x0 + 1.0)
        };
        let pad = 0.08 * (y1 - y0).max(1e-9);
        let mut chart = ChartBuilder::on(root)
            .caption(title, ("sans-serif", 18))
            .margin(12)
            .x_label_area_size(36)
            .y_label_area_size(64)
            .build_cartesian_2d(x0..x1, (y0 - pad)..(y1 + pad))?;
        chart
            .configure_mesh()
            .x_desc(x_desc)
            .y_desc(y_desc)
            .draw()?;
        for c in curves {
            let colour = Palette99::pick(c.colour).to_rgba();
            let points = c.points.iter().copied();
            let series = match c.kind {
                CurveKind::Line => {
                    chart.draw_series(LineSeries::new(points, colour.stroke_width(2)))?
                }
                CurveKind::Thin => {
                    chart.draw_series(LineSeries::new(points, colour.stroke_width(1)))?
                }
                CurveKind::Dashed => chart.draw_series(DashedLineSeries::new(
                    points,
                    6,
                    4,
                    colour.stroke_width(1),
                ))?,
                CurveKind::Points => {
                    chart.draw_series(LineSeries::new(points.clone(), colour.stroke_width(1)))?;
                    chart.draw_series(points.map(|p| Circle::new(p, 4, colour.filled())))?
                }
            };
            if !c.label.is_empty() {
                series
                    .label(c.label.clone())
                    .legend(perceive::report::line_swatch(colour.stroke_width(2)));
            }
        }
        perceive::report::draw_legend(&mut chart, SeriesLabelPosition::UpperRight)?;
        Ok(())
    })
}

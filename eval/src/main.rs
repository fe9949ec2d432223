//! `perceive-eval run --suite eval/suites/FILE.toml -o eval/reports/NAME`: runs the seed's
//! Experiments 1-4 on the simulated arm (PID against DNN CT and VDNN, seeded trials in
//! parallel) and writes the report. On a cluster, `run --shard K/N -o DIR` runs one shard's
//! trials into `DIR/part-K-of-N.json` and `merge DIR -o eval/reports/NAME` writes the same
//! report, byte for byte, as the whole run.

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};

use perceive::sim::ArmConfig;
use perceive_eval::replicate::{
    decide, run_pipeline, write_pipeline, Programs, Shortened, PIPELINE_FORMAT,
};
use perceive_eval::report::{write, write_replication, SuiteReport};
use perceive_eval::suite::{assemble, run_suite, Shard, Suite, SuitePart, PART_FORMAT};

/// perceive-eval: learned controllers on the simulated arm (seed 5.3).
#[derive(Debug, Parser)]
#[command(name = "perceive-eval", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Run an experiment suite and write its report.
    Run {
        /// The suite (TOML).
        #[arg(long)]
        suite: PathBuf,
        /// Trials per controller, overriding the suite's (at least 2).
        #[arg(long)]
        trials: Option<usize>,
        /// Run only shard K of N (K from 0) and write its part, `OUT/part-K-of-N.json`, for
        /// `merge`.
        #[arg(long, value_name = "K/N")]
        shard: Option<String>,
        /// Output directory: the report, or with --shard the part.
        #[arg(short, long)]
        out: PathBuf,
    },
    /// Whole-pipeline replication: K independent pipelines (gains, recordings, experts and
    /// gate, Experiments 1-4), each with its own seed; decides each finding over them.
    Replicate {
        /// The suite (TOML), with its `[protocol]` and `[replication]`.
        #[arg(long)]
        suite: PathBuf,
        /// Pipelines K (the suite's `replication.pipelines` if absent).
        #[arg(long)]
        pipelines: Option<usize>,
        /// Run only the pipelines k with k mod N = I (`I/N`) into WORK/parts, for
        /// `replicate-merge`.
        #[arg(long, value_name = "I/N")]
        shard: Option<String>,
        /// Seconds recorded per rod, overriding the suite's (a shortened replication).
        #[arg(long)]
        record_seconds: Option<f64>,
        /// Trials per controller, overriding the suite's (at least 2).
        #[arg(long)]
        trials: Option<usize>,
        /// Where the pipelines' recordings, checkpoints and parts go.
        #[arg(long)]
        work: PathBuf,
        /// The directory holding `perceive` and `perceive-train` (this program's own if absent).
        #[arg(long)]
        bin_dir: Option<PathBuf>,
        /// Output directory of the report (not written with --shard).
        #[arg(short, long)]
        out: Option<PathBuf>,
    },
    /// Decides a replication from its pipelines' parts (WORK/parts) and writes the report.
    ReplicateMerge {
        /// Part files, or directories whose `part-*.json` files are taken.
        #[arg(required = true)]
        parts: Vec<PathBuf>,
        /// Output directory of the report.
        #[arg(short, long)]
        out: PathBuf,
    },
    /// Merge the parts of a sharded run into its report.
    Merge {
        /// Part files, or directories whose `part-*.json` files are taken.
        #[arg(required = true)]
        parts: Vec<PathBuf>,
        /// Output directory of the report.
        #[arg(short, long)]
        out: PathBuf,
    },
}

fn main() -> std::process::ExitCode {
    perceive::io::restore_sigpipe();
    match run(Cli::parse()) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(err) => {
            eprintln!("error: {err:#}");
            std::process::ExitCode::FAILURE
        }
    }
}

fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Run {
            suite,
            trials,
            shard,
            out,
        } => run_suite_command(&suite, trials, shard.as_deref(), &out),
        Command::Merge { parts, out } => merge(&parts, &out),
        Command::Replicate {
            suite,
            pipelines,
            shard,
            record_seconds,
            trials,
            work,
            bin_dir,
            out,
        } => replicate(
            &suite,
            pipelines,
            shard.as_deref(),
            Shortened {
                record_seconds,
                trials,
            },
            &work,
            bin_dir,
            out.as_deref(),
        ),
        Command::ReplicateMerge { parts, out } => replicate_merge(&parts, &out),
    }
}

/// `perceive-eval replicate`: runs this shard's pipelines, then (unsharded) decides.
fn replicate(
    suite_path: &std::path::Path,
    pipelines: Option<usize>,
    shard: Option<&str>,
    shortened: Shortened,
    work: &std::path::Path,
    bin_dir: Option<PathBuf>,
    out: Option<&std::path::Path>,
) -> Result<()> {
    let suite = Suite::load(suite_path)?;
    let replication = suite
        .replication
        .clone()
        .with_context(|| format!("suite {} has no [replication] table", suite_path.display()))?;
    let k = pipelines.unwrap_or(replication.pipelines);
    anyhow::ensure!(k >= 1, "--pipelines {k}: at least one pipeline");
    if let Some(n) = shortened.trials {
        anyhow::ensure!(n >= 2, "--trials {n}: at least 2 trials per controller");
    }
    if let Some(s) = shortened.record_seconds {
        anyhow::ensure!(
            s.is_finite() && s > 0.0,
            "--record-seconds {s} must be positive"
        );
    }
    let shard = shard.map(Shard::parse).transpose()?;
    anyhow::ensure!(
        shard.is_some() || out.is_some(),
        "give -o for the report (or --shard to run pipelines for replicate-merge)"
    );
    let dir = match bin_dir {
        Some(d) => d,
        None => std::env::current_exe()
            .context("finding this program")?
            .parent()
            .map(std::path::Path::to_path_buf)
            .context("this program's directory")?,
    };
    let programs = Programs::in_dir(&dir);
    let bar = ProgressBar::new(k as u64);
    bar.set_style(
        ProgressStyle::with_template("{bar:30} {pos}/{len} pipelines {elapsed} {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    bar.enable_steady_tick(std::time::Duration::from_millis(200));
    for p in 0..k {
        if shard.is_some_and(|s| !s.takes(p)) {
            continue;
        }
        let part = run_pipeline(
            &suite,
            &replication,
            &programs,
            p,
            &work.join(format!("pipeline-{p}")),
            shortened,
            &|m| bar.set_message(m.to_string()),
        )
        .with_context(|| format!("pipeline {p}"))?;
        write_pipeline(work, p, k, &part)?;
        bar.inc(1);
    }
    bar.finish_and_clear();
    match out {
        Some(out) if shard.is_none() => replicate_merge(&[work.join("parts")], out),
        _ => {
            println!("pipelines in {}", work.join("parts").display());
            Ok(())
        }
    }
}

/// `perceive-eval replicate-merge`: the replication's report from every pipeline's part.
fn replicate_merge(parts: &[PathBuf], out: &std::path::Path) -> Result<()> {
    let parts = perceive::shard::read_parts::<SuitePart>(parts, PIPELINE_FORMAT)?;
    let r = decide(&parts)?;
    for f in &r.findings {
        println!(
            "{} {} ({} of {} pipelines)",
            if f.holds {
                "replicates:"
            } else {
                "does not replicate:"
            },
            f.claim,
            f.pipelines_holding,
            r.pipelines
        );
    }
    write_replication(out, &r)?;
    println!("report in {}", out.join("report.md").display());
    Ok(())
}

fn run_suite_command(
    suite: &std::path::Path,
    trials: Option<usize>,
    shard: Option<&str>,
    out: &std::path::Path,
) -> Result<()> {
    let mut s = Suite::load(suite)?;
    if let Some(n) = trials {
        anyhow::ensure!(n >= 2, "--trials {n}: at least 2 trials per controller");
        for g in &mut s.grasps {
            g.trials = n;
        }
        if let Some(t) = &mut s.tracking {
            t.trials = n;
        }
    }
    let shard = shard.map(Shard::parse).transpose()?;
    let config = ArmConfig::load(&s.arm).with_context(|| format!("arm {}", s.arm.display()))?;
    let bar = ProgressBar::new_spinner();
    bar.set_style(
        ProgressStyle::with_template("{spinner} {elapsed} {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_spinner()),
    );
    bar.enable_steady_tick(std::time::Duration::from_millis(200));
    let progress = |m: &str| bar.set_message(m.to_string());
    let part = run_suite(&s, &config, shard.unwrap_or(Shard::WHOLE), &progress)?;
    bar.finish_and_clear();
    match shard {
        Some(shard) => {
            let path = perceive::shard::write_part(out, PART_FORMAT, shard, &part)?;
            println!("shard {shard} of {:?} in {}", s.name, path.display());
            Ok(())
        }
        None => report(&[(suite.display().to_string(), Shard::WHOLE, part)], out),
    }
}

/// Reads the parts (files, or directories of `part-*.json`) and writes their report.
fn merge(paths: &[PathBuf], out: &std::path::Path) -> Result<()> {
    let parts = perceive::shard::read_parts::<SuitePart>(paths, PART_FORMAT)?;
    report(&parts, out)
}

fn report(parts: &[(String, Shard, SuitePart)], out: &std::path::Path) -> Result<()> {
    let (suite, protocol, experiments) = assemble(parts)?;
    let report = SuiteReport::decide(suite, protocol, experiments)?;
    for e in &report.experiments {
        println!("{} ({}):", e.name, e.table);
        for c in &e.controllers {
            if let Some(sample) = c.sample {
                println!(
                    "  {:<7} {:.4} ({:.4})",
                    c.controller.label(),
                    sample.mean,
                    sample.sd
                );
            }
        }
    }
    for f in &report.findings {
        println!(
            "{} {} (p Holm {})",
            if f.holds { "holds:" } else { "fails:" },
            f.claim,
            f.p_holm.map_or("–".into(), |p| format!("{p:.2e}"))
        );
    }
    write(out, &report)?;
    println!("report in {}", out.join("report.md").display());
    Ok(())
}

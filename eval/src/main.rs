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
use perceive_eval::report::{findings, write, SuiteReport};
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
    }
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
    let (suite, experiments) = assemble(parts)?;
    let report = SuiteReport { suite, experiments };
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
        for f in findings(e) {
            println!(
                "  {} {}",
                if f.holds { "holds:" } else { "fails:" },
                f.claim
            );
        }
    }
    write(out, &report)?;
    println!("report in {}", out.join("report.md").display());
    Ok(())
}

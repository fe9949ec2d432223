//! `perceive-eval run --suite eval/suites/FILE.toml -o eval/reports/NAME`: runs the seed's
//! Experiments 1-4 on the simulated arm (PID against DNN CT and VDNN, seeded trials in
//! parallel) and writes the report.

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};

use perceive::sim::ArmConfig;
use perceive_eval::report::{findings, write, SuiteReport};
use perceive_eval::suite::{run_grasp, run_tracking, Suite};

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
        /// Output directory.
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
    let Command::Run { suite, trials, out } = cli.command;
    let mut s = Suite::load(&suite)?;
    if let Some(n) = trials {
        anyhow::ensure!(n >= 2, "--trials {n}: at least 2 trials per controller");
        for g in &mut s.grasps {
            g.trials = n;
        }
        if let Some(t) = &mut s.tracking {
            t.trials = n;
        }
    }
    let config = ArmConfig::load(&s.arm).with_context(|| format!("arm {}", s.arm.display()))?;
    let bar = ProgressBar::new_spinner();
    bar.set_style(
        ProgressStyle::with_template("{spinner} {elapsed} {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_spinner()),
    );
    bar.enable_steady_tick(std::time::Duration::from_millis(200));
    let progress = |m: &str| bar.set_message(m.to_string());
    let mut experiments = Vec::new();
    if let Some(t) = &s.tracking {
        experiments.push(run_tracking(&s, &config, t, &progress)?);
    }
    for g in &s.grasps {
        experiments.push(run_grasp(&s, &config, g, &progress)?);
    }
    bar.finish_and_clear();
    let report = SuiteReport {
        suite: s.name.clone(),
        experiments,
    };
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
    write(&out, &report)?;
    println!("report in {}", out.join("report.md").display());
    Ok(())
}

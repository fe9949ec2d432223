//! The `perceive` binary: parses the command line, sets up logging, runs one subcommand and
//! prints any error once, with its chain of causes, before exiting non-zero.

mod cli;
mod commands;

use clap::Parser;
use tracing_subscriber::EnvFilter;

fn main() -> std::process::ExitCode {
    perceive::io::restore_sigpipe();
    let cli = cli::Cli::parse();
    let level = match cli.verbose {
        0 => "warn",
        1 => "info",
        2 => "debug",
        _ => "trace",
    };
    let filter = EnvFilter::try_from_default_env().unwrap_or_else(|_| EnvFilter::new(level));
    tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .init();
    let result = match cli.command {
        cli::Command::Inspect(args) => commands::inspect::run(args),
        cli::Command::Identify(args) => commands::identify::run(args),
        cli::Command::Sim(args) => commands::sim::run(args),
        cli::Command::Record(args) => commands::record::run(args),
        cli::Command::MeasureRod(args) => commands::measure_rod::run(args),
        cli::Command::Tune(args) => commands::tune::run(args),
        cli::Command::TuneMerge(args) => commands::tune::merge(args),
        cli::Command::Calibrate(args) => commands::calibrate::run(args),
        cli::Command::Saliency(args) => commands::saliency::run(args),
        cli::Command::Oculomotor(args) => commands::oculomotor::run(args),
        cli::Command::Affordance(args) => commands::affordance::run(args),
        cli::Command::Results(args) => commands::results::run(args),
    };
    match result {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(err) => {
            eprintln!("error: {err:#}");
            std::process::ExitCode::FAILURE
        }
    }
}

//! `perceive results`: gathers the reports of `make demo`'s runs into the chapters' results
//! documents (`docs/results/`, `perceive::report::results`).

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;

/// Arguments of `perceive results`.
#[derive(Debug, Args)]
pub struct ResultsArgs {
    /// The folder the runs' report paths are relative to (the repository).
    #[arg(long, default_value = ".")]
    pub root: PathBuf,
    /// Output folder.
    #[arg(short, long, default_value = "docs/results")]
    pub out: PathBuf,
}

/// Writes one document per chapter and their index.
pub fn run(args: ResultsArgs) -> Result<()> {
    let written = perceive::report::results::write_results(
        &args.root,
        &args.out,
        perceive::report::results::CHAPTERS,
    )?;
    for path in written {
        println!("{}", path.display());
    }
    Ok(())
}

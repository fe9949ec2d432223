//! Command-line interface of the `perceive` binary: arguments parsed with clap derive, one
//! subcommand per file under `commands/`.

use clap::{Parser, Subcommand};

/// perceive: robots that learn to perceive and act (Talbott 2015, Learning to Perceive).
#[derive(Debug, Parser)]
#[command(name = "perceive", version, about, long_about = None)]
pub struct Cli {
    /// More log output (-v info, -vv debug, -vvv trace); RUST_LOG overrides.
    #[arg(short, long, action = clap::ArgAction::Count, global = true)]
    pub verbose: u8,

    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Describe a file: a recording (`perceive inspect FILE.mcap`) or a robot
    /// (`perceive inspect robot FILE.urdf`).
    Inspect(crate::commands::inspect::InspectArgs),
    /// Estimate material densities of a held object from simulated joint torques (seed 4.19).
    Identify(crate::commands::identify::IdentifyArgs),
    /// Run a scenario on the simulated pneumatic arm under the baseline PID (seed 5.2.1).
    Sim(crate::commands::sim::SimArgs),
    /// Record a dataset (MCAP) of the simulated arm running a scenario under the baseline PID.
    Record(crate::commands::record::RecordArgs),
    /// Measure the rod's radius and length from RGBD: simulated frames of the arm holding it,
    /// a PCD file, or a colour + depth PNG pair (OpenCV segmentation, PCL cylinder fit).
    MeasureRod(crate::commands::measure_rod::MeasureRodArgs),
    /// Tune the PID gains by grid search on the tracking error (5.14), joint by joint, with
    /// rods 1-3 (seed 5.2.3).
    Tune(crate::commands::tune::TuneArgs),
    /// Calibrate the simulated arm's physics (line length, supply) to the seed's PID figures,
    /// each candidate with the seed's gain procedure (Tables 5.4, 5.6-5.8).
    Calibrate(crate::commands::calibrate::CalibrateArgs),
    /// Merge the parts of one joint of a sharded `tune`: the next stage, or the tuned arm.
    TuneMerge(crate::commands::tune::TuneMergeArgs),
    /// Saliency for active cameras (seed ch. 2): EMI and baseline maps, scores on fixation
    /// datasets, and the salience of movies by camera speed and policy.
    Saliency(crate::commands::saliency::SaliencyArgs),
    /// The infomax eye (seed ch. 3): saccades planned in belief space with iLQG.
    Oculomotor(crate::commands::oculomotor::OculomotorArgs),
    /// Inertial affordances (seed ch. 4): the 7-DoF arm learns material densities from holding
    /// objects and uses them to hold new ones and to choose grasps (Simulations I-IV).
    Affordance(crate::commands::affordance::AffordanceArgs),
    /// Gather the reports of `make demo`'s runs into the chapters' results documents
    /// (docs/results/).
    Results(crate::commands::results::ResultsArgs),
}

//! What a command runs: the experiments of the seed on the simulated robots, above the
//! controllers and the simulators (ARCHITECTURE.md). A scenario driven by the control loop
//! ([`scenario`]), its recording into a dataset ([`record`]), the simulated camera beside it
//! ([`capture`]), the PID gain search over scenarios ([`gain_search`]), the calibration of the
//! simulated arm's physics to the seed's PID figures ([`calibration`]), the density estimate
//! of a held object ([`identify`], Chapter 4) and the infomax saccades ([`oculomotor`],
//! Chapter 3).

pub mod calibration;
#[cfg(feature = "vision")]
pub mod capture;
pub mod gain_search;
pub mod identify;
pub mod oculomotor;
pub mod record;
pub mod saliency_movie;
pub mod scenario;

pub use gain_search::{search_gains, GainGrid, JointGains, TunePart, TuneSettings, TuneStage};
pub use scenario::{
    desired_trajectory, run_scenario, run_scenario_observed, run_scenario_with, run_trials,
    Scenario, Step, Trace, TrialSummary,
};

use crate::dataset::DatasetError;
use crate::sim::SimError;
#[cfg(feature = "vision")]
use crate::vision::VisionError;

/// Errors of an experiment: of the robot it runs, the camera it captures with, the dataset it
/// writes, or of the experiment's own settings.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ExperimentError {
    /// The simulated robot.
    #[error(transparent)]
    Sim(#[from] SimError),
    /// The camera and its measurements.
    #[cfg(feature = "vision")]
    #[error(transparent)]
    Vision(#[from] VisionError),
    /// The recording.
    #[error(transparent)]
    Dataset(#[from] DatasetError),
    /// Writing an output.
    #[error(transparent)]
    Output(#[from] crate::io::OutputError),
    /// The capture could not take what it was asked for.
    #[error("capture: {0}")]
    Capture(String),
    /// One of several seeded trials.
    #[error("trial with seed {seed}: {error}")]
    Trial {
        /// The trial's seed.
        seed: u64,
        /// What went wrong.
        error: SimError,
    },
    /// A density estimate that failed (the message names the trial).
    #[error("{0}")]
    Identify(String),
    /// The saliency models.
    #[error(transparent)]
    Saliency(#[from] crate::saliency::SaliencyError),
    /// A planned eye movement that failed (the message names the saccade).
    #[error("{0}")]
    Eye(String),
    /// Parts of a sharded run that do not merge.
    #[error("{0}")]
    Parts(String),
    /// A sharded run's parts.
    #[error(transparent)]
    Shard(#[from] crate::shard::ShardError),
}

//! What a command runs: the experiments of the seed on the simulated robots, above the
//! controllers and the simulators (ARCHITECTURE.md). A scenario driven by the control loop
//! ([`scenario`]), its recording into a dataset ([`record`]), the simulated camera beside it
//! ([`capture`]) and the PID gain search over scenarios ([`gain_search`]).

pub mod capture;
pub mod gain_search;
pub mod record;
pub mod scenario;

pub use gain_search::{search_gains, GainGrid, JointGains, TunePart, TuneSettings, TuneStage};
pub use scenario::{
    desired_trajectory, run_scenario, run_scenario_observed, run_scenario_with, Scenario, Step,
    Trace,
};

use crate::dataset::DatasetError;
use crate::sim::SimError;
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
    /// Parts of a sharded run that do not merge.
    #[error("{0}")]
    Parts(String),
}

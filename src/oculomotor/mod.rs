//! The infomax eye of seed chapter 3: the oculomotor plant, the belief-space saccade problem
//! (3.1)-(3.14) and the quadratic saccade of the benchmark, solved with [`crate::ilqg`].
//!
//! The plant (3.1)-(3.2) is the second-order eye of Robinson as used by Harris & Wolpert
//! (1998), the seed's [23, 28]: state `x = [θ, θ̇]`, `ẋ = A x + B u` with time constants
//! τ1 = 224 ms and τ2 = 13 ms,
//! `A = [[0, 1], [−1/(τ1τ2), −(τ1+τ2)/(τ1τ2)]]`, `B = [0, 1/(τ1τ2)]'` (unit static gain:
//! a constant drive `u` holds the eye at `θ = u`), discretised by explicit Euler.

pub mod compare;
pub mod eye_hand;
pub mod fit;
pub mod infomax;
pub mod plant;
pub mod recordings;
pub mod targets;

pub use eye_hand::{reach_task, Condition, EyeHand, Hand};
pub use infomax::{InfomaxParams, InfomaxSaccade, SaccadeTask, TaskObjective};
pub use plant::{EyePlant, SaccadeLq};
pub use targets::{MainSequence, ProfileShape};

/// Errors of the eye models: parameters, tasks and fits that cannot be used, and the files
/// they come from. Each says what is wrong and, for a file, which one.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum OculomotorError {
    /// A parameter, task or setting outside its domain (the message names it and its value).
    #[error("{0}")]
    Invalid(String),
    /// A parameter or segment file that cannot be read or parsed.
    #[error("{0}")]
    File(String),
    /// Saccade recordings that cannot be read.
    #[error(transparent)]
    Recordings(#[from] recordings::RecordingError),
}

impl From<String> for OculomotorError {
    fn from(message: String) -> Self {
        Self::Invalid(message)
    }
}

//! The errors of perceive-train: one enum, with each failing library's error as a variant and
//! the context a step adds as it passes one up (`Context`, as a chain of contexts, so that a
//! message reads from the step that failed down to the cause: "training expert_obj3: reading
//! datasets/obj3.mcap: …").

/// Errors of training, evaluating and fitting.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum TrainError {
    /// A setting, an input or a state that cannot be used (the message names it).
    #[error("{0}")]
    Invalid(String),
    /// A step that failed, with what it was doing.
    #[error("{context}: {error}")]
    Context {
        /// What the step was doing.
        context: String,
        /// Why it failed.
        error: Box<TrainError>,
    },
    /// A file that cannot be read or written.
    #[error(transparent)]
    Io(#[from] std::io::Error),
    /// A checkpoint.
    #[error(transparent)]
    Checkpoint(#[from] perceive::checkpoint::CheckpointError),
    /// A recording.
    #[error(transparent)]
    Dataset(#[from] perceive::dataset::DatasetError),
    /// Writing an output.
    #[error(transparent)]
    Output(#[from] perceive::io::OutputError),
    /// Drawing a report's figure.
    #[error(transparent)]
    Report(#[from] perceive::report::ReportError),
    /// The physics baseline.
    #[error(transparent)]
    Physics(#[from] perceive::control::PhysicsModelError),
    /// The arm's file.
    #[error(transparent)]
    Sim(#[from] perceive::sim::SimError),
    /// The saliency models of the EMI fit.
    #[error(transparent)]
    Saliency(#[from] perceive::saliency::SaliencyError),
    /// The eye models of the oculomotor fit.
    #[error(transparent)]
    Oculomotor(#[from] perceive::oculomotor::OculomotorError),
    /// A value out of its domain.
    #[error(transparent)]
    Value(#[from] perceive::io::InvalidValue),
    /// JSON of a state or result file.
    #[error(transparent)]
    Json(#[from] serde_json::Error),
    /// A TOML configuration.
    #[error(transparent)]
    Toml(#[from] toml::de::Error),
    /// A TOML file written.
    #[error(transparent)]
    TomlOut(#[from] toml::ser::Error),
    /// A streaming reader stopped because the trainer dropped its minibatches (not a failure).
    #[error("the trainer stopped taking minibatches")]
    TrainerGone,
}

impl TrainError {
    /// The error under every context added to it.
    pub fn root(&self) -> &TrainError {
        match self {
            TrainError::Context { error, .. } => error.root(),
            other => other,
        }
    }
}

/// Results of perceive-train.
pub type Result<T, E = TrainError> = std::result::Result<T, E>;

/// Adds what a step was doing to the error it passes up.
pub trait Context<T> {
    /// The error, or none, with `context` before it.
    fn context<C: std::fmt::Display>(self, context: C) -> Result<T>;
    /// [`Context::context`] with the context made only on failure.
    fn with_context<C: std::fmt::Display, F: FnOnce() -> C>(self, context: F) -> Result<T>;
}

impl<T, E: Into<TrainError>> Context<T> for std::result::Result<T, E> {
    fn context<C: std::fmt::Display>(self, context: C) -> Result<T> {
        self.map_err(|e| TrainError::Context {
            context: context.to_string(),
            error: Box::new(e.into()),
        })
    }

    fn with_context<C: std::fmt::Display, F: FnOnce() -> C>(self, context: F) -> Result<T> {
        self.map_err(|e| TrainError::Context {
            context: context().to_string(),
            error: Box::new(e.into()),
        })
    }
}

impl<T> Context<T> for Option<T> {
    fn context<C: std::fmt::Display>(self, context: C) -> Result<T> {
        self.ok_or_else(|| TrainError::Invalid(context.to_string()))
    }

    fn with_context<C: std::fmt::Display, F: FnOnce() -> C>(self, context: F) -> Result<T> {
        self.ok_or_else(|| TrainError::Invalid(context().to_string()))
    }
}

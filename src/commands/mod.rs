//! One module per `perceive` subcommand.

pub mod affordance;
pub mod identify;
pub mod inspect;
pub mod measure_rod;
pub mod oculomotor;
pub mod record;
pub mod saliency;
pub mod saliency_movie;
pub mod sim;
pub mod tune;

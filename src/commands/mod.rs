//! One module per `perceive` subcommand.

pub mod identify;
pub mod inspect;
pub mod measure_rod;
pub mod record;
pub mod sim;
pub mod tune;

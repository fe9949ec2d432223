//! One module per `perceive` subcommand.

pub mod identify;
pub mod inspect;
pub mod record;
pub mod sim;

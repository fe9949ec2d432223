//! One module per `perceive` subcommand.

pub mod affordance;
pub mod calibrate;
pub mod identify;
pub mod inspect;
pub mod measure_rod;
pub mod oculomotor;
pub mod record;
pub mod results;
pub mod saliency;
pub mod saliency_movie;
pub mod sim;
pub mod tune;
#[cfg(feature = "rerun")]
pub mod viewer;

/// A progress bar on stderr drawn with `template` (indicatif's), `len` steps long.
pub fn progress_bar(len: u64, template: &str) -> indicatif::ProgressBar {
    let bar = indicatif::ProgressBar::new(len);
    bar.set_style(
        indicatif::ProgressStyle::with_template(template)
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    bar
}

//! Fuzz harnesses of perceive-train's readers (see [`perceive::robustness`]): run configurations.

use perceive::robustness::{with_file, Structure, Target};

/// perceive-train's targets.
pub const TARGETS: &[Target] = &[Target {
    name: "train_config",
    run: train_config,
    structure: Structure::Toml { prefix: 1 },
}];

/// The training configurations; the first byte picks the reader.
fn train_config(data: &[u8]) {
    let Some((&kind, text)) = data.split_first() else {
        return;
    };
    with_file(text, ".toml", |p| {
        if kind % 2 == 0 {
            let _ = crate::config::RunConfig::load(p);
        } else {
            let _ = crate::emi::EmiFitConfig::load(p);
        }
    });
}

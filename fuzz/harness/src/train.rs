//! Harnesses of perceive-train's readers: its run configurations.

use crate::with_file;

/// The training configurations; the first byte picks the reader.
pub(crate) fn train_config(data: &[u8]) {
    let Some((&kind, text)) = data.split_first() else {
        return;
    };
    with_file(text, ".toml", |p| {
        if kind % 2 == 0 {
            let _ = perceive_train::config::RunConfig::load(p);
        } else {
            let _ = perceive_train::emi::EmiFitConfig::load(p);
        }
    });
}

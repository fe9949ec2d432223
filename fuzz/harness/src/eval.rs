//! Harnesses of perceive-eval's readers: experiment suites, the parts of sharded suite runs and
//! checkpoints rebuilt as candle networks.

use std::path::Path;

use crate::{with_dir, with_file};

/// A part of a sharded suite run, read and merged on its own, then written as its report (the
/// tables, findings and plots), as `perceive-eval merge` does.
pub(crate) fn suite_part(data: &[u8]) {
    with_file(data, ".json", |p| {
        use perceive_eval::suite::{assemble, SuitePart, PART_FORMAT};
        let Ok((shard, part)) = perceive::shard::read_part::<SuitePart>(p, PART_FORMAT) else {
            return;
        };
        let Ok((suite, protocol, experiments)) = assemble(&[("fuzz".into(), shard, part)]) else {
            return;
        };
        let Ok(report) = perceive_eval::report::SuiteReport::decide(suite, protocol, experiments)
        else {
            return;
        };
        with_dir(|dir| {
            let _ = perceive_eval::report::write(dir, &report);
        });
    });
}

pub(crate) fn suite(data: &[u8]) {
    with_file(data, ".toml", |p| {
        let _ = perceive_eval::suite::Suite::load(p);
    });
}

/// A checkpoint read, checked and rebuilt as the candle expert it declares, then run forward
/// once on zero readings: an accepted checkpoint must give finite pressures.
pub(crate) fn candle_checkpoint(data: &[u8]) {
    let path = Path::new("fuzz.safetensors");
    let Ok(file) = perceive::checkpoint::CheckpointFile::from_bytes(path, data) else {
        return;
    };
    if let Ok(expert) = perceive_eval::CandleExpert::from_file(file, path) {
        let window = vec![0.0; expert.input_len()];
        let features = vec![0.0; expert.features()];
        if let Ok(output) = expert.predict(&window, &features) {
            assert!(
                output.iter().all(|v| v.is_finite()),
                "an accepted checkpoint predicts {output:?}"
            );
        }
    }
}

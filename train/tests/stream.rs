//! Streamed training (`data.stream`): the windows come off the recordings each epoch through a
//! shuffle buffer, never all in memory. The split and normalisation are the in-memory run's to
//! the bit, the model learns as well, the bytes repeat, a paused run resumes to the
//! uninterrupted model, and the memory bound in windows holds.

use std::path::Path;

use perceive::checkpoint::{CheckpointFile, WEIGHTS_FILE};
use perceive_train::config::RunConfig;
use perceive_train::fit::Session;

#[path = "support/record.rs"]
mod support;
use support::{record, small_config_text};

const BUFFER: usize = 300;

fn config(stream: bool) -> RunConfig {
    let mut config: RunConfig = toml::from_str(&small_config_text(4)).unwrap();
    config.data.stream = stream;
    config.data.shuffle_buffer = BUFFER;
    config
}

/// The largest number of windows the log says were held at once.
fn peak_rows(run: &Path) -> usize {
    let log = std::fs::read_to_string(run.join("train.log")).unwrap();
    let line = log
        .lines()
        .find(|l| l.starts_with("streamed: at most"))
        .unwrap_or_else(|| panic!("no memory line in {log}"));
    line.split_whitespace().nth(3).unwrap().parse().unwrap()
}

#[test]
fn streamed_training_matches_the_in_memory_data_and_repeats() {
    let dir = tempfile::tempdir().unwrap();
    // Two recordings, the first longer than one 8192-sample segment.
    let data = [dir.path().join("long.mcap"), dir.path().join("short.mcap")];
    record(&data[0], "1", 90.0, 1);
    record(&data[1], "1", 30.0, 2);
    let train = |config: &RunConfig, name: &str, session: Session| {
        let out = dir.path().join(name);
        let r = perceive_train::expert::train_expert(config, &data, &out, session, false);
        (out, r)
    };
    let (memory, in_memory) = train(&config(false), "memory", Session::default());
    let in_memory = in_memory.unwrap();
    let (streamed, r) = train(&config(true), "streamed", Session::default());
    let r = r.unwrap();
    assert_eq!(r.training_rows, in_memory.training_rows);
    assert_eq!(r.validation_rows, in_memory.validation_rows);
    let (m, s) = (
        CheckpointFile::open(&memory).unwrap().manifest,
        CheckpointFile::open(&streamed).unwrap().manifest,
    );
    assert!(
        m.normalisation == s.normalisation,
        "the streamed statistics differ from the in-memory ones"
    );
    assert_eq!(m.datasets, s.datasets);
    assert_eq!(
        (m.window_before, m.window_after),
        (s.window_before, s.window_after)
    );
    // It learns as well from a shuffle buffer of 300 windows as from a full shuffle.
    assert!(r.network.overall_r > 0.3, "r = {}", r.network.overall_r);
    assert!(
        (r.network.overall_r - in_memory.network.overall_r).abs() < 0.1,
        "streamed r {} against {}",
        r.network.overall_r,
        in_memory.network.overall_r
    );
    assert!(
        r.physics.is_none(),
        "the physics baseline needs the windows in memory"
    );
    let batch = config(true).training.batch;
    let peak = peak_rows(&streamed);
    assert!(
        peak <= BUFFER + batch && peak > BUFFER / 2,
        "{peak} windows held at once"
    );
    assert!(
        peak < r.training_rows / 10,
        "{peak} of {} windows held",
        r.training_rows
    );

    // Same command, same bytes.
    let (again, _) = train(&config(true), "again", Session::default());
    let weights = |d: &Path| std::fs::read(d.join(WEIGHTS_FILE)).unwrap();
    assert!(
        weights(&streamed) == weights(&again),
        "two streamed runs differ"
    );

    // Paused after 2 epochs and resumed: the uninterrupted run's model.
    let pause = Session {
        resume: false,
        pause_after: Some(2),
    };
    let (paused, _) = train(&config(true), "paused", pause);
    assert!(paused.join("resume/state.json").is_file());
    let resume = Session {
        resume: true,
        pause_after: None,
    };
    let (resumed, r) = train(&config(true), "paused", resume);
    r.unwrap();
    assert!(
        weights(&streamed) == weights(&resumed),
        "the resumed streamed run differs from the uninterrupted one"
    );

    // With the rod's features as inputs: the same statistics too.
    let features = |stream: bool, name: &str| {
        let out = dir.path().join(name);
        perceive_train::expert::train_expert(
            &config(stream),
            &data,
            &out,
            Session::default(),
            true,
        )
        .unwrap();
        CheckpointFile::open(&out).unwrap().manifest.normalisation
    };
    let (m, s) = (
        features(false, "features_memory"),
        features(true, "features_streamed"),
    );
    assert_eq!(m.feature_mean.len(), 2);
    assert!(m == s, "the streamed feature statistics differ");

    // Data-parallel over streamed batches.
    let mut two = config(true);
    two.training.devices = vec!["flex".into(), "flex".into()];
    let (parallel, r) = train(&two, "parallel", Session::default());
    r.unwrap();
    CheckpointFile::open(&parallel).unwrap();
}

#[test]
fn streamed_runs_refuse_bad_input_by_name() {
    let dir = tempfile::tempdir().unwrap();
    let good = dir.path().join("good.mcap");
    record(&good, "1", 30.0, 1);
    let cut = dir.path().join("cut.mcap");
    let bytes = std::fs::read(&good).unwrap();
    std::fs::write(&cut, &bytes[..bytes.len() / 3]).unwrap();
    let e = perceive_train::expert::train_expert(
        &config(true),
        &[good.clone(), cut],
        &dir.path().join("out"),
        Session::default(),
        false,
    )
    .unwrap_err();
    let e = format!("{e:#}");
    assert!(e.contains("cut.mcap") && e.contains("truncated"), "{e}");
    assert!(!dir.path().join("out/model.safetensors").exists());
    // The gate does not stream.
    let e = perceive_train::gating::train_gating(
        &config(true),
        &[dir.path().join("none")],
        &[good],
        &dir.path().join("gate"),
        Session::default(),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("data.stream"), "{e}");
}

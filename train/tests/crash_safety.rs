//! Crash safety of training: `perceive-train expert` SIGKILLed at seeded random moments (and
//! once just after an epoch's resume state lands) leaves only whole files under final names,
//! and `--resume` after each kill ends in the uninterrupted run's model, byte for byte.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

use perceive::checkpoint::{CheckpointFile, WEIGHTS_FILE};
use perceive_test_support::{check_outputs, run_killed};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

// The shared recorder (its expert helper is for the other test binaries).
#[allow(dead_code)]
#[path = "support/record.rs"]
mod support;
use support::{record, small_config_text};

fn write_config(dir: &Path) -> PathBuf {
    let path = dir.join("expert.toml");
    std::fs::write(&path, small_config_text(6)).unwrap();
    path
}

fn train(config: &Path, data: &Path, out: &Path, resume: bool) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_perceive-train"));
    c.args(["expert", "--config"])
        .arg(config)
        .arg("--dataset")
        .arg(data)
        .arg("--out")
        .arg(out);
    if resume {
        c.arg("--resume");
    }
    c
}

/// Every file under a final name in `out` is whole, and the checkpoint, if any, opens.
fn assert_whole(out: &Path, when: &str) {
    let (_, failures) = check_outputs(out);
    assert!(failures.is_empty(), "{when}: {}", failures.join("\n"));
    if out.join(WEIGHTS_FILE).is_file() {
        CheckpointFile::open(out).unwrap_or_else(|e| panic!("{when}: {e}"));
    }
}

#[test]
fn a_killed_training_run_resumes_to_the_uninterrupted_model() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("obj1.mcap");
    record(&data, "1", 40.0, 1);
    let config = write_config(dir.path());

    let whole = dir.path().join("whole");
    let start = Instant::now();
    let status = train(&config, &data, &whole, false).status().unwrap();
    let took = start.elapsed();
    assert!(status.success());
    let expected = std::fs::read(whole.join(WEIGHTS_FILE)).unwrap();

    let killed = dir.path().join("killed");
    let mut rng = ChaCha8Rng::seed_from_u64(13);
    let mut kills = 0;
    for round in 0..4 {
        let after = took.mul_f64(rng.random_range(0.1..0.9));
        match run_killed(&mut train(&config, &data, &killed, true), after).unwrap() {
            None => {
                kills += 1;
                assert_whole(&killed, &format!("killed after {after:?} (round {round})"));
            }
            Some(status) => assert!(status.success(), "round {round}: {status}"),
        }
    }
    // Once more, just after an epoch's resume state lands (the moment of the most renames).
    let mut child = train(&config, &data, &killed, true)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let state = killed.join("resume/state.json");
    let before = std::fs::metadata(&state).and_then(|m| m.modified()).ok();
    let deadline = Instant::now() + took * 3;
    while Instant::now() < deadline && child.try_wait().unwrap().is_none() {
        let now = std::fs::metadata(&state).and_then(|m| m.modified()).ok();
        if now.is_some() && now != before {
            std::thread::sleep(Duration::from_millis(rng.random_range(0..20)));
            break;
        }
        std::thread::sleep(Duration::from_millis(1));
    }
    if child.try_wait().unwrap().is_none() {
        child.kill().unwrap();
        kills += 1;
    }
    child.wait().unwrap();
    assert_whole(&killed, "killed after an epoch");
    assert!(kills >= 1, "no run was killed (one takes {took:?})");

    let status = train(&config, &data, &killed, true).status().unwrap();
    assert!(status.success());
    let log = std::fs::read_to_string(killed.join("train.log")).unwrap();
    assert!(log.contains("resumed after epoch"), "{log}");
    assert!(
        std::fs::read(killed.join(WEIGHTS_FILE)).unwrap() == expected,
        "after {kills} kills the resumed run's model differs from the uninterrupted one\n{log}"
    );
    assert!(!killed.join("resume").exists());
}

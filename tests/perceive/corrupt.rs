//! The corrupt-input corpus (tests/fixtures/corrupt/, written by its generate.py): every file is
//! read by the reader its name starts with and gives an error that names the file, never a panic
//! or an accepted value.

use std::path::Path;

use perceive::checkpoint::CheckpointFile;
use perceive::dataset::Recording;
use perceive::oculomotor::recordings::read_trials;
use perceive::sim::{ArmConfig, Scenario};
use perceive::vision::image::ColorImage;
use perceive::vision::pcd::PointCloud;

/// The error of reading `path` with the reader its name names.
fn read(path: &Path) -> Option<String> {
    let name = path.file_name()?.to_str()?;
    let error = |r: Result<(), String>| r.err();
    match name.split('_').next()? {
        "checkpoint" => error(
            CheckpointFile::open(path)
                .map(|_| ())
                .map_err(|e| e.to_string()),
        ),
        "pcd" => error(
            PointCloud::read_pcd(path)
                .map(|_| ())
                .map_err(|e| e.to_string()),
        ),
        "saccades" => error(read_trials(path).map(|_| ()).map_err(|e| e.to_string())),
        "png" => error(
            ColorImage::read_png(path)
                .map(|_| ())
                .map_err(|e| e.to_string()),
        ),
        "scenario" => error(Scenario::load(path).map(|_| ()).map_err(|e| e.to_string())),
        "arm" => error(ArmConfig::load(path).map(|_| ()).map_err(|e| e.to_string())),
        "mcap" => error(Recording::read(path).map(|_| ()).map_err(|e| e.to_string())),
        other => panic!("{name}: no reader for the prefix {other:?}"),
    }
}

#[test]
fn every_corrupt_file_is_a_clear_error() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/corrupt");
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x != "py" && x != "md"))
        .collect();
    files.sort();
    assert!(files.len() >= 20, "{} files", files.len());
    let mut failures = Vec::new();
    for path in &files {
        let name = path.file_name().unwrap().to_string_lossy().to_string();
        let outcome = std::panic::catch_unwind(|| read(path));
        match outcome {
            Err(_) => failures.push(format!("{name}: panicked")),
            Ok(None) => failures.push(format!("{name}: accepted")),
            Ok(Some(e)) if !e.contains(&name) => {
                failures.push(format!("{name}: the error does not name the file: {e}"))
            }
            Ok(Some(_)) => {}
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

//! The corrupt-input corpus (tests/fixtures/corrupt/, written by its generate.py): every file is
//! read by the reader its name starts with and gives an error that names the file, never a panic
//! or an accepted value; files that declare huge sizes are read again in a child process whose
//! memory is limited, so a reader that believes the declaration fails.

use std::path::{Path, PathBuf};

use perceive::checkpoint::CheckpointFile;
use perceive::dataset::Recording;
use perceive::experiment::Scenario;
use perceive::oculomotor::recordings::read_trials;
use perceive::sim::ArmConfig;
use perceive::vision::camera::Intrinsics;
use perceive::vision::image::ColorImage;
use perceive::vision::pcd::PointCloud;
use perceive_test_support::check_corrupt;

/// The core's prefixes (suite_ and trainconfig_ are perceive-eval's and perceive-train's).
const PREFIXES: [&str; 13] = [
    "checkpoint",
    "pcd",
    "saccades",
    "png",
    "scenario",
    "arm",
    "mcap",
    "urdf",
    "fixations",
    "intrinsics",
    "stimulus",
    "segments",
    "movie",
];

/// The error of reading `path` with the reader of `prefix`; `None` when it was accepted.
fn read(prefix: &str, path: &Path) -> Option<String> {
    fn error<T, E: std::fmt::Display>(r: Result<T, E>) -> Option<String> {
        r.err().map(|e| e.to_string())
    }
    match prefix {
        "checkpoint" => error(CheckpointFile::open(path)),
        "pcd" => error(PointCloud::read_pcd(path)),
        "saccades" => error(read_trials(path)),
        "png" => error(ColorImage::read_png(path)),
        "scenario" => error(Scenario::load(path)),
        "arm" => error(ArmConfig::load(path)),
        "mcap" => error(Recording::read(path)),
        "urdf" => error(perceive::dynamics::load_urdf_file(path)),
        "fixations" => error(perceive::saliency::dataset::read_fixations_csv(
            path,
            0.0,
            &["1".to_string()],
        )),
        "intrinsics" => error(Intrinsics::load(path)),
        "stimulus" => error(perceive::saliency::RgbImage::read(path)),
        "segments" => error(perceive::oculomotor::fit::SaccadeSegments::load(path)),
        "movie" => error(perceive::saliency::movie::MovieConfig::load(path)),
        other => panic!("{}: no reader for the prefix {other:?}", path.display()),
    }
}

fn corpus_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/corrupt")
}

#[test]
fn every_corrupt_file_is_a_clear_error() {
    let (files, failures) = check_corrupt(&corpus_dir(), &PREFIXES, read);
    assert!(files >= 45, "{files} files");
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// A path that names something endless (`/dev/zero`) is refused by every reader, after at most
/// `perceive::io::MAX_INPUT_BYTES`, with an error that names it; the readers that read a whole
/// file say the bound.
#[test]
fn an_endless_input_is_refused_by_every_reader() {
    let endless = Path::new("/dev/zero");
    for prefix in PREFIXES {
        let error = read(prefix, endless).unwrap_or_else(|| panic!("{prefix}: accepted"));
        assert!(error.contains("/dev/zero"), "{prefix}: {error}");
        if [
            "arm",
            "urdf",
            "scenario",
            "intrinsics",
            "segments",
            "movie",
            "checkpoint",
        ]
        .contains(&prefix)
        {
            assert!(error.contains("larger than 256 MiB"), "{prefix}: {error}");
        }
    }
}

/// Heap a child may use to read one file that declares a huge size (its data segment, with
/// the test binary's own): a reader that allocated what the file declares would fail.
const CHILD_DATA_LIMIT: u64 = 512 << 20;

/// Run in a child by [`huge_declarations_stay_within_memory`]: reads the file named by
/// `PERCEIVE_CORRUPT_FILE` (nothing when unset).
#[test]
fn read_one_corrupt_file_in_child() {
    if let Some(path) = std::env::var_os("PERCEIVE_CORRUPT_FILE") {
        let path = PathBuf::from(path);
        let name = path.file_name().unwrap().to_string_lossy().to_string();
        let error = read(name.split('_').next().unwrap(), &path);
        assert!(error.is_some(), "accepted");
        println!("refused: {}", error.unwrap_or_default());
    }
}

#[test]
fn huge_declarations_stay_within_memory() {
    use std::os::unix::process::CommandExt;
    let huge: Vec<PathBuf> = std::fs::read_dir(corpus_dir())
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.file_name().unwrap().to_string_lossy().contains("_huge_"))
        .collect();
    assert!(huge.len() >= 4, "{huge:?}");
    for path in huge {
        let mut child = std::process::Command::new(std::env::current_exe().unwrap());
        child
            .args([
                "--exact",
                "perceive::corrupt::read_one_corrupt_file_in_child",
                "--nocapture",
            ])
            .env("PERCEIVE_CORRUPT_FILE", &path);
        // SAFETY: setrlimit is async-signal-safe and touches only the child.
        unsafe {
            child.pre_exec(|| {
                let limit = libc::rlimit {
                    rlim_cur: CHILD_DATA_LIMIT,
                    rlim_max: CHILD_DATA_LIMIT,
                };
                if libc::setrlimit(libc::RLIMIT_DATA, &limit) != 0 {
                    return Err(std::io::Error::last_os_error());
                }
                Ok(())
            });
        }
        let out = child.output().unwrap();
        let text = String::from_utf8_lossy(&out.stdout).to_string()
            + &String::from_utf8_lossy(&out.stderr);
        assert!(
            out.status.success() && text.contains("refused:"),
            "{}: under a {} MiB data limit: {:?}\n{text}",
            path.display(),
            CHILD_DATA_LIMIT >> 20,
            out.status
        );
    }
}

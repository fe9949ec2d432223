//! Robustness checks of everything perceive reads and writes.
//!
//! - **Fuzz harnesses.** A [`Target`] runs one reader of an input format on arbitrary bytes
//!   and must return (an accepted value or an error), never panic, hang or allocate without
//!   bound. The cargo-fuzz binaries under `fuzz/` run the targets of [`TARGETS`] (and of
//!   `perceive_train::fuzzing`, `perceive_eval::fuzzing`) under libFuzzer. Readers that take a
//!   path get the bytes through a temporary file with the format's extension.
//! - **Fuzz smoke.** [`smoke`] runs a target over its committed corpus (`fuzz/corpus/NAME/`)
//!   and seeded mutants of it for a few seconds on stable Rust, so a regression in a reader
//!   fails `make test` without libFuzzer. For the text formats (TOML, JSON, URDF's XML), half the mutants are
//!   structure-aware ([`structured_mutant`]): the document parsed, its values changed, and
//!   written again, so that they reach the readers' checks of values and not only the
//!   parsers' syntax errors. [`replay`] then runs, once and unchanged, every input of the corpus
//!   that libFuzzer grew in earlier runs, minimized and kept in `fuzz/grown/NAME/`.
//! - **Corrupt-input corpus.** [`check_corrupt`] reads the files of tests/fixtures/corrupt/
//!   and wants errors that name the file.
//! - **Crash safety.** [`run_killed`] SIGKILLs a command after a delay and [`check_outputs`]
//!   checks that every file left under a final name is whole (outputs are written to a
//!   `.partial-` sibling and renamed, [`crate::io::write_atomic`]).

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::process::{Command, ExitStatus};
use std::time::{Duration, Instant};

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

mod structured;
pub use structured::{structured_mutant, Structure};

/// One reader under attack.
#[derive(Debug, Clone, Copy)]
pub struct Target {
    /// Name of the target (its cargo-fuzz binary and its corpus folder `fuzz/corpus/NAME`).
    pub name: &'static str,
    /// Runs the reader on one input.
    pub run: fn(&[u8]),
    /// How its input is built, for structure-aware mutants ([`structured_mutant`]).
    pub structure: Structure,
}

/// The core crate's targets.
pub const TARGETS: &[Target] = &[
    Target {
        name: "urdf",
        run: urdf,
        structure: Structure::Xml,
    },
    Target {
        name: "mcap",
        run: mcap,
        structure: Structure::Bytes,
    },
    Target {
        name: "checkpoint",
        run: checkpoint,
        structure: Structure::Bytes,
    },
    #[cfg(feature = "vision")]
    Target {
        name: "pcd",
        run: pcd,
        structure: Structure::Bytes,
    },
    #[cfg(feature = "vision")]
    Target {
        name: "rgbd_png",
        run: rgbd_png,
        structure: Structure::Bytes,
    },
    Target {
        name: "fixation_csv",
        run: fixation_csv,
        structure: Structure::Bytes,
    },
    Target {
        name: "fixation_map",
        run: fixation_map,
        structure: Structure::Bytes,
    },
    Target {
        name: "saccade_csv",
        run: saccade_csv,
        structure: Structure::Bytes,
    },
    Target {
        name: "config",
        run: config,
        structure: Structure::Toml { prefix: 1 },
    },
    Target {
        name: "sensitivity_part",
        run: sensitivity_part,
        structure: Structure::Json { prefix: 0 },
    },
    Target {
        name: "tune_part",
        run: tune_part,
        structure: Structure::Json { prefix: 0 },
    },
];

/// Runs `read` on a temporary file holding `data`, named with `extension`.
pub fn with_file(data: &[u8], extension: &str, read: impl FnOnce(&Path)) {
    let Ok(mut file) = tempfile::Builder::new()
        .prefix("perceive-fuzz-")
        .suffix(extension)
        .tempfile()
    else {
        return;
    };
    use std::io::Write;
    if file.write_all(data).and_then(|()| file.flush()).is_ok() {
        read(file.path());
    }
}

/// Runs `write` on a fresh scratch directory, removed afterwards; does nothing when none can be
/// made. For harnesses that follow a reader with what its command writes from what it read.
pub fn with_dir(write: impl FnOnce(&Path)) {
    if let Ok(dir) = tempfile::Builder::new().prefix("perceive-fuzz-").tempdir() {
        write(dir.path());
    }
}

fn urdf(data: &[u8]) {
    if let Ok(text) = std::str::from_utf8(data) {
        let _ = crate::dynamics::load_urdf_str(text);
    }
}

fn mcap(data: &[u8]) {
    let path = Path::new("fuzz.mcap");
    let _ = crate::dataset::Recording::from_bytes(path, data);
    with_file(data, ".mcap", |p| {
        let _ = crate::dataset::reader::read_messages(p);
        let _ = crate::dataset::reader::read_objects(p);
    });
}

/// A part of a sharded sensitivity sweep, read and merged on its own.
fn sensitivity_part(data: &[u8]) {
    use crate::affordance::sensitivity::{assemble, SensitivityPart, PART_FORMAT};
    with_file(data, ".json", |p| {
        if let Ok((shard, part)) = crate::shard::read_part::<SensitivityPart>(p, PART_FORMAT) {
            let _ = assemble(&[("fuzz".into(), shard, part)]);
        }
    });
}

/// A part of a sharded gain search, read and merged on its own.
fn tune_part(data: &[u8]) {
    use crate::control::gain_search::{merge_parts, PART_FORMAT};
    with_file(data, ".json", |p| {
        if let Ok((shard, part)) =
            crate::shard::read_part::<crate::control::TunePart>(p, PART_FORMAT)
        {
            let _ = merge_parts(&[("fuzz".into(), shard, part)]);
        }
    });
}

fn checkpoint(data: &[u8]) {
    let _ = crate::checkpoint::CheckpointFile::from_bytes(Path::new("fuzz.safetensors"), data);
}

#[cfg(feature = "vision")]
fn pcd(data: &[u8]) {
    let _ = crate::vision::pcd::PointCloud::from_pcd_bytes(Path::new("fuzz.pcd"), data);
}

/// The first byte picks colour or depth (millimetres or Kinect units); the rest is the PNG.
#[cfg(feature = "vision")]
fn rgbd_png(data: &[u8]) {
    let Some((&kind, png)) = data.split_first() else {
        return;
    };
    with_file(png, ".png", |p| match kind % 3 {
        0 => {
            let _ = crate::vision::image::ColorImage::read_png(p);
        }
        1 => {
            let _ = crate::vision::image::DepthImage::read_png(p, 1000.0);
        }
        _ => {
            let _ = crate::vision::image::DepthImage::read_png(p, 5000.0);
        }
    });
}

fn fixation_csv(data: &[u8]) {
    let names = ["1".to_string(), "img".to_string(), "a".to_string()];
    with_file(data, ".csv", |p| {
        let _ = crate::saliency::dataset::read_fixations_csv(p, 1.0, &names);
    });
}

fn fixation_map(data: &[u8]) {
    with_file(data, ".png", |p| {
        let _ = crate::saliency::dataset::image_size(p);
        let _ = crate::saliency::Plane::read(p);
    });
}

fn saccade_csv(data: &[u8]) {
    with_file(data, ".csv", |p| {
        let _ = crate::oculomotor::recordings::read_trials(p);
    });
}

/// The TOML configurations of the core; the first byte picks the reader.
fn config(data: &[u8]) {
    let Some((&kind, text)) = data.split_first() else {
        return;
    };
    with_file(text, ".toml", |p| match kind % 8 {
        0 => {
            let _ = crate::sim::Scenario::load(p);
        }
        1 => {
            let _ = crate::sim::ArmConfig::load(p);
        }
        2 => {
            let _ = crate::affordance::config::AffordanceConfig::read(p);
        }
        3 => {
            let _ = crate::oculomotor::InfomaxParams::load(p);
        }
        #[cfg(feature = "vision")]
        4 => {
            let _ = crate::vision::camera::Intrinsics::load(p);
        }
        6 => {
            let _ = crate::oculomotor::fit::SaccadeSegments::load(p);
        }
        7 => {
            let _ = crate::saliency::movie::MovieConfig::load(p);
        }
        _ => {
            let _ = crate::saliency::dataset::DatasetToml::read(p);
        }
    });
}

/// Checks the files of the corrupt-input corpus `dir` (tests/fixtures/corrupt) whose names
/// start with one of `prefixes` followed by `_`: `read` must return the error's text (`None`
/// when the file was accepted), the error must name the file, and nothing may panic. Returns
/// how many files were read and the failures, one line each.
pub fn check_corrupt(
    dir: &Path,
    prefixes: &[&str],
    read: impl Fn(&str, &Path) -> Option<String>,
) -> (usize, Vec<String>) {
    let mut files: Vec<(String, PathBuf)> = match std::fs::read_dir(dir) {
        Ok(entries) => entries
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter_map(|p| Some((p.file_name()?.to_str()?.to_string(), p)))
            .filter(|(name, _)| prefixes.iter().any(|x| name.starts_with(&format!("{x}_"))))
            .collect(),
        Err(e) => return (0, vec![format!("{}: {e}", dir.display())]),
    };
    files.sort();
    let mut failures = Vec::new();
    for (name, path) in &files {
        let prefix = name.split('_').next().unwrap_or_default();
        match catch_unwind(AssertUnwindSafe(|| read(prefix, path))) {
            Err(_) => failures.push(format!("{name}: panicked")),
            Ok(None) => failures.push(format!("{name}: accepted")),
            Ok(Some(e)) if !e.contains(name.as_str()) => {
                failures.push(format!("{name}: the error does not name the file: {e}"))
            }
            Ok(Some(_)) => {}
        }
    }
    (files.len(), failures)
}

/// What a [`smoke`] run did.
#[derive(Debug, Clone, PartialEq)]
pub struct SmokeReport {
    /// Inputs run (corpus files unchanged, then mutants).
    pub executions: usize,
    /// Corpus files the mutants came from.
    pub corpus_files: usize,
    /// The slowest single input.
    pub slowest: Duration,
}

/// One input slower than this is a hang (`PERCEIVE_FUZZ_HANG_MS` overrides it).
pub const HANG: Duration = Duration::from_secs(5);

fn hang_limit() -> Duration {
    std::env::var("PERCEIVE_FUZZ_HANG_MS")
        .ok()
        .and_then(|v| v.parse().ok())
        .map(Duration::from_millis)
        .unwrap_or(HANG)
}

/// The files of the corpus folder `dir`, sorted by name.
pub fn corpus(dir: &Path) -> Result<Vec<(PathBuf, Vec<u8>)>, String> {
    let entries = std::fs::read_dir(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let mut files: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_file())
        .collect();
    files.sort();
    files
        .into_iter()
        .map(|p| {
            let bytes = std::fs::read(&p).map_err(|e| format!("{}: {e}", p.display()))?;
            Ok((p, bytes))
        })
        .collect()
}

/// Runs `target` on every file of the corpus folder `dir` unchanged and then on `mutants`
/// seeded mutations of them (bit flips, interesting bytes and numbers, truncation, deletion,
/// duplication, insertion, splicing two files). A panic or a hang is an error that saves the
/// input under the system's temporary folder and names it.
pub fn smoke(
    target: &Target,
    dir: &Path,
    mutants: usize,
    seed: u64,
) -> Result<SmokeReport, String> {
    let files = corpus(dir)?;
    if files.is_empty() {
        return Err(format!("{}: an empty corpus", dir.display()));
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let inputs = files
        .iter()
        .map(|(_, b)| b.clone())
        .chain((0..mutants).map(|_| mutant(target.structure, &files, &mut rng)));
    let (executions, slowest) = run_each(target, inputs, &format!("{seed}"))?;
    Ok(SmokeReport {
        executions,
        corpus_files: files.len(),
        slowest,
    })
}

/// Runs `target` once on each of `inputs`: how many ran and the slowest. A panic or a hang is an
/// error that saves the input under the system's temporary folder (its name carries `label`)
/// and names it.
fn run_each(
    target: &Target,
    inputs: impl Iterator<Item = Vec<u8>>,
    label: &str,
) -> Result<(usize, Duration), String> {
    let mut slowest = Duration::ZERO;
    let mut executions = 0;
    let hang = hang_limit();
    for (i, input) in inputs.enumerate() {
        let start = Instant::now();
        let outcome = catch_unwind(AssertUnwindSafe(|| (target.run)(&input)));
        let took = start.elapsed();
        executions += 1;
        slowest = slowest.max(took);
        let what = match outcome {
            Err(_) => "panicked",
            Ok(()) if took > hang => "hung",
            Ok(()) => continue,
        };
        let saved = std::env::temp_dir().join(format!("perceive-fuzz-{}-{label}-{i}", target.name));
        let note = match std::fs::write(&saved, &input) {
            Ok(()) => format!("saved as {}", saved.display()),
            Err(e) => format!("not saved: {e}"),
        };
        return Err(format!(
            "target {}: input {i} ({} bytes) {what} after {took:?}; {note}",
            target.name,
            input.len()
        ));
    }
    Ok((executions, slowest))
}

/// Runs `target` once on every file of the folder `dir` unchanged: the corpus that libFuzzer
/// grew in earlier runs, minimized and kept in the repository (fuzz/grown/NAME, written by
/// fuzz/grown.py). A panic or a hang is an error as in [`smoke`].
pub fn replay(target: &Target, dir: &Path) -> Result<SmokeReport, String> {
    let files = corpus(dir)?;
    let corpus_files = files.len();
    let (executions, slowest) = run_each(target, files.into_iter().map(|(_, b)| b), "grown")?;
    Ok(SmokeReport {
        executions,
        corpus_files,
        slowest,
    })
}

/// Mutants per target in `make test`'s smoke; `PERCEIVE_FUZZ_MUTANTS` overrides it.
pub const SMOKE_MUTANTS: usize = 2000;

/// [`smoke`] of each of `targets` over its folder `fuzz_dir/corpus/NAME`, with
/// [`SMOKE_MUTANTS`] mutants (or `PERCEIVE_FUZZ_MUTANTS`), seed 0, then [`replay`] of its grown
/// corpus `fuzz_dir/grown/NAME` where there is one, printing a line for each;
/// also checks that each target has its cargo-fuzz binary (`fuzz_dir/fuzz_targets/NAME.rs`,
/// declared in `fuzz_dir/Cargo.toml`). Returns the failures, one line each.
pub fn smoke_all(targets: &[Target], fuzz_dir: &Path) -> Vec<String> {
    let mutants = std::env::var("PERCEIVE_FUZZ_MUTANTS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(SMOKE_MUTANTS);
    let manifest = std::fs::read_to_string(fuzz_dir.join("Cargo.toml")).unwrap_or_default();
    let mut failures = Vec::new();
    for target in targets {
        let binary = fuzz_dir.join(format!("fuzz_targets/{}.rs", target.name));
        if !binary.is_file() || !manifest.contains(&format!("name = \"{}\"", target.name)) {
            failures.push(format!(
                "target {}: no cargo-fuzz binary {} declared in {}",
                target.name,
                binary.display(),
                fuzz_dir.join("Cargo.toml").display()
            ));
        }
        let start = Instant::now();
        match smoke(target, &fuzz_dir.join("corpus").join(target.name), mutants, 0) {
            Ok(r) => println!(
                "fuzz smoke {:<18} {:>6} inputs from {:>3} corpus files in {:>6.2} s (slowest {:?})",
                target.name,
                r.executions,
                r.corpus_files,
                start.elapsed().as_secs_f64(),
                r.slowest
            ),
            Err(e) => failures.push(e),
        }
        let grown = fuzz_dir.join("grown").join(target.name);
        if grown.is_dir() {
            let start = Instant::now();
            match replay(target, &grown) {
                Ok(r) => println!(
                    "fuzz replay {:<18} {:>6} grown inputs in {:>6.2} s (slowest {:?})",
                    target.name,
                    r.executions,
                    start.elapsed().as_secs_f64(),
                    r.slowest
                ),
                Err(e) => failures.push(e),
            }
        }
    }
    failures
}

/// Runs `command` and SIGKILLs it after `after` unless it ended first: its exit status when
/// it ended by itself, `None` when it was killed.
pub fn run_killed(command: &mut Command, after: Duration) -> std::io::Result<Option<ExitStatus>> {
    let mut child = command
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()?;
    let start = Instant::now();
    loop {
        if let Some(status) = child.try_wait()? {
            return Ok(Some(status));
        }
        if start.elapsed() >= after {
            // Child::kill sends SIGKILL on Unix.
            child.kill()?;
            child.wait()?;
            return Ok(None);
        }
        std::thread::sleep(Duration::from_millis(2));
    }
}

/// Checks every file under `dir` (recursively) that has a final name (not `.partial-…`) for
/// being whole by its extension: `.mcap` reads as a recording's message stream, `.safetensors`
/// parses, `.json` and `.toml` parse, `.svg` ends with `</svg>`, `.png` decodes, `.md` and
/// `.csv` are UTF-8 ending in a newline. Returns the files checked and the failures.
pub fn check_outputs(dir: &Path) -> (usize, Vec<String>) {
    let mut checked = 0;
    let mut failures = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        let Ok(entries) = std::fs::read_dir(&d) else {
            continue;
        };
        for path in entries.filter_map(|e| e.ok().map(|e| e.path())) {
            let name = path.file_name().unwrap_or_default().to_string_lossy();
            if path.is_dir() {
                stack.push(path);
                continue;
            }
            if name.starts_with(".partial-") {
                continue;
            }
            checked += 1;
            if let Err(why) = check_whole(&path) {
                failures.push(format!("{}: {why}", path.display()));
            }
        }
    }
    (checked, failures)
}

fn check_whole(path: &Path) -> Result<(), String> {
    let bytes = std::fs::read(path).map_err(|e| e.to_string())?;
    let text = || std::str::from_utf8(&bytes).map_err(|e| e.to_string());
    let ends_in_newline = |t: &str| {
        if t.ends_with('\n') {
            Ok(())
        } else {
            Err("does not end in a newline".to_string())
        }
    };
    match path
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or_default()
    {
        "mcap" => crate::dataset::reader::visit_messages(path, |_| {
            Ok::<(), crate::dataset::DatasetError>(())
        })
        .map_err(|e| e.to_string()),
        "safetensors" => safetensors::SafeTensors::deserialize(&bytes)
            .map(|_| ())
            .map_err(|e| e.to_string()),
        "json" => serde_json::from_slice::<serde_json::Value>(&bytes)
            .map(|_| ())
            .map_err(|e| e.to_string()),
        "toml" => toml::from_str::<toml::Table>(text()?)
            .map(|_| ())
            .map_err(|e| e.to_string()),
        "svg" => {
            if text()?.trim_end().ends_with("</svg>") {
                Ok(())
            } else {
                Err("does not end with </svg>".into())
            }
        }
        "png" => image::load_from_memory(&bytes)
            .map(|_| ())
            .map_err(|e| e.to_string()),
        "md" | "csv" => ends_in_newline(text()?),
        _ => Ok(()),
    }
}

const INTERESTING_BYTES: [u8; 8] = [0, 1, 0x7f, 0x80, 0xff, b'-', b'.', b'\n'];
const INTERESTING_NUMBERS: [&str; 12] = [
    "0",
    "-1",
    "1e308",
    "-1e308",
    "nan",
    "inf",
    "NaN",
    "99999999999999999999",
    "4294967296",
    "1e-320",
    "2147483648",
    "",
];

/// One mutant of a corpus file: for a text target, half the time a structure-aware one
/// ([`structured_mutant`]), else (or when the file does not parse) a byte-level one.
fn mutant(structure: Structure, files: &[(PathBuf, Vec<u8>)], rng: &mut ChaCha8Rng) -> Vec<u8> {
    if structure != Structure::Bytes && rng.random_range(0..2) == 0 {
        let file = &files[rng.random_range(0..files.len())].1;
        if let Some(m) = structured_mutant(structure, file, rng.random()) {
            return m;
        }
    }
    mutate(files, rng)
}

/// One byte-level mutant of a corpus file (one to four stacked mutations).
fn mutate(files: &[(PathBuf, Vec<u8>)], rng: &mut ChaCha8Rng) -> Vec<u8> {
    let mut data = files[rng.random_range(0..files.len())].1.clone();
    for _ in 0..rng.random_range(1..=4) {
        let n = data.len();
        match rng.random_range(0..9) {
            0 if n > 0 => {
                let i = rng.random_range(0..n);
                data[i] ^= 1 << rng.random_range(0..8);
            }
            1 if n > 0 => {
                let i = rng.random_range(0..n);
                data[i] = INTERESTING_BYTES[rng.random_range(0..INTERESTING_BYTES.len())];
            }
            2 if n >= 4 => {
                // A little-endian size word: zero, huge or all ones.
                let word: u32 = [0, 0x7fff_ffff, 0xffff_ffff, 0x1000_0000][rng.random_range(0..4)];
                let i = rng.random_range(0..=n - 4);
                data[i..i + 4].copy_from_slice(&word.to_le_bytes());
            }
            3 if n > 0 => data.truncate(rng.random_range(0..n)),
            4 if n > 1 => {
                let a = rng.random_range(0..n);
                let b = rng.random_range(a..=n.min(a + 64));
                data.drain(a..b);
            }
            5 if n > 1 => {
                let a = rng.random_range(0..n);
                let b = rng.random_range(a..=n.min(a + 64));
                let copy = data[a..b].to_vec();
                let at = rng.random_range(0..=n);
                data.splice(at..at, copy);
            }
            6 => {
                let at = rng.random_range(0..=n);
                let extra: Vec<u8> = (0..rng.random_range(1..16)).map(|_| rng.random()).collect();
                data.splice(at..at, extra);
            }
            7 if files.len() > 1 => {
                let other = &files[rng.random_range(0..files.len())].1;
                let cut = rng.random_range(0..=n);
                let from = rng.random_range(0..=other.len());
                data.truncate(cut);
                data.extend_from_slice(&other[from..]);
            }
            _ => replace_number(&mut data, rng),
        }
    }
    data
}

/// Replaces one run of ASCII digits with an interesting number (text formats' sizes and
/// values).
fn replace_number(data: &mut Vec<u8>, rng: &mut ChaCha8Rng) {
    let starts: Vec<usize> = (0..data.len())
        .filter(|&i| data[i].is_ascii_digit() && (i == 0 || !data[i - 1].is_ascii_digit()))
        .collect();
    if starts.is_empty() {
        return;
    }
    let a = starts[rng.random_range(0..starts.len())];
    let b = (a..data.len())
        .find(|&i| !data[i].is_ascii_digit())
        .unwrap_or(data.len());
    let number = INTERESTING_NUMBERS[rng.random_range(0..INTERESTING_NUMBERS.len())];
    data.splice(a..b, number.bytes());
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mutants_are_seeded() {
        let files = vec![
            (
                PathBuf::from("a"),
                b"POINTS 12\nDATA ascii\n1 2 3\n".to_vec(),
            ),
            (PathBuf::from("b"), vec![0u8; 40]),
        ];
        let run = |seed| {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            (0..50)
                .map(|_| mutate(&files, &mut rng))
                .collect::<Vec<_>>()
        };
        assert_eq!(run(3), run(3));
        assert_ne!(run(3), run(4));
        assert!(run(3).iter().any(|m| m != &files[0].1 && m != &files[1].1));
    }

    #[test]
    fn a_panicking_reader_is_reported_with_its_input() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("seed"), b"fine").unwrap();
        let target = Target {
            name: "panics_on_empty",
            run: |d| assert!(!d.is_empty()),
            structure: Structure::Bytes,
        };
        let error = smoke(&target, dir.path(), 2000, 1).unwrap_err();
        assert!(
            error.contains("panicked") && error.contains("saved as"),
            "{error}"
        );
    }

    #[test]
    fn a_grown_corpus_is_replayed_unchanged_and_a_panic_on_it_names_the_input() {
        let dir = tempfile::tempdir().unwrap();
        for (name, bytes) in [("a", &b"fine"[..]), ("b", b"also fine"), ("c", b"")] {
            std::fs::write(dir.path().join(name), bytes).unwrap();
        }
        let never_panics = Target {
            name: "never_panics",
            run: |_| {},
            structure: Structure::Bytes,
        };
        let report = replay(&never_panics, dir.path()).unwrap();
        assert_eq!((report.executions, report.corpus_files), (3, 3));
        let panics_on_empty = Target {
            name: "panics_on_empty_grown",
            run: |d| assert!(!d.is_empty()),
            structure: Structure::Bytes,
        };
        let error = replay(&panics_on_empty, dir.path()).unwrap_err();
        assert!(
            error.contains("input 2 (0 bytes) panicked") && error.contains("grown"),
            "{error}"
        );
        assert!(replay(&never_panics, &dir.path().join("missing")).is_err());
    }
}

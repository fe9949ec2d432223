//! The fuzz harnesses of every reader of perceive, perceive-train and perceive-eval, kept out
//! of the three libraries: a workspace member that no binary depends on, used by the cargo-fuzz
//! binaries of `fuzz/` and by the fuzz smoke of `make test` (`tests/smoke.rs`).
//!
//! - **Harnesses.** A [`Target`] runs one reader of an input format on arbitrary bytes and must
//!   return (an accepted value or an error), never panic, hang or allocate without bound.
//!   [`TARGETS`] lists them all. Readers that take a path get the bytes through a temporary file
//!   with the format's extension ([`with_file`]).
//! - **Smoke.** [`smoke`] runs a target over its committed seed corpus (`fuzz/corpus/NAME/`) and
//!   seeded mutants of it on stable Rust, so a regression in a reader fails `make test` without
//!   libFuzzer. For the text formats (TOML, JSON, URDF's XML), half the mutants are
//!   structure-aware ([`structured_mutant`]): the document parsed, its values changed, and
//!   written again, so that they reach the readers' checks of values and not only the parsers'
//!   syntax errors.
//! - **Replay.** [`replay`] runs, once and unchanged, every input that libFuzzer grew in earlier
//!   runs, minimized and kept as one archive per target (`fuzz/grown/NAME.tar.gz`).

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

mod eval;
mod structured;
mod train;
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

/// Every target: the core's readers, then perceive-train's and perceive-eval's.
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
    Target {
        name: "pcd",
        run: pcd,
        structure: Structure::Bytes,
    },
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
    Target {
        name: "train_config",
        run: train::train_config,
        structure: Structure::Toml { prefix: 1 },
    },
    Target {
        name: "suite",
        run: eval::suite,
        structure: Structure::Toml { prefix: 0 },
    },
    Target {
        name: "candle_checkpoint",
        run: eval::candle_checkpoint,
        structure: Structure::Bytes,
    },
    Target {
        name: "suite_part",
        run: eval::suite_part,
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
        let _ = perceive::dynamics::load_urdf_str(text);
    }
}

fn mcap(data: &[u8]) {
    let path = Path::new("fuzz.mcap");
    let _ = perceive::dataset::Recording::from_bytes(path, data);
    with_file(data, ".mcap", |p| {
        let _ = perceive::dataset::reader::read_messages(p);
        let _ = perceive::dataset::reader::read_objects(p);
    });
}

/// A part of a sharded sensitivity sweep, read and merged on its own.
fn sensitivity_part(data: &[u8]) {
    use perceive::affordance::sensitivity::{assemble, SensitivityPart, PART_FORMAT};
    with_file(data, ".json", |p| {
        if let Ok((shard, part)) = perceive::shard::read_part::<SensitivityPart>(p, PART_FORMAT) {
            let _ = assemble(&[("fuzz".into(), shard, part)]);
        }
    });
}

/// A part of a sharded gain search, read and merged on its own.
fn tune_part(data: &[u8]) {
    use perceive::experiment::gain_search::{merge_parts, PART_FORMAT};
    with_file(data, ".json", |p| {
        if let Ok((shard, part)) =
            perceive::shard::read_part::<perceive::experiment::TunePart>(p, PART_FORMAT)
        {
            let _ = merge_parts(&[("fuzz".into(), shard, part)]);
        }
    });
}

fn checkpoint(data: &[u8]) {
    let _ = perceive::checkpoint::CheckpointFile::from_bytes(Path::new("fuzz.safetensors"), data);
}

fn pcd(data: &[u8]) {
    let _ = perceive::vision::pcd::PointCloud::from_pcd_bytes(Path::new("fuzz.pcd"), data);
}

/// The first byte picks colour or depth (millimetres or Kinect units); the rest is the PNG.
fn rgbd_png(data: &[u8]) {
    let Some((&kind, png)) = data.split_first() else {
        return;
    };
    with_file(png, ".png", |p| match kind % 3 {
        0 => {
            let _ = perceive::vision::image::ColorImage::read_png(p);
        }
        1 => {
            let _ = perceive::vision::image::DepthImage::read_png(p, 1000.0);
        }
        _ => {
            let _ = perceive::vision::image::DepthImage::read_png(p, 5000.0);
        }
    });
}

fn fixation_csv(data: &[u8]) {
    let names = ["1".to_string(), "img".to_string(), "a".to_string()];
    with_file(data, ".csv", |p| {
        let _ = perceive::saliency::dataset::read_fixations_csv(p, 1.0, &names);
    });
}

fn fixation_map(data: &[u8]) {
    with_file(data, ".png", |p| {
        let _ = perceive::saliency::dataset::image_size(p);
        let _ = perceive::saliency::Plane::read(p);
    });
}

fn saccade_csv(data: &[u8]) {
    with_file(data, ".csv", |p| {
        let _ = perceive::oculomotor::recordings::read_trials(p);
    });
}

/// The TOML configurations of the core; the first byte picks the reader.
fn config(data: &[u8]) {
    let Some((&kind, text)) = data.split_first() else {
        return;
    };
    with_file(text, ".toml", |p| match kind % 8 {
        0 => {
            let _ = perceive::experiment::Scenario::load(p);
        }
        1 => {
            let _ = perceive::sim::ArmConfig::load(p);
        }
        2 => {
            let _ = perceive::affordance::config::AffordanceConfig::read(p);
        }
        3 => {
            let _ = perceive::oculomotor::InfomaxParams::load(p);
        }
        4 => {
            let _ = perceive::vision::camera::Intrinsics::load(p);
        }
        6 => {
            let _ = perceive::oculomotor::fit::SaccadeSegments::load(p);
        }
        7 => {
            let _ = perceive::saliency::movie::MovieConfig::load(p);
        }
        _ => {
            let _ = perceive::saliency::dataset::DatasetToml::read(p);
        }
    });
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

/// The inputs of a grown-corpus archive (`fuzz/grown/NAME.tar.gz`), in the archive's order:
/// each regular file must be named by the SHA-1 of its bytes, as libFuzzer names the inputs it
/// keeps (so an archive holds each input once, and a renamed or edited one is caught).
pub fn grown_inputs(archive: &Path) -> Result<Vec<(String, Vec<u8>)>, String> {
    use sha1::Digest;
    use std::io::Read;
    let at = |e: std::io::Error| format!("{}: {e}", archive.display());
    let file = std::fs::File::open(archive).map_err(at)?;
    let mut tar = tar::Archive::new(flate2::read::GzDecoder::new(file));
    let mut inputs = Vec::new();
    for entry in tar.entries().map_err(at)? {
        let mut entry = entry.map_err(at)?;
        if !entry.header().entry_type().is_file() {
            continue;
        }
        let name = entry
            .path()
            .map_err(at)?
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let mut bytes = Vec::new();
        entry.read_to_end(&mut bytes).map_err(at)?;
        let digest: String = sha1::Sha1::digest(&bytes)
            .iter()
            .map(|b| format!("{b:02x}"))
            .collect();
        if name != digest {
            return Err(format!(
                "{}: input {name:?} is not named by the SHA-1 of its bytes ({digest})",
                archive.display()
            ));
        }
        inputs.push((name, bytes));
    }
    Ok(inputs)
}

/// Runs `target` once on every input of the grown-corpus archive `archive` unchanged
/// ([`grown_inputs`]). A panic or a hang is an error as in [`smoke`].
pub fn replay(target: &Target, archive: &Path) -> Result<SmokeReport, String> {
    let inputs = grown_inputs(archive)?;
    let corpus_files = inputs.len();
    let (executions, slowest) = run_each(target, inputs.into_iter().map(|(_, b)| b), "grown")?;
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
/// corpus `fuzz_dir/grown/NAME.tar.gz` where there is one, printing a line for each;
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
        let grown = fuzz_dir
            .join("grown")
            .join(format!("{}.tar.gz", target.name));
        if grown.is_file() {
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

    /// A gzipped tar of `inputs` (name, bytes), as `make fuzz-pack` writes one.
    fn archive(dir: &Path, inputs: &[(&str, &[u8])]) -> PathBuf {
        let path = dir.join("grown.tar.gz");
        let gz = flate2::write::GzEncoder::new(
            std::fs::File::create(&path).unwrap(),
            flate2::Compression::default(),
        );
        let mut tar = tar::Builder::new(gz);
        for (name, bytes) in inputs {
            let mut header = tar::Header::new_gnu();
            header.set_size(bytes.len() as u64);
            header.set_mode(0o644);
            header.set_cksum();
            tar.append_data(&mut header, format!("./{name}"), *bytes)
                .unwrap();
        }
        tar.into_inner().unwrap().finish().unwrap();
        path
    }

    fn sha1_name(bytes: &[u8]) -> String {
        use sha1::Digest;
        sha1::Sha1::digest(bytes)
            .iter()
            .map(|b| format!("{b:02x}"))
            .collect()
    }

    #[test]
    fn a_grown_corpus_is_replayed_unchanged_and_a_panic_on_it_names_the_input() {
        let dir = tempfile::tempdir().unwrap();
        let inputs: Vec<(String, &[u8])> = [&b"fine"[..], b"also fine", b""]
            .iter()
            .map(|b| (sha1_name(b), *b))
            .collect();
        let named: Vec<(&str, &[u8])> = inputs.iter().map(|(n, b)| (n.as_str(), *b)).collect();
        let grown = archive(dir.path(), &named);
        let never_panics = Target {
            name: "never_panics",
            run: |_| {},
            structure: Structure::Bytes,
        };
        let report = replay(&never_panics, &grown).unwrap();
        assert_eq!((report.executions, report.corpus_files), (3, 3));
        let panics_on_empty = Target {
            name: "panics_on_empty_grown",
            run: |d| assert!(!d.is_empty()),
            structure: Structure::Bytes,
        };
        let error = replay(&panics_on_empty, &grown).unwrap_err();
        assert!(
            error.contains("input 2 (0 bytes) panicked") && error.contains("grown"),
            "{error}"
        );
        assert!(replay(&never_panics, &dir.path().join("missing.tar.gz")).is_err());
    }

    #[test]
    fn a_grown_input_not_named_by_its_digest_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        let grown = archive(dir.path(), &[("0000", b"fine")]);
        let error = grown_inputs(&grown).unwrap_err();
        assert!(
            error.contains("\"0000\"") && error.contains("SHA-1"),
            "{error}"
        );
    }
}

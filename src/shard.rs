//! Sharded runs for cluster job runners (Slurm array jobs, Kubernetes indexed Jobs): a run's
//! independent work items are numbered, shard `K/N` takes the items whose number leaves K on
//! division by N, writes what it found as a *part* (`part-K-of-N.json`), and a merge of all N
//! parts gives the same result as one run over everything. Used by `perceive-eval run
//! --shard` (experiment suites) and `perceive affordance sensitivity --shard` (the Chapter 4
//! sensitivity sweep).

use std::path::{Path, PathBuf};

use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

/// Errors of sharded runs: a shard or part that does not fit, a part that cannot be read or
/// written. Each names the part or the argument.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ShardError {
    /// A `--shard` argument, a part or a set of parts that does not fit the run.
    #[error("{0}")]
    Invalid(String),
    /// A part or a folder of parts that cannot be read.
    #[error("reading {path}: {reason}")]
    Read {
        /// The file or folder.
        path: String,
        /// Why.
        reason: String,
    },
    /// A part that cannot be written.
    #[error(transparent)]
    Output(#[from] crate::io::OutputError),
}

/// Results of sharded runs.
pub type Result<T> = std::result::Result<T, ShardError>;

/// Which share of a run's work items a process takes (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// Which shard, from 0 (a Kubernetes `JOB_COMPLETION_INDEX`, a Slurm array task id
    /// counted from 0).
    pub index: usize,
    /// How many shards.
    pub count: usize,
}

impl Shard {
    /// The whole run in one process.
    pub const WHOLE: Shard = Shard { index: 0, count: 1 };

    /// Parses `K/N` (0 ≤ K < N).
    pub fn parse(text: &str) -> Result<Self> {
        let bad = || {
            ShardError::Invalid(format!(
                "--shard {text:?}: expected K/N with 0 <= K < N, e.g. 0/4 (shards count from 0)"
            ))
        };
        let (k, n) = text.split_once('/').ok_or_else(bad)?;
        let index: usize = k.trim().parse().map_err(|_| bad())?;
        let count: usize = n.trim().parse().map_err(|_| bad())?;
        if count == 0 || index >= count {
            return Err(bad());
        }
        Ok(Self { index, count })
    }

    /// Whether work item `item` is this shard's.
    pub fn takes(self, item: usize) -> bool {
        item % self.count == self.index
    }

    /// The part file's name: `part-K-of-N.json`.
    pub fn file_name(self) -> String {
        format!("part-{}-of-{}.json", self.index, self.count)
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// A part file: what kind of run wrote it, which shard, and what the shard found.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct PartFile<T> {
    format: String,
    shard: Shard,
    part: T,
}

/// Writes `part`, shard `shard` of a run of kind `format`, atomically into `dir` (created when
/// missing) as `part-K-of-N.json`; returns its path.
pub fn write_part<T: Serialize>(
    dir: &Path,
    format: &str,
    shard: Shard,
    part: &T,
) -> Result<PathBuf> {
    let path = dir.join(shard.file_name());
    let bytes = serde_json::to_vec(&PartFile {
        format: format.to_string(),
        shard,
        part,
    })
    .map_err(|e| ShardError::Invalid(format!("part {}: {e}", path.display())))?;
    crate::io::write_atomic(&path, &bytes)?;
    Ok(path)
}

/// Reads a part written by [`write_part`] with the same `format`; anything else is an error
/// naming the file.
pub fn read_part<T: DeserializeOwned>(path: &Path, format: &str) -> Result<(Shard, T)> {
    let bytes = crate::io::read_bounded(path, crate::io::MAX_INPUT_BYTES).map_err(|e| {
        ShardError::Read {
            path: format!("part {}", path.display()),
            reason: e.to_string(),
        }
    })?;
    let file: PartFile<T> = serde_json::from_slice(&bytes).map_err(|e| {
        ShardError::Invalid(format!(
            "part {}: not a {format:?} part written with --shard: {e}",
            path.display()
        ))
    })?;
    if file.format != format {
        return Err(ShardError::Invalid(format!(
            "part {}: a {:?} part, expected {format:?}",
            path.display(),
            file.format
        )));
    }
    if !(file.shard.count > 0 && file.shard.index < file.shard.count) {
        return Err(ShardError::Invalid(format!(
            "part {}: shard {} is not K/N with K < N",
            path.display(),
            file.shard
        )));
    }
    Ok((file.shard, file.part))
}

/// `path` itself when it is not a directory, else the `part-*.json` files in it, by name.
pub fn part_files(path: &Path) -> Result<Vec<PathBuf>> {
    if !path.is_dir() {
        return Ok(vec![path.to_path_buf()]);
    }
    let mut files: Vec<PathBuf> = std::fs::read_dir(path)
        .map_err(|e| ShardError::Read {
            path: path.display().to_string(),
            reason: e.to_string(),
        })?
        .filter_map(|entry| entry.ok().map(|e| e.path()))
        .filter(|p| {
            p.file_name()
                .and_then(|n| n.to_str())
                .is_some_and(|n| n.starts_with("part-") && n.ends_with(".json"))
        })
        .collect();
    files.sort();
    if files.is_empty() {
        return Err(ShardError::Invalid(format!(
            "{} holds no part-*.json files",
            path.display()
        )));
    }
    Ok(files)
}

/// Reads every part named by `paths` (files, or directories of parts), in order, each with
/// the name it is read from.
pub fn read_parts<T: DeserializeOwned>(
    paths: &[PathBuf],
    format: &str,
) -> Result<Vec<(String, Shard, T)>> {
    let mut parts = Vec::new();
    for path in paths {
        for file in part_files(path)? {
            let (shard, part) = read_part(&file, format)?;
            parts.push((file.display().to_string(), shard, part));
        }
    }
    Ok(parts)
}

/// Checks that `shards` (each with the name of its part) are shards 0..N of one N, each once.
/// Memory is bounded by the parts given, not by the count they declare (a part may declare
/// any count up to `usize::MAX`).
pub fn check_complete<'a>(shards: impl IntoIterator<Item = (&'a str, Shard)>) -> Result<()> {
    let shards: Vec<(&str, Shard)> = shards.into_iter().collect();
    let Some(&(first_name, first_shard)) = shards.first() else {
        return Err(ShardError::Invalid("no parts to merge".into()));
    };
    for &(name, shard) in &shards {
        if shard.index >= shard.count {
            return Err(ShardError::Invalid(format!(
                "{name} is shard {shard}, not K/N with K < N"
            )));
        }
        if shard.count != first_shard.count {
            return Err(ShardError::Invalid(format!("{name} is shard {shard} but {first_name} is shard {first_shard}: parts of one run \
             share their shard count")));
        }
    }
    // In index order; a stable sort keeps the parts of one index in the order given.
    let mut by_index = shards;
    by_index.sort_by_key(|&(_, shard)| shard.index);
    for pair in by_index.windows(2) {
        let ((other, _), (name, shard)) = (pair[0], pair[1]);
        if pair[0].1.index == shard.index {
            return Err(ShardError::Invalid(format!(
                "{name} and {other} are both shard {shard}"
            )));
        }
    }
    // Distinct indices below the count: the first index not where 0, 1, 2, ... would be.
    let missing = by_index
        .iter()
        .enumerate()
        .find(|&(k, &(_, shard))| shard.index != k)
        .map_or(by_index.len(), |(k, _)| k);
    if missing < first_shard.count {
        return Err(ShardError::Invalid(format!(
            "shard {missing}/{} is missing from the parts",
            first_shard.count
        )));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_parse_and_split_the_items() {
        let s = Shard::parse("2/3").expect("parses");
        assert_eq!((s.index, s.count), (2, 3));
        assert_eq!(s.to_string(), "2/3");
        assert_eq!(s.file_name(), "part-2-of-3.json");
        let taken: Vec<usize> = (0..10).filter(|&i| s.takes(i)).collect();
        assert_eq!(taken, [2, 5, 8]);
        for bad in ["3/3", "1", "a/2", "0/0", "-1/2", "1/2/3"] {
            let e = Shard::parse(bad).expect_err(bad).to_string();
            assert!(e.contains("expected K/N"), "{e}");
        }
        // Every item in exactly one shard.
        for item in 0..20 {
            assert_eq!(
                (0..4)
                    .filter(|&k| Shard { index: k, count: 4 }.takes(item))
                    .count(),
                1
            );
        }
    }

    #[test]
    fn parts_round_trip_and_bad_ones_are_named() {
        let dir = tempfile::tempdir().expect("dir");
        let shard = Shard { index: 1, count: 2 };
        let path = write_part(dir.path(), "test run", shard, &vec![0.1f64, 1e-300]).expect("write");
        let (back, values): (Shard, Vec<f64>) = read_part(&path, "test run").expect("read");
        assert_eq!((back, values), (shard, vec![0.1, 1e-300]));
        let e = read_part::<Vec<f64>>(&path, "other run")
            .expect_err("format")
            .to_string();
        assert!(e.contains("other run") && e.contains("part-1-of-2"), "{e}");
        std::fs::write(dir.path().join("part-0-of-2.json"), b"{\"format\"").expect("write");
        let e = read_parts::<Vec<f64>>(&[dir.path().to_path_buf()], "test run")
            .expect_err("torn")
            .to_string();
        assert!(e.contains("part-0-of-2.json"), "{e}");
    }

    #[test]
    fn incomplete_or_repeated_shards_are_refused() {
        let s = |index, count| Shard { index, count };
        assert!(check_complete([("a", s(0, 2)), ("b", s(1, 2))]).is_ok());
        let e = check_complete([("a", s(0, 3)), ("b", s(1, 3))]).expect_err("missing");
        assert!(e.to_string().contains("shard 2/3 is missing"), "{e}");
        let e = check_complete([("a", s(0, 2)), ("b", s(0, 2))]).expect_err("twice");
        assert!(
            e.to_string().contains("a and b") || e.to_string().contains("b and a"),
            "{e}"
        );
        let e = check_complete([("a", s(0, 2)), ("b", s(1, 3))]).expect_err("counts");
        assert!(e.to_string().contains("shard count"), "{e}");
        assert!(check_complete([]).is_err());
        // Out of order, and a gap in the middle.
        assert!(check_complete([("c", s(2, 3)), ("a", s(0, 3)), ("b", s(1, 3))]).is_ok());
        let e = check_complete([("c", s(2, 3)), ("a", s(0, 3))]).expect_err("gap");
        assert!(e.to_string().contains("shard 1/3 is missing"), "{e}");
        let e = check_complete([("a", s(0, 1)), ("b", s(1, 1))]).expect_err("index");
        assert!(e.to_string().contains("b is shard 1/1, not K/N"), "{e}");
    }

    /// Found by the fuzz smoke's structure-aware mutants: a part declaring 2⁶³ - 1 shards made
    /// the check allocate a slot for each (a capacity-overflow panic; a count of 2³² would
    /// have allocated 64 GiB).
    #[test]
    fn a_part_declaring_a_huge_shard_count_is_refused_without_allocating_for_it() {
        for count in [usize::MAX, i64::MAX as usize, 1 << 32] {
            let e = check_complete([("a", Shard { index: 0, count })]).expect_err("missing");
            assert_eq!(
                e.to_string(),
                format!("shard 1/{count} is missing from the parts")
            );
        }
    }
}

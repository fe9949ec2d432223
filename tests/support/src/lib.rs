//! Support code of the tests of perceive, perceive-train and perceive-eval: what every crate's
//! tests of bad input and of crash safety share.
//!
//! - **Corrupt-input corpus.** [`check_corrupt`] reads the files of tests/fixtures/corrupt/ and
//!   wants errors that name the file.
//! - **Crash safety.** [`run_killed`] SIGKILLs a command after a delay and [`check_outputs`]
//!   checks that every file left under a final name is whole (outputs are written to a
//!   `.partial-` sibling and renamed, `perceive::io::write_atomic`).

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::process::{Command, ExitStatus};
use std::time::{Duration, Instant};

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
        "mcap" => mcap::MessageStream::new(&bytes)
            .map_err(|e| e.to_string())?
            .try_for_each(|m| m.map(|_| ()))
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

//! Crash-safe output: every file is written to a temporary sibling and renamed into place, so
//! a reader never sees a half-written file under its final name.

use std::io::Write;
use std::path::Path;

/// Errors of output writing, naming the file.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum OutputError {
    /// Creating, writing or renaming failed.
    #[error("writing {path}: {source}")]
    Write {
        /// Final path.
        path: String,
        /// The OS error.
        source: std::io::Error,
    },
}

/// Restores the default action of SIGPIPE for a command-line binary. Rust ignores the signal,
/// so printing into a closed pipe (`perceive inspect … | head`) would panic; like other
/// command-line tools, the binaries are ended by the signal instead. Call it first thing in
/// `main`, before any thread starts.
pub fn restore_sigpipe() {
    #[cfg(unix)]
    // SAFETY: setting a signal's disposition to SIG_DFL is always valid; the callers do it
    // before starting threads.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}

/// Writes `bytes` to `path` atomically (temporary file in the same directory, then rename).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), OutputError> {
    let err = |source| OutputError::Write {
        path: path.display().to_string(),
        source,
    };
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    std::fs::create_dir_all(dir).map_err(err)?;
    let mut tmp = tempfile::Builder::new()
        .prefix(".partial-")
        .tempfile_in(dir)
        .map_err(err)?;
    tmp.write_all(bytes).map_err(err)?;
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        // tempfile creates 0600; outputs are ordinary files (0644).
        tmp.as_file()
            .set_permissions(std::fs::Permissions::from_mode(0o644))
            .map_err(err)?;
    }
    tmp.as_file().sync_all().map_err(err)?;
    tmp.persist(path).map_err(|e| err(e.error))?;
    Ok(())
}

//! Crash-safe output: every file is written to a temporary sibling and renamed into place, so
//! a reader never sees a half-written file under its final name. Bounded input: every reader
//! reads its file through [`read_bounded`] or [`read_text`], so a path that names something
//! endless (`/dev/zero`, a pipe) or a file far larger than its format gets an error instead of
//! all the memory there is. Also the bound that the image readers put on a PNG header, whose
//! declared pixels are allocated before they are decoded.

use std::io::{Read, Write};
use std::path::Path;

/// Errors of output writing, naming the file.
/// A value that a file or an argument gives outside its domain; the message names the value
/// and says what it must be.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct InvalidValue(pub String);

impl From<String> for InvalidValue {
    fn from(message: String) -> Self {
        Self(message)
    }
}

/// A name that is not one of the choices (`FromStr` of the command-line and file choices).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown {what} {given:?} ({choices})")]
pub struct UnknownName {
    /// What kind of name (`model`, `colour space`, …).
    pub what: &'static str,
    /// The name given.
    pub given: String,
    /// The choices, comma-separated.
    pub choices: &'static str,
}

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

/// The most bytes that a text input (a TOML setting, a URDF, a CSV of fixations, a JSON part)
/// or an image is read to: far more than any of them needs.
pub const MAX_INPUT_BYTES: u64 = 256 << 20;

/// The most bytes that a point cloud (PCD) or a checkpoint (safetensors) is read to.
pub const MAX_LARGE_INPUT_BYTES: u64 = 4 << 30;

/// Reads the whole of `path`, or fails (`InvalidData`, saying the bound) once more than `limit`
/// bytes come: before reading a regular file whose length is over it, and after `limit + 1`
/// bytes of something whose length is not known (a device, a pipe), which is read to at most
/// [`MAX_INPUT_BYTES`] whatever `limit` is. So memory stays bounded by `limit`. The caller's
/// error names the path.
pub fn read_bounded(path: &Path, limit: u64) -> std::io::Result<Vec<u8>> {
    let file = std::fs::File::open(path)?;
    let (length, limit) = match file.metadata() {
        Ok(m) if m.is_file() => (m.len(), limit),
        _ => (0, limit.min(MAX_INPUT_BYTES)),
    };
    let too_large = || {
        std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!(
                "larger than {}, the most that is read of an input of this kind",
                byte_size(limit)
            ),
        )
    };
    if length > limit {
        return Err(too_large());
    }
    let mut bytes = Vec::with_capacity(usize::try_from(length).unwrap_or(0));
    file.take(limit.saturating_add(1)).read_to_end(&mut bytes)?;
    if bytes.len() as u64 > limit {
        return Err(too_large());
    }
    Ok(bytes)
}

/// [`read_bounded`] to [`MAX_INPUT_BYTES`], as UTF-8 text (`InvalidData` where it is not, as
/// `std::fs::read_to_string` says).
pub fn read_text(path: &Path) -> std::io::Result<String> {
    String::from_utf8(read_bounded(path, MAX_INPUT_BYTES)?).map_err(|e| {
        std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!(
                "stream did not contain valid UTF-8 (at byte {})",
                e.utf8_error().valid_up_to()
            ),
        )
    })
}

fn byte_size(bytes: u64) -> String {
    match bytes {
        b if b >= 1 << 30 && b % (1 << 30) == 0 => format!("{} GiB", b >> 30),
        b if b >= 1 << 20 && b % (1 << 20) == 0 => format!("{} MiB", b >> 20),
        b => format!("{b} bytes"),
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

/// Largest expansion of deflate, the compression of PNG image data: 1032 bytes out per byte in
/// (a 258-byte match coded in two bits).
pub const DEFLATE_MAX_RATIO: u64 = 1032;

/// Bits per pixel of a PNG as its header declares them (bit depth × samples), before any
/// expansion by the decoder.
pub fn png_bits_per_pixel(info: &png::Info<'_>) -> u32 {
    info.bit_depth as u32 * info.color_type.samples() as u32
}

/// Refuses a PNG header that declares more image data than its `file_len`-byte file can hold.
///
/// `width × height` pixels of `bits_per_pixel` are at least `width · height · bits_per_pixel / 8`
/// bytes of filtered data, interlaced or not, and deflate expands at most [`DEFLATE_MAX_RATIO`]:1.
/// A header that declares more is corrupt, and is refused before its pixels are allocated. A
/// valid PNG always passes. The error says what the header declares and what the file can hold.
pub fn check_png_declared_size(
    width: u32,
    height: u32,
    bits_per_pixel: u32,
    file_len: u64,
) -> Result<(), InvalidValue> {
    let bits = u128::from(width) * u128::from(height) * u128::from(bits_per_pixel);
    let data = bits / 8;
    let most = u128::from(file_len) * u128::from(DEFLATE_MAX_RATIO);
    if data > most {
        return Err(InvalidValue::from(format!(
            "the PNG header declares {width}×{height} pixels of {bits_per_pixel} bits, at least \
             {data} bytes of image data, more than the {file_len}-byte file can hold (deflate \
             expands at most {DEFLATE_MAX_RATIO}:1, so {most} bytes)"
        )));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_bounded_read_refuses_more_than_its_bound_from_a_file_or_an_endless_device() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("input");
        std::fs::write(&path, vec![b'x'; 2048]).unwrap();
        assert_eq!(read_bounded(&path, 2048).unwrap().len(), 2048);
        let error = read_bounded(&path, 2047).unwrap_err();
        assert_eq!(error.kind(), std::io::ErrorKind::InvalidData);
        assert!(
            error.to_string().contains("larger than 2047 bytes"),
            "{error}"
        );
        // /dev/zero's length is 0 and it never ends: the read stops one byte past the bound.
        let error = read_bounded(Path::new("/dev/zero"), 1 << 20).unwrap_err();
        assert!(error.to_string().contains("larger than 1 MiB"), "{error}");
        // Not there is the OS's error, for the caller to name.
        let missing = read_bounded(&dir.path().join("missing"), 10).unwrap_err();
        assert_eq!(missing.kind(), std::io::ErrorKind::NotFound);
        // Text that is not UTF-8 says where it stops being.
        std::fs::write(&path, b"ab\xffcd").unwrap();
        let error = read_text(&path).unwrap_err();
        assert!(
            error.to_string().contains("valid UTF-8 (at byte 2)"),
            "{error}"
        );
    }

    #[test]
    fn a_png_header_may_declare_what_deflate_can_expand_its_file_to_and_no_more() {
        // 1032 bytes of 8-bit grey pixels fit in a 1-byte file, 1033 do not.
        assert!(check_png_declared_size(1032, 1, 8, 1).is_ok());
        let error = check_png_declared_size(1033, 1, 8, 1).unwrap_err().0;
        assert!(error.contains("1033×1 pixels of 8 bits"), "{error}");
        assert!(error.contains("1-byte file"), "{error}");
        // One bit per pixel packs eight pixels a byte.
        assert!(check_png_declared_size(8 * 1032, 1, 1, 1).is_ok());
        assert!(check_png_declared_size(8 * 1032 + 8, 1, 1, 1).is_err());
        // The largest header neither overflows nor passes for a small file.
        assert!(check_png_declared_size(u32::MAX, u32::MAX, 64, 1 << 20).is_err());
        assert!(check_png_declared_size(u32::MAX, u32::MAX, 64, u64::MAX).is_ok());
    }
}

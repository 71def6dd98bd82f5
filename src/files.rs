//! Reading the files rafsmc is given, bounded: a path (typed by a user, or named inside a
//! scenario file nobody vetted) may be a device (`/dev/zero` never ends), a FIFO (opening it
//! waits for a writer) or a file far larger than any text of its kind. Each reader states its
//! limit; the README's "Limits" section lists them.
use std::io::Read;
use std::path::Path;

use crate::Error;

/// The largest scenario or fuzzy-system text read from a file `[bytes]` (16 MiB; the paper's
/// scenarios are 2 kB, MATLAB's largest example `.fis` about 40 kB).
pub const MAX_TEXT_FILE_BYTES: u64 = 16 << 20;

fn io(path: &Path, source: std::io::Error) -> Error {
    Error::Io { path: path.display().to_string(), source }
}

/// The bytes of the regular file at `path`, at most `limit` of them (`None`: any size, e.g. a
/// log, whose size is the user's). Devices, FIFOs and directories are refused before they are
/// opened; a file over the limit is refused without reading past it.
pub fn read_bounded(path: &Path, limit: Option<u64>) -> Result<Vec<u8>, Error> {
    let meta = std::fs::metadata(path).map_err(|e| io(path, e))?;
    if !meta.is_file() {
        let kind =
            if meta.is_dir() { "a directory" } else { "not a regular file (a device, FIFO or socket)" };
        return Err(io(path, std::io::Error::new(std::io::ErrorKind::InvalidInput, kind)));
    }
    let limit = limit.unwrap_or(u64::MAX);
    let over = || {
        let message = format!("more than the limit of {limit} bytes for this kind of file");
        io(path, std::io::Error::new(std::io::ErrorKind::InvalidData, message))
    };
    if meta.len() > limit {
        return Err(over());
    }
    let file = std::fs::File::open(path).map_err(|e| io(path, e))?;
    let mut bytes = Vec::with_capacity(meta.len().min(1 << 30) as usize);
    // `take`: a file that grows while it is read still stops just past the limit.
    file.take(limit.saturating_add(1)).read_to_end(&mut bytes).map_err(|e| io(path, e))?;
    if bytes.len() as u64 > limit {
        return Err(over());
    }
    Ok(bytes)
}

/// [`read_bounded`] as UTF-8 text.
pub fn read_text(path: &Path, limit: Option<u64>) -> Result<String, Error> {
    String::from_utf8(read_bounded(path, limit)?).map_err(|e| {
        io(path, std::io::Error::new(std::io::ErrorKind::InvalidData, format!("not UTF-8 text: {e}")))
    })
}

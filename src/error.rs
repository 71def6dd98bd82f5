//! The root crate's one error type.
use std::fmt;

/// Errors of the std crate: the core's, parsing, and I/O.
#[derive(Debug)]
#[non_exhaustive]
pub enum Error {
    /// A core error (a field out of range, an unknown id, …).
    Core(rafsmc_core::Error),
    /// A scenario file or string did not parse (unknown field, wrong type, …).
    Parse {
        /// The format: `"toml"` or `"json"`.
        format: &'static str,
        /// The parser's message (names the field and, for TOML, the line).
        message: String,
    },
    /// A scenario file (not a string) did not parse or validate: `source` says why, this names
    /// the file.
    InFile {
        /// The file.
        path: String,
        /// What was wrong with it ([`Error::Parse`] or [`Error::Core`]).
        source: Box<Error>,
    },
    /// An MCAP log could not be written or read.
    Log {
        /// The file.
        path: String,
        /// What went wrong.
        message: String,
    },
    /// The live view could not start (a malformed address, a port in use, no `live` feature).
    Live {
        /// The address asked for.
        addr: String,
        /// What went wrong.
        message: String,
    },
    /// A stop was requested (SIGINT, SIGTERM) before the work was done.
    Interrupted {
        /// The signal's name.
        signal: &'static str,
    },
    /// A figure could not be drawn.
    Figure {
        /// The file.
        path: String,
        /// What went wrong.
        message: String,
    },
    /// A fuzzy system file (`.fll`, `.fis`) that does not read, or a system a format cannot hold.
    Fuzzy {
        /// The file (or `<text>` for a string).
        path: String,
        /// Line, from 1 (0: the whole file).
        line: u32,
        /// Column, from 1 (0: the whole line).
        column: u32,
        /// What is wrong and what was expected.
        message: String,
    },
    /// A URDF file (or text) that does not read or describes an arm rafsmc cannot model: where
    /// (1-based line and column, 0 when the whole file is meant) and what, naming the link or joint.
    Urdf {
        /// The file (or `<text>` for a string).
        path: String,
        /// Line, from 1 (0: the whole file).
        line: u32,
        /// Column, from 1 (0: the whole line).
        column: u32,
        /// What is wrong, naming the link or joint.
        message: String,
    },
    /// Reading or writing a file failed.
    Io {
        /// The path.
        path: String,
        /// The OS error.
        source: std::io::Error,
    },
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::Core(e) => e.fmt(f),
            Error::Parse { format, message } => write!(f, "invalid {format} scenario: {message}"),
            Error::InFile { path, source } => write!(f, "{path}: {source}"),
            Error::Log { path, message } => write!(f, "{path}: MCAP log: {message}"),
            Error::Figure { path, message } => write!(f, "{path}: figure: {message}"),
            Error::Live { addr, message } => write!(f, "live view on {addr}: {message}"),
            Error::Interrupted { signal } => write!(f, "interrupted by {signal}"),
            Error::Io { path, source } => write!(f, "{path}: {source}"),
            Error::Fuzzy { path, line: 0, message, .. } => write!(f, "{path}: {message}"),
            Error::Fuzzy { path, line, column, message } => write!(f, "{path}:{line}:{column}: {message}"),
            Error::Urdf { path, line: 0, message, .. } => write!(f, "{path}: {message}"),
            Error::Urdf { path, line, column, message } => write!(f, "{path}:{line}:{column}: {message}"),
        }
    }
}

impl std::error::Error for Error {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Error::Core(e) => Some(e),
            Error::Io { source, .. } => Some(source),
            Error::InFile { source, .. } => Some(source.as_ref()),
            Error::Parse { .. }
            | Error::Log { .. }
            | Error::Figure { .. }
            | Error::Live { .. }
            | Error::Interrupted { .. }
            | Error::Fuzzy { .. }
            | Error::Urdf { .. } => None,
        }
    }
}

impl From<rafsmc_core::Error> for Error {
    fn from(e: rafsmc_core::Error) -> Self {
        Error::Core(e)
    }
}

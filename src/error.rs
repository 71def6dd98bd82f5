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
    /// An MCAP log could not be written or read.
    Log {
        /// The file.
        path: String,
        /// What went wrong.
        message: String,
    },
    /// A figure could not be drawn.
    Figure {
        /// The file.
        path: String,
        /// What went wrong.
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
            Error::Log { path, message } => write!(f, "{path}: MCAP log: {message}"),
            Error::Figure { path, message } => write!(f, "{path}: figure: {message}"),
            Error::Io { path, source } => write!(f, "{path}: {source}"),
        }
    }
}

impl std::error::Error for Error {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Error::Core(e) => Some(e),
            Error::Io { source, .. } => Some(source),
            Error::Parse { .. } | Error::Log { .. } | Error::Figure { .. } => None,
        }
    }
}

impl From<rafsmc_core::Error> for Error {
    fn from(e: rafsmc_core::Error) -> Self {
        Error::Core(e)
    }
}

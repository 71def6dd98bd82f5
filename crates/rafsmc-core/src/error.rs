//! The core's one error type: every failure names the offending field and value.
use core::fmt;

/// A short owned name (an unknown id, a field path) that needs no allocator.
pub type Name = heapless::String<48>;

/// The owned message of [`Error::Syntax`].
#[cfg(any(feature = "std", feature = "serde"))]
#[allow(unused_qualifications)] // `String` is not in the no_std prelude
pub type Message = alloc::string::String;

/// Everything that can go wrong in the core. Messages name the field path and the value.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum Error {
    /// A numeric parameter is out of its domain (non-finite, non-positive, inverted range, …).
    InvalidParameter {
        /// Field path, e.g. `arm.link_mass` or `sim.dt`.
        field: &'static str,
        /// Element index for array-valued fields (`arm.link_mass[2]`).
        index: Option<usize>,
        /// The rejected value.
        value: f64,
        /// What the value must satisfy, e.g. `"must be > 0"`.
        reason: &'static str,
    },
    /// A name (experiment, controller id, rule, …) that is not one of the known ones.
    UnknownName {
        /// Field path, e.g. `controller.kind`.
        field: &'static str,
        /// The name given (truncated to 48 bytes).
        name: Name,
        /// The accepted names, `|`-separated.
        expected: &'static str,
    },
    /// Two sizes that must agree do not (e.g. a rule table and its input variables).
    SizeMismatch {
        /// Field path.
        field: &'static str,
        /// The size required.
        expected: usize,
        /// The size given.
        found: usize,
    },
    /// The inertia matrix is not symmetric positive definite at the given configuration.
    NotPositiveDefinite,
    /// A text (a `.fll` or `.fis` fuzzy system) that does not parse or describes an invalid system:
    /// where (1-based line and column, in characters) and what was expected. (With `alloc`: the
    /// `std` or `serde` feature, which bring the readers.)
    #[cfg(any(feature = "std", feature = "serde"))]
    Syntax {
        /// Line, from 1.
        line: u32,
        /// Column, from 1 (0 when the whole line or file is meant).
        column: u32,
        /// What is wrong and what was expected.
        message: Message,
    },
    /// A file format cannot express a feature of the system being written.
    Unsupported {
        /// The format, e.g. `".fis"`.
        format: &'static str,
        /// What it cannot express.
        what: &'static str,
    },
    /// `step()` was called after the run had ended.
    Finished {
        /// Time at which the run ended `[s]`.
        t: f64,
    },
}

impl Error {
    /// Shorthand for [`Error::InvalidParameter`] on a scalar field.
    pub fn invalid(field: &'static str, value: f64, reason: &'static str) -> Self {
        Error::InvalidParameter { field, index: None, value, reason }
    }

    /// Shorthand for [`Error::InvalidParameter`] on element `index` of an array field.
    pub fn invalid_at(field: &'static str, index: usize, value: f64, reason: &'static str) -> Self {
        Error::InvalidParameter { field, index: Some(index), value, reason }
    }

    /// Shorthand for [`Error::UnknownName`].
    pub fn unknown(field: &'static str, name: &str, expected: &'static str) -> Self {
        let mut n = Name::new();
        for c in name.chars() {
            if n.push(c).is_err() {
                break;
            }
        }
        Error::UnknownName { field, name: n, expected }
    }

    /// Shorthand for [`Error::Syntax`].
    #[cfg(any(feature = "std", feature = "serde"))]
    pub fn syntax(line: u32, column: u32, message: &str) -> Self {
        Error::Syntax { line, column, message: message.into() }
    }

    /// The field path this error is about, if any (`"sim.dt"`, `"arm.link_mass"`).
    pub fn field(&self) -> Option<&'static str> {
        match self {
            Error::InvalidParameter { field, .. }
            | Error::UnknownName { field, .. }
            | Error::SizeMismatch { field, .. } => Some(field),
            _ => None,
        }
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::InvalidParameter { field, index: Some(i), value, reason } => {
                write!(f, "invalid {field}[{i}] = {value}: {reason}")
            }
            Error::InvalidParameter { field, index: None, value, reason } => {
                write!(f, "invalid {field} = {value}: {reason}")
            }
            Error::UnknownName { field, name, expected } => {
                write!(f, "unknown {field} \"{name}\": expected one of {expected}")
            }
            Error::SizeMismatch { field, expected, found } => {
                write!(f, "size mismatch in {field}: expected {expected}, found {found}")
            }
            #[cfg(any(feature = "std", feature = "serde"))]
            Error::Syntax { line, column, message } => write!(f, "line {line}, column {column}: {message}"),
            Error::Unsupported { format, what } => write!(f, "a {format} file cannot express {what}"),
            Error::NotPositiveDefinite => f.write_str("inertia matrix is not symmetric positive definite"),
            Error::Finished { t } => write!(f, "the run has ended at t = {t} s; call reset()"),
        }
    }
}

impl core::error::Error for Error {}

/// Checks helpers shared by every `validate()`.
pub(crate) mod check {
    use super::Error;

    pub(crate) fn finite(field: &'static str, v: f64) -> Result<(), Error> {
        if v.is_finite() {
            Ok(())
        } else {
            Err(Error::invalid(field, v, "must be finite"))
        }
    }

    pub(crate) fn positive(field: &'static str, v: f64) -> Result<(), Error> {
        if v.is_finite() && v > 0.0 {
            Ok(())
        } else {
            Err(Error::invalid(field, v, "must be finite and > 0"))
        }
    }

    pub(crate) fn non_negative(field: &'static str, v: f64) -> Result<(), Error> {
        if v.is_finite() && v >= 0.0 {
            Ok(())
        } else {
            Err(Error::invalid(field, v, "must be finite and >= 0"))
        }
    }

    pub(crate) fn all_finite(field: &'static str, v: &[f64]) -> Result<(), Error> {
        for (i, &x) in v.iter().enumerate() {
            if !x.is_finite() {
                return Err(Error::invalid_at(field, i, x, "must be finite"));
            }
        }
        Ok(())
    }

    pub(crate) fn all_positive(field: &'static str, v: &[f64]) -> Result<(), Error> {
        for (i, &x) in v.iter().enumerate() {
            if !(x.is_finite() && x > 0.0) {
                return Err(Error::invalid_at(field, i, x, "must be finite and > 0"));
            }
        }
        Ok(())
    }

    pub(crate) fn all_non_negative(field: &'static str, v: &[f64]) -> Result<(), Error> {
        for (i, &x) in v.iter().enumerate() {
            if !(x.is_finite() && x >= 0.0) {
                return Err(Error::invalid_at(field, i, x, "must be finite and >= 0"));
            }
        }
        Ok(())
    }
}

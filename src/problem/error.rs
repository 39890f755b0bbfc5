//! What is wrong with a problem file, and where: [`ProblemError`].

use thiserror::Error;

use crate::diag::{render, render_warning, Location};

/// What is wrong with a problem file.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum ProblemErrorKind {
    /// The file could not be read.
    #[error("cannot read the problem file: {0}")]
    Io(String),
    /// The text is not TOML, or not of the problem file's shape (missing or unknown keys,
    /// wrong value types), as the TOML reader reports it.
    #[error("{0}")]
    Toml(String),
    /// A number that is not an exact number.
    #[error("{0}")]
    Number(String),
    /// A matrix or vector of the wrong size.
    #[error("wrong shape: {0}")]
    Shape(String),
    /// A name used twice, or a name that cannot be used.
    #[error("{0}")]
    Name(String),
    /// Bounds that are empty, missing, or for an unknown variable.
    #[error("{0}")]
    Bounds(String),
    /// The horizon is out of range or shorter than a spec's horizon.
    #[error("{0}")]
    Horizon(String),
    /// A formula that does not parse.
    #[error("in formula: {0}")]
    Parse(String),
    /// A formula that does not resolve (unknown variable or region, cycle, empty range).
    #[error("{0}")]
    Resolve(String),
    /// The fallback sequence is malformed or leaves `U_F`.
    #[error("{0}")]
    Fallback(String),
    /// Any other inconsistency (initial state outside the bounds, bad cost).
    #[error("{0}")]
    Invalid(String),
}

/// An error in a problem file: what, where, and (optionally) what was expected.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ProblemError {
    /// What went wrong.
    pub kind: ProblemErrorKind,
    /// Where.
    pub at: Location,
    /// What would have been accepted.
    pub help: Option<String>,
}

impl std::fmt::Display for ProblemError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{}",
            render(&self.kind.to_string(), &self.at, self.help.as_deref())
        )
    }
}

impl std::error::Error for ProblemError {}

/// A doubt about a problem file that does not stop it (a formula whose grouping only
/// the precedence rules decide): what, where, and what to write instead. Reported on
/// stderr; it changes neither the exit code nor stdout.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ProblemWarning {
    /// What may not be meant.
    pub message: String,
    /// Where.
    pub at: Location,
    /// What the text is read as, and what to write.
    pub help: Option<String>,
}

impl std::fmt::Display for ProblemWarning {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{}",
            render_warning(&self.message, &self.at, self.help.as_deref())
        )
    }
}

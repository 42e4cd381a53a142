//! Why a report could not be built.

use thiserror::Error;

use crate::data::Problem;
use crate::fit::{ArtifactError, FitError};

/// A report could not be built.
#[derive(Debug, Clone, Error)]
#[non_exhaustive]
pub enum ReportError {
    /// Data files do not load: every problem, with its file, row and column.
    #[error("{}", problems_text(*what, problems))]
    Data {
        /// Which data, for the shipped report ("SPH data"); None for the
        /// user's files.
        what: Option<&'static str>,
        /// The problems.
        problems: Vec<Problem>,
    },
    /// A report config file is not readable or holds what it should not;
    /// the message names the file and the key.
    #[error("{message}")]
    Config {
        /// The file, the key and what was expected.
        message: String,
    },
    /// The data cannot be fitted as the report needs (no shots, several
    /// targets and none named).
    #[error(transparent)]
    Fit(#[from] FitError),
    /// A saved fit for the report could not be made.
    #[error(transparent)]
    Artifact(#[from] ArtifactError),
    /// A step of a section failed.
    #[error("{0}")]
    Step(String),
}

impl From<String> for ReportError {
    fn from(message: String) -> Self {
        ReportError::Step(message)
    }
}

fn problems_text(what: Option<&str>, problems: &[Problem]) -> String {
    let all: Vec<String> = problems.iter().map(|p| p.to_string()).collect();
    match what {
        Some(w) => format!("{w}: {}", all.join("; ")),
        None => all.join("\n"),
    }
}

impl From<crate::mc::McError> for ReportError {
    fn from(e: crate::mc::McError) -> Self {
        ReportError::Step(e.to_string())
    }
}

impl From<crate::PhysicsError> for ReportError {
    fn from(e: crate::PhysicsError) -> Self {
        ReportError::Step(e.to_string())
    }
}

impl From<crate::ParamError> for ReportError {
    fn from(e: crate::ParamError) -> Self {
        ReportError::Step(e.to_string())
    }
}

impl From<&str> for ReportError {
    fn from(message: &str) -> Self {
        ReportError::Step(message.to_string())
    }
}

//! The report's one error type.

use lwa4_sim::SimError;

/// What can go wrong writing the reproduction report.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ReportError {
    /// A run failed, or its output could not be written.
    #[error(transparent)]
    Sim(#[from] SimError),
    /// A row of the claims table (`claims.toml`) is malformed or names what does not exist.
    #[error("claims table, {row}: {reason}")]
    Claim {
        /// Which row (`section / claim`), or the table as a whole.
        row: String,
        /// What is wrong.
        reason: String,
    },
    /// A run the report reads was not part of the reproduction.
    #[error("reproduction: run '{name}' is missing")]
    MissingRun {
        /// Its name.
        name: String,
    },
    /// A report file or figure directory could not be written.
    #[error("cannot access {path}: {reason}")]
    Io {
        /// The path.
        path: String,
        /// The system's message.
        reason: String,
    },
}

/// `Result` with [`ReportError`].
pub type Result<T, E = ReportError> = std::result::Result<T, E>;

/// Through [`SimError`], which already names a kinematics error.
impl From<lwa4_kin::KinError> for ReportError {
    fn from(e: lwa4_kin::KinError) -> Self {
        ReportError::Sim(e.into())
    }
}

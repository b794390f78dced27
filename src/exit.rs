//! How a front end ends: the failure kinds of the command line and the explorer, each with the
//! exit status it maps to (0 success, 2 invalid input, 1 any other failure, 130 interrupted).

use ccmt_engine::scenario::ScenarioError;

/// A failure with the exit status it maps to.
#[derive(Debug, thiserror::Error)]
pub enum ExitError {
    /// Invalid input: exit status 2.
    #[error("{0}")]
    Input(String),
    /// Anything else: exit status 1.
    #[error("{0}")]
    Failure(String),
    /// Ctrl-C or SIGTERM: exit status 130, nothing written.
    #[error("interrupted; nothing was written")]
    Interrupted,
}

impl ExitError {
    pub fn exit_code(&self) -> i32 {
        match self {
            ExitError::Input(_) => 2,
            ExitError::Failure(_) => 1,
            ExitError::Interrupted => 130,
        }
    }
}

impl From<ScenarioError> for ExitError {
    fn from(e: ScenarioError) -> Self {
        ExitError::Input(e.to_string())
    }
}

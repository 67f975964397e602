//! The error type of this crate.

/// What can go wrong filtering a belief.
#[derive(Debug, thiserror::Error)]
pub enum FilterError {
    /// The observation has probability zero under the predicted belief, so
    /// eq. 35 has no answer.
    #[error("observation {observation} has probability zero after action {action}")]
    ImpossibleObservation {
        /// The action taken.
        action: usize,
        /// The observation received.
        observation: usize,
    },
    /// A parameter outside its valid range.
    #[error("invalid parameter {name}: {reason}")]
    InvalidParameter {
        /// The parameter's name.
        name: &'static str,
        /// The rule it breaks.
        reason: String,
    },
    /// An index or vector length that does not fit the model.
    #[error("size mismatch: {0}")]
    Size(String),
}

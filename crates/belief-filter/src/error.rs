//! The error type of this crate.

/// What can go wrong filtering a belief or solving the underlying MDP.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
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
    /// A belief whose length is not the model's number of hidden states.
    #[error("the belief has {found} entries, the model has {expected} hidden states")]
    BeliefLength {
        /// The model's number of hidden states.
        expected: usize,
        /// The belief's length.
        found: usize,
    },
    /// An action or observation index the model does not have.
    #[error("{what} {index} is out of range: the model has {count}")]
    OutOfRange {
        /// `"action"` or `"observation"`.
        what: &'static str,
        /// The index given.
        index: usize,
        /// How many the model has.
        count: usize,
    },
    /// A parameter outside its valid range.
    #[error("invalid parameter {name}: {reason}")]
    InvalidParameter {
        /// The parameter's name.
        name: &'static str,
        /// The rule it breaks.
        reason: String,
    },
    /// An MDP iteration ([`crate::mdp`]) did not reach its tolerance within
    /// its budget, or its values became infinite (an undiscounted problem
    /// that never ends).
    #[error(
        "{what} did not converge: residual {residual:e} after {iterations} iterations \
         (an undiscounted problem whose episodes need not end diverges; \
         give it resets or a discount below 1)"
    )]
    NotConverged {
        /// Which computation.
        what: &'static str,
        /// Iterations run.
        iterations: usize,
        /// The last change (sup norm).
        residual: f64,
    },
}

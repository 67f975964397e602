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
    /// its budget, or its values became infinite (with γ = 1, a problem
    /// whose episodes need not end).
    #[error(
        "{what} did not converge: {} after {iterations} iterations (last change {residual:e}); {}",
        if residual.is_finite() { "stopped at the iteration cap" } else { "the values became infinite" },
        not_converged_hint(*gamma)
    )]
    NotConverged {
        /// Which computation.
        what: &'static str,
        /// The discount it ran with.
        gamma: f64,
        /// Iterations run.
        iterations: usize,
        /// The last change (sup norm).
        residual: f64,
    },
}

/// What to try when an MDP iteration did not converge.
fn not_converged_hint(gamma: f64) -> &'static str {
    if gamma >= 1.0 {
        "with discount 1 every policy must reach a reset, so check that the goal is reachable"
    } else {
        "with a discount below 1 the iteration converges at rate γ: \
         raise the iteration cap or loosen the tolerance"
    }
}

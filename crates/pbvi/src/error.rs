//! The error type of this crate.

use belief_filter::FilterError;

/// What can go wrong computing bounds or running Perseus.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PbviError {
    /// A parameter is out of its allowed range (found by `check`).
    #[error("invalid parameter `{name}`: {reason}")]
    InvalidParameter {
        /// The parameter's name.
        name: &'static str,
        /// Why the value is rejected and what is allowed.
        reason: String,
    },

    /// With γ = 1 no blind policy (one action forever) ends its episodes with
    /// a finite value, so Perseus has no finite initial lower bound.
    #[error(
        "no finite initial lower bound: with discount 1 no single action, repeated, \
         reaches a reset from every state with a finite value"
    )]
    NoInitialLowerBound,

    /// The alpha vectors planned for the belief set would pass the memory
    /// budget (`PerseusParams::max_memory`); nothing was allocated for them.
    #[error(
        "the alpha vectors would need about {planned} bytes ({}), over the budget of {budget} bytes",
        if *sparse { "sparse" } else { "dense" }
    )]
    MemoryBudget {
        /// Bytes planned ([`crate::perseus::planned_bytes`]).
        planned: usize,
        /// The budget.
        budget: usize,
        /// Whether the plan was for sparse vectors.
        sparse: bool,
    },

    /// The absorbing form ([`crate::absorbing_form`]) is not a valid model
    /// (a matrix or the model itself failed pomdp-model's checks).
    #[error("the absorbing form is not a valid model: {0}")]
    Model(#[from] pomdp_model::ModelError),

    /// The filter failed while collecting beliefs, or an MDP iteration
    /// (belief-filter's, which the bounds run) had invalid limits or did
    /// not converge.
    #[error(transparent)]
    Filter(#[from] FilterError),
}

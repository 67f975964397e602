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

    /// A belief or vector that does not fit the model.
    #[error("size mismatch: {0}")]
    Size(String),

    /// The filter failed while collecting beliefs, or an MDP iteration
    /// (belief-filter's, which the bounds run) had invalid limits or did
    /// not converge.
    #[error(transparent)]
    Filter(#[from] FilterError),
}

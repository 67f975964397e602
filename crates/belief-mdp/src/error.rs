//! The error type of this crate.

use belief_filter::FilterError;

/// What can go wrong building, solving, running or evaluating a belief MDP.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum BeliefMdpError {
    /// The Bayes filter refused a belief, action or observation, or the
    /// fully observed MDP ([`crate::mdp::solve_mdp`], belief-filter's
    /// solver) had invalid limits or did not converge.
    #[error("belief filter: {0}")]
    Filter(#[from] FilterError),
    /// The compressor could not project or reconstruct a belief (its own
    /// error, [`epca::Compressor::Error`], boxed).
    #[error("compressor: {0}")]
    Compression(Box<dyn std::error::Error + Send + Sync>),
    /// The compressor returned coordinates that are not finite numbers.
    #[error("the compressor projected a belief to non-finite coordinates {0:?}")]
    NonFiniteCoordinates(Vec<f64>),
    /// Building the tabular MDP, solving it or querying the averager failed.
    #[error("fitted value iteration: {0}")]
    Fvi(#[from] fvi::FviError),
    /// Pieces that do not fit together (a compressor for another state
    /// count, values for another number of support points, ...).
    #[error("size mismatch: {what}: expected {expected}, found {found}")]
    SizeMismatch {
        /// What was measured against what.
        what: &'static str,
        /// The size the other piece dictates.
        expected: usize,
        /// The size found.
        found: usize,
    },
    /// An action index the model does not have (asked for, or chosen by a controller).
    #[error("action {action} is out of range: the model has {n_actions} actions")]
    ActionOutOfRange {
        /// The action.
        action: usize,
        /// The model's number of actions.
        n_actions: usize,
    },
    /// A set of support points that is empty.
    #[error("no support points: at least one compressed belief is needed")]
    NoPoints,
    /// A parameter outside its valid range (found by a `check()`).
    #[error("invalid parameter `{name}`: {reason}")]
    InvalidParameter {
        /// The parameter's field name.
        name: &'static str,
        /// Why the value is rejected and what is allowed.
        reason: String,
    },
    /// During evaluation the simulator produced an observation that the
    /// exact filter gives probability zero (a model whose simulation and
    /// filter disagree, or a belief that lost the true state to rounding).
    #[error(
        "trial {trial}, step {step}: observation {observation} after action {action} \
         has probability zero under the filtered belief"
    )]
    ImpossibleObservation {
        /// The trial index.
        trial: usize,
        /// The step within the trial.
        step: usize,
        /// The action taken.
        action: usize,
        /// The observation simulated.
        observation: usize,
    },
    /// A visible part that no group of a [`crate::VisibleSupport`] holds
    /// (a transition or a controller reached a pose the plan has no points for).
    #[error("no support points carry the visible part {visible}")]
    UnknownVisible {
        /// The visible part, as `Debug` prints it.
        visible: String,
    },
    /// In a build or evaluation split across processes
    /// ([`crate::distributed`]), another rank failed first (it holds the
    /// lowest failing support point or trial); every other rank reports its
    /// error's text.
    #[error("rank {rank} failed: {message}")]
    OnAnotherRank {
        /// The rank whose error this is.
        rank: usize,
        /// Its error, as displayed there.
        message: String,
    },
    /// A message between ranks larger than an MPI count (`int`) holds.
    #[error("a message of {numbers} numbers between ranks exceeds the {limit} an MPI count holds")]
    MessageTooLarge {
        /// The numbers one rank would send.
        numbers: u64,
        /// The largest count MPI takes.
        limit: u64,
    },
}

impl BeliefMdpError {
    /// Wraps a compressor's own error.
    pub fn compression(error: impl std::error::Error + Send + Sync + 'static) -> Self {
        Self::Compression(Box::new(error))
    }

    /// [`BeliefMdpError::SizeMismatch`] unless there is one value per
    /// support point (`n_points`).
    pub(crate) fn check_values(values: &[f64], n_points: usize) -> Result<(), Self> {
        if values.len() == n_points {
            Ok(())
        } else {
            Err(Self::SizeMismatch {
                what: "values vs support points",
                expected: n_points,
                found: values.len(),
            })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::BeliefMdpError;

    #[test]
    fn one_value_per_support_point_or_a_size_mismatch() {
        assert!(BeliefMdpError::check_values(&[1.0, 2.0], 2).is_ok());
        match BeliefMdpError::check_values(&[1.0], 3) {
            Err(BeliefMdpError::SizeMismatch {
                what,
                expected: 3,
                found: 1,
            }) => assert_eq!(what, "values vs support points"),
            other => panic!("expected a size mismatch, got {other:?}"),
        }
    }
}

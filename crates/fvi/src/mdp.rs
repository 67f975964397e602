//! Continuous-state MDPs with finitely many actions, as fitted value
//! iteration sees them.

use crate::FviError;
use crate::averager::check_point;
use crate::tabular::{check_probability, check_reward, check_terminal, check_total};

/// What one action does from one point: its expected reward and the
/// distribution of what follows.
///
/// `successors` probabilities plus `terminal_probability` sum to one. A
/// terminal outcome ends the episode with value zero (the paper's γ = 1
/// episodes end this way).
#[derive(Debug, Clone, PartialEq)]
pub struct ActionModel {
    /// Expected immediate reward R(x, a).
    pub reward: f64,
    /// `(probability, x')` pairs.
    pub successors: Vec<(f64, Vec<f64>)>,
    /// Probability that the episode ends.
    pub terminal_probability: f64,
}

/// A continuous-state MDP with `n_actions()` actions over points of `dim()`
/// coordinates.
pub trait ContinuousMdp: Sync {
    /// The error a model evaluation can return.
    type Error: std::error::Error + Send + Sync + 'static;

    /// Number of coordinates of a point.
    fn dim(&self) -> usize;

    /// Number of actions.
    fn n_actions(&self) -> usize;

    /// Reward and successor distribution of `action` taken at `x`.
    ///
    /// # Errors
    /// The model's own error, which the builder and the lookahead wrap with the point and
    /// action.
    fn action_model(&self, x: &[f64], action: usize) -> Result<ActionModel, Self::Error>;
}

/// Checks that `mdp` and `averager` work on points of the same length.
pub(crate) fn check_dimensions<M, A>(mdp: &M, averager: &A) -> Result<(), FviError>
where
    M: ContinuousMdp + ?Sized,
    A: crate::Averager + ?Sized,
{
    if mdp.dim() == averager.dim() {
        Ok(())
    } else {
        Err(FviError::MdpDimension {
            mdp: mdp.dim(),
            averager: averager.dim(),
        })
    }
}

impl ActionModel {
    /// Checks that this is a reward plus a distribution over successors of
    /// `dim` coordinates and the terminal outcome, summing to 1 within
    /// `tolerance`; `location` names the point and action in the error.
    pub(crate) fn check(
        &self,
        dim: usize,
        tolerance: f64,
        location: &impl Fn() -> String,
    ) -> Result<(), FviError> {
        check_reward(self.reward, location)?;
        check_terminal(self.terminal_probability, location)?;
        let mut total = self.terminal_probability;
        for (k, (p, next)) in self.successors.iter().enumerate() {
            check_probability(*p, location)?;
            check_point(next, dim, || format!("successor {k} at {}", location()))?;
            total += p;
        }
        check_total(total, tolerance, location)
    }
}

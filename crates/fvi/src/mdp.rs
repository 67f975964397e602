//! Continuous-state MDPs with finitely many actions, as fitted value
//! iteration sees them.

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
    fn action_model(&self, x: &[f64], action: usize) -> Result<ActionModel, Self::Error>;
}

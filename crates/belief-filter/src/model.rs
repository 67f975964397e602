//! The model interface the filter works through.

use rand::RngCore;

/// What the Bayes filter needs from a model.
///
/// The state is split into a fully observed part (`Visible`: the robot pose
/// in the people-finding problem; `()` for a plain POMDP) and a hidden part
/// over which the belief is kept (`n_hidden()` values). The visible part moves
/// deterministically with the action. Implementations need no tables: a
/// structured model can compute each quantity from its stencil.
pub trait FilterModel: Sync {
    /// The fully observed part of the state.
    type Visible: Clone + PartialEq + std::fmt::Debug + Send + Sync;

    /// Number of hidden states (the length of a belief).
    fn n_hidden(&self) -> usize;
    /// Number of actions.
    fn n_actions(&self) -> usize;
    /// Number of observations.
    fn n_observations(&self) -> usize;

    /// The visible part after taking `action` from `visible`.
    fn next_visible(&self, visible: &Self::Visible, action: usize) -> Self::Visible;

    /// Eq. 34: `out[s'] = Σ_s T(s'|s,a) belief[s]`.
    fn predict(&self, visible: &Self::Visible, belief: &[f64], action: usize, out: &mut [f64]);

    /// Eq. 36: `out[z] = p(z|b_a) = Σ_s' O(z|s',a) predicted[s']` for every z,
    /// where `next_visible` is the visible part reached.
    fn observation_likelihoods(
        &self,
        next_visible: &Self::Visible,
        predicted: &[f64],
        action: usize,
        out: &mut [f64],
    );

    /// The numerator of eq. 35: `out[s'] = O(z|s',a) predicted[s']`.
    fn condition(
        &self,
        next_visible: &Self::Visible,
        predicted: &[f64],
        action: usize,
        observation: usize,
        out: &mut [f64],
    );
}

/// One simulated step of a [`GenerativeModel`].
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome<V> {
    /// The visible part reached.
    pub visible: V,
    /// The hidden state reached.
    pub hidden: usize,
    /// The observation received.
    pub observation: usize,
    /// The reward R(s,a) of the step.
    pub reward: f64,
    /// Whether the step restarted the problem (an episode ends here).
    pub reset: bool,
}

/// A filter model that can also be simulated and scored: what belief
/// collection, planning and evaluation need beyond the filter.
pub trait GenerativeModel: FilterModel {
    /// The discount γ.
    fn discount(&self) -> f64;

    /// The visible part and belief an episode starts from.
    fn initial(&self) -> (Self::Visible, Vec<f64>);

    /// Draws a true hidden state from the initial belief.
    fn sample_initial(&self, rng: &mut dyn RngCore) -> (Self::Visible, usize);

    /// Simulates `action` from the true state `(visible, hidden)`.
    fn step(
        &self,
        visible: &Self::Visible,
        hidden: usize,
        action: usize,
        rng: &mut dyn RngCore,
    ) -> Outcome<Self::Visible>;

    /// Eq. 32: `Σ_s R(s,a) belief[s]`.
    fn expected_reward(&self, visible: &Self::Visible, belief: &[f64], action: usize) -> f64;

    /// Probability that `action` restarts the problem under `belief`.
    fn reset_probability(&self, visible: &Self::Visible, belief: &[f64], action: usize) -> f64;
}

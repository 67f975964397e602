//! How resets are treated, the same way `belief_mdp::evaluate` scores a
//! controller, so that bounds and achieved rewards compare.
//!
//! - γ < 1: a reset (T(·|s,a) = b₀, [`Pomdp::resets`]) is an ordinary
//!   transition; the problem goes on from b₀ and the value is the infinite
//!   discounted sum (Tiger's 19.37 is of this kind).
//! - γ = 1 (the paper's episodic problems, the toy and Wean): a reset ends
//!   the episode. It is treated as a move into an absorbing zero-reward
//!   state, so the future after a reset counts 0 and the value is the
//!   expected undiscounted total reward of an episode. This is finite only
//!   when episodes end; the solvers report divergence as an error rather
//!   than loop.

use belief_filter::mdp::Resets;
use pomdp_model::Pomdp;

/// Whether taking `action` in `state` ends the episode: the model resets
/// there and γ = 1.
///
/// This is [`Resets::for_discount`] of the model's discount, the rule the
/// bounds pass to belief-filter's MDP solver.
pub fn ends_episode(pomdp: &Pomdp, state: usize, action: usize) -> bool {
    Resets::for_discount(pomdp.discount()).ends_episode(pomdp, state, action)
}

/// One Bellman step of a vector `h` over the states through `action`:
/// `R(s,a) + γ Σ_s' T(s'|s,a) h(s')` for every s, with no future where the
/// episode ends ([`ends_episode`]).
pub(crate) fn bellman_step(pomdp: &Pomdp, action: usize, h: &[f64]) -> Vec<f64> {
    let gamma = pomdp.discount();
    let t = pomdp.transition(action);
    (0..pomdp.n_states())
        .map(|s| {
            let future = if ends_episode(pomdp, s, action) {
                0.0
            } else {
                let (next, probs) = t.row(s);
                next.iter()
                    .zip(probs)
                    .map(|(&s2, &q)| q * h[s2 as usize])
                    .sum()
            };
            pomdp.reward(s, action) + gamma * future
        })
        .collect()
}

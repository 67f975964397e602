//! The default controller for collecting sample beliefs.

use belief_filter::{BeliefSet, CollectInfo, CollectParams, Controller, collect_episodes};
use pomdp_model::Pomdp;
use rand::{Rng, RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::BeliefMdpError;
use crate::mdp::{ValueIteration, solve_mdp_with_discount};

/// Discount used for the fully observable heuristic when the model has γ = 1
/// (an undiscounted MDP value need not exist).
const HEURISTIC_DISCOUNT: f64 = 0.99;

/// Belief collection's default controller: with probability `epsilon` a
/// uniformly random action, otherwise the fully observable MDP's greedy
/// action at the belief's most likely state (the maximum-likelihood
/// heuristic of section 7; ties go to the lowest state and action).
///
/// The MDP's Q(s,a) is found by value iteration on the underlying MDP with
/// the model's discount (0.99 when γ = 1), transitions that reset the problem
/// counting as terminal. The random actions spread the sample beyond the
/// heuristic's own path, the greedy ones reach the beliefs a goal-directed
/// policy sees.
#[derive(Debug, Clone)]
pub struct MdpGreedyExplorer {
    greedy: Vec<usize>,
    n_actions: usize,
    epsilon: f64,
}

impl MdpGreedyExplorer {
    /// Solves the underlying MDP of `model` and explores with `epsilon` ∈ [0, 1].
    ///
    /// # Errors
    /// [`BeliefMdpError::InvalidParameter`] for `epsilon` outside [0, 1];
    /// [`BeliefMdpError::Filter`] when value iteration on the underlying MDP does not
    /// converge.
    pub fn new(model: &Pomdp, epsilon: f64) -> Result<Self, BeliefMdpError> {
        if !(0.0..=1.0).contains(&epsilon) {
            return Err(BeliefMdpError::InvalidParameter {
                name: "epsilon",
                reason: format!("the exploration probability must lie in [0, 1], got {epsilon}"),
            });
        }
        let limits = ValueIteration {
            max_iterations: 10_000,
            tolerance: 1e-9,
        };
        let mdp = solve_mdp_with_discount(model, model.discount().min(HEURISTIC_DISCOUNT), limits)?;
        let na = model.n_actions();
        let greedy = (0..model.n_states()).map(|s| mdp.action(s)).collect();
        Ok(Self {
            greedy,
            n_actions: na,
            epsilon,
        })
    }

    /// The MDP-greedy action of each state.
    pub fn greedy_actions(&self) -> &[usize] {
        &self.greedy
    }
}

/// The default episode length of belief collection: the first H with
/// γ^H ≤ 0.01 when γ < 1 (90 for γ = 0.95: rewards later than that weigh
/// less than 1%), 200 steps when γ = 1.
pub fn default_collect_horizon(discount: f64) -> usize {
    if discount <= 0.0 {
        1
    } else if discount < 1.0 {
        ((0.01f64).ln() / discount.ln()).ceil().max(1.0) as usize
    } else {
        200
    }
}

/// The absorbing states of `model`: the largest set C of states, closed
/// under every action (T(s'|s,a) > 0 with s ∈ C implies s' ∈ C), on which
/// every reward is zero. Once there, no policy collects anything more, so
/// belief collection restarts (RockSample's exit, Tag's tagged state).
pub fn absorbing_states(model: &Pomdp) -> Vec<bool> {
    let (ns, na) = (model.n_states(), model.n_actions());
    let mut inside: Vec<bool> = (0..ns)
        .map(|s| (0..na).all(|a| model.reward(s, a) == 0.0))
        .collect();
    loop {
        let mut changed = false;
        for s in 0..ns {
            if inside[s]
                && (0..na).any(|a| {
                    let (cols, probs) = model.transition(a).row(s);
                    cols.iter()
                        .zip(probs)
                        .any(|(&c, &p)| p > 0.0 && !inside[c as usize])
                })
            {
                inside[s] = false;
                changed = true;
            }
        }
        if !changed {
            return inside;
        }
    }
}

/// The default belief sample: `samples` beliefs from episodes of
/// [`MdpGreedyExplorer`] with exploration probability `epsilon`, filtered
/// exactly, restarted from b₀ at every reset, on entering an
/// [`absorbing_states`] state and after [`default_collect_horizon`] steps.
/// See [`collect_covering`].
///
/// # Errors
/// As [`MdpGreedyExplorer::new`], and the collection's own errors ([`BeliefMdpError::Filter`]).
pub fn collect_default(
    model: &Pomdp,
    samples: usize,
    epsilon: f64,
    seed: u64,
) -> Result<BeliefSet, BeliefMdpError> {
    let params = CollectParams::new(samples)
        .horizon(default_collect_horizon(model.discount()))
        .absorbing(absorbing_states(model));
    Ok(collect_covering(model, &params, epsilon, seed)?.0)
}

/// Beliefs from episodes of [`MdpGreedyExplorer`] with exploration
/// probability `epsilon` under `params`, driven by ChaCha8 seeded with
/// `seed` on stream `u64::MAX` (so it never shares a stream with the
/// evaluation trials of [`crate::trial_rng`]).
///
/// # Errors
/// As [`collect_default`].
pub fn collect_covering(
    model: &Pomdp,
    params: &CollectParams,
    epsilon: f64,
    seed: u64,
) -> Result<(BeliefSet, CollectInfo), BeliefMdpError> {
    collect_covering_observed(model, params, epsilon, seed, &mut || {})
}

/// [`collect_covering`], calling `on_sample` once per belief collected (a
/// progress bar's tick); the beliefs are the same.
///
/// # Errors
/// As [`collect_default`].
pub fn collect_covering_observed(
    model: &Pomdp,
    params: &CollectParams,
    epsilon: f64,
    seed: u64,
    on_sample: &mut dyn FnMut(),
) -> Result<(BeliefSet, CollectInfo), BeliefMdpError> {
    let mut explorer = Observed {
        inner: MdpGreedyExplorer::new(model, epsilon)?,
        on_act: on_sample,
    };
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(u64::MAX);
    Ok(collect_episodes(model, &mut explorer, params, &mut rng)?)
}

/// A controller that reports each of its actions (one per collected belief).
struct Observed<'f, K> {
    inner: K,
    on_act: &'f mut dyn FnMut(),
}

impl<K: Controller<()>> Controller<()> for Observed<'_, K> {
    fn act(&mut self, visible: &(), belief: &[f64], rng: &mut dyn RngCore) -> usize {
        (self.on_act)();
        self.inner.act(visible, belief, rng)
    }

    fn reset(&mut self) {
        self.inner.reset();
    }
}

impl Controller<()> for MdpGreedyExplorer {
    fn act(&mut self, _visible: &(), belief: &[f64], rng: &mut dyn RngCore) -> usize {
        if rng.random::<f64>() < self.epsilon {
            return rng.random_range(0..self.n_actions);
        }
        let likely = belief
            .iter()
            .enumerate()
            .fold((0, f64::NEG_INFINITY), |(bs, bp), (s, &p)| {
                if p > bp { (s, p) } else { (bs, bp) }
            })
            .0;
        self.greedy[likely]
    }
}

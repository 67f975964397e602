//! The default controller for collecting sample beliefs.

use belief_filter::{BeliefSet, Controller, collect_beliefs};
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

/// The default belief sample: `samples` steps of [`MdpGreedyExplorer`] with
/// exploration probability `epsilon`, filtered exactly and restarted at every
/// reset, driven by ChaCha8 seeded with `seed` on stream `u64::MAX` (so it
/// never shares a stream with the evaluation trials of [`crate::trial_rng`]).
pub fn collect_default(
    model: &Pomdp,
    samples: usize,
    epsilon: f64,
    seed: u64,
) -> Result<BeliefSet, BeliefMdpError> {
    let mut explorer = MdpGreedyExplorer::new(model, epsilon)?;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(u64::MAX);
    Ok(collect_beliefs(model, &mut explorer, samples, &mut rng)?)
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

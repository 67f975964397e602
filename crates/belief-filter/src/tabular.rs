//! The tabular POMDP seen through the filter's model traits.

use pomdp_model::Pomdp;
use rand::RngCore;

use crate::{FilterModel, GenerativeModel, Outcome};

impl FilterModel for Pomdp {
    type Visible = ();

    fn n_hidden(&self) -> usize {
        self.n_states()
    }
    fn n_actions(&self) -> usize {
        Pomdp::n_actions(self)
    }
    fn n_observations(&self) -> usize {
        Pomdp::n_observations(self)
    }
    fn next_visible(&self, _: &(), _: usize) {}

    fn predict(&self, _: &(), belief: &[f64], action: usize, out: &mut [f64]) {
        self.transition(action).left_mul_into(belief, out);
    }

    fn observation_likelihoods(&self, _: &(), predicted: &[f64], action: usize, out: &mut [f64]) {
        self.observation(action).left_mul_into(predicted, out);
    }

    fn condition(&self, _: &(), predicted: &[f64], action: usize, z: usize, out: &mut [f64]) {
        // Row z of the transposed observation matrix lists the states that can emit z.
        out.fill(0.0);
        let (states, likelihoods) = self.observation_by_z(action).row(z);
        for (&s, &o) in states.iter().zip(likelihoods) {
            let s = s as usize;
            out[s] = predicted[s] * o;
        }
    }
}

/// A tabular model *ends* an episode at a reset (T(·|s,a) = b₀) only when
/// γ = 1, the paper's episodic setting. With γ < 1 the problem goes on as
/// the file says: the reset row sends the state to b₀ and the observation
/// that follows is drawn from O(·|s',a) and filtered like any other, so
/// [`Outcome::reset`] is false and [`GenerativeModel::reset_probability`]
/// is 0. Forgetting that observation (restarting from b₀ itself) loses
/// information the file gives: on cheese and 4x3 the near-optimal Perseus
/// policy scored 3.21 and 1.55 that way, against its own lower bounds 3.47
/// and 1.86 on the file's POMDP.
impl GenerativeModel for Pomdp {
    fn discount(&self) -> f64 {
        Pomdp::discount(self)
    }

    fn initial(&self) -> ((), Vec<f64>) {
        ((), self.initial_belief().to_vec())
    }

    fn sample_initial(&self, mut rng: &mut dyn RngCore) -> ((), usize) {
        ((), self.sample_initial_state(&mut rng))
    }

    fn step(&self, _: &(), hidden: usize, action: usize, mut rng: &mut dyn RngCore) -> Outcome<()> {
        let step = self.sample(hidden, action, &mut rng);
        Outcome {
            visible: (),
            hidden: step.next_state,
            observation: step.observation,
            reward: step.reward,
            reset: ends_episodes(self) && self.resets(hidden, action),
        }
    }

    fn expected_reward(&self, _: &(), belief: &[f64], action: usize) -> f64 {
        belief
            .iter()
            .enumerate()
            .filter(|&(_, &p)| p != 0.0)
            .map(|(s, &p)| p * self.reward(s, action))
            .sum()
    }

    fn reset_probability(&self, _: &(), belief: &[f64], action: usize) -> f64 {
        if !ends_episodes(self) {
            return 0.0;
        }
        belief
            .iter()
            .enumerate()
            .filter(|&(s, &p)| p != 0.0 && self.resets(s, action))
            .map(|(_, &p)| p)
            .sum()
    }
}

/// Whether a reset ends the episode (γ = 1; see the `GenerativeModel` impl).
fn ends_episodes(model: &Pomdp) -> bool {
    model.discount() >= 1.0
}

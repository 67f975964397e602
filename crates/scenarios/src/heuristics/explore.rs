//! The belief-collection controller of section 3.

use std::sync::Arc;

use belief_filter::Controller;
use rand::{Rng, RngCore};

use crate::ScenarioError;
use crate::mdp::{MdpSolution, argmax};

/// "A hand-coded controller, alternating at random between exploration
/// actions and the MDP solution, taking as the current state the
/// maximum-likelihood state of the belief" (section 3): at each step, with
/// probability `explore_probability` a uniformly drawn exploration action,
/// otherwise the MDP action of the most likely state.
#[derive(Debug, Clone)]
pub struct ExplorationController {
    mdp: Arc<MdpSolution>,
    explore_probability: f64,
    exploration_actions: Vec<usize>,
}

impl ExplorationController {
    /// Checks that the probability lies in [0, 1] and that at least one
    /// exploration action is given when it is positive.
    pub fn new(
        mdp: Arc<MdpSolution>,
        explore_probability: f64,
        exploration_actions: Vec<usize>,
    ) -> Result<Self, ScenarioError> {
        if !(0.0..=1.0).contains(&explore_probability) {
            return Err(ScenarioError::Config(format!(
                "explore_probability = {explore_probability} must lie in [0, 1]"
            )));
        }
        if explore_probability > 0.0 && exploration_actions.is_empty() {
            return Err(ScenarioError::Config(
                "exploring needs at least one exploration action".to_string(),
            ));
        }
        Ok(Self {
            mdp,
            explore_probability,
            exploration_actions,
        })
    }
}

impl Controller<()> for ExplorationController {
    fn act(&mut self, _: &(), belief: &[f64], rng: &mut dyn RngCore) -> usize {
        if rng.random::<f64>() < self.explore_probability {
            self.exploration_actions[rng.random_range(0..self.exploration_actions.len())]
        } else {
            self.mdp.action(argmax(belief))
        }
    }
}

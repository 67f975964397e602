//! The maximum-likelihood heuristic: act as the MDP policy would in the most
//! likely state.

use std::sync::Arc;

use belief_filter::Controller;
use rand::RngCore;

use crate::mdp::{MdpSolution, argmax};

/// The "ML heuristic" of section 7: take the most likely state of the belief
/// (the lowest-numbered on ties) and do what the fully observed MDP policy
/// does there. It never senses, since sensing is worthless when the state is known.
#[derive(Debug, Clone)]
pub struct MlController {
    mdp: Arc<MdpSolution>,
}

impl MlController {
    /// The controller for a solved MDP.
    pub fn new(mdp: Arc<MdpSolution>) -> Self {
        Self { mdp }
    }
}

impl Controller<()> for MlController {
    fn act(&mut self, _: &(), belief: &[f64], _: &mut dyn RngCore) -> usize {
        self.mdp.action(argmax(belief))
    }
}

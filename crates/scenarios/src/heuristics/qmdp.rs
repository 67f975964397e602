//! QMDP (Littman, Cassandra & Kaelbling 1995): the belief-weighted Q values
//! of the fully observed MDP.

use std::sync::Arc;

use belief_filter::Controller;
use rand::RngCore;

use crate::mdp::{MdpSolution, argmax};

/// Chooses `argmax_a Σ_s b(s) Q*(s, a)`. Not in the paper; the standard
/// baseline today. It assumes all uncertainty vanishes after one step, so it
/// never pays for information either.
#[derive(Debug, Clone)]
pub struct QmdpController {
    mdp: Arc<MdpSolution>,
}

impl QmdpController {
    /// The controller for a solved MDP.
    pub fn new(mdp: Arc<MdpSolution>) -> Self {
        Self { mdp }
    }
}

impl Controller<()> for QmdpController {
    fn act(&mut self, _: &(), belief: &[f64], _: &mut dyn RngCore) -> usize {
        argmax(&self.mdp.belief_q(belief))
    }
}

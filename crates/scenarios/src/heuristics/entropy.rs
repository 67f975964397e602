//! The entropy heuristic of Cassandra, Kaelbling & Kurien (1996), "dual-mode
//! control": gather information while the belief is uncertain, otherwise act
//! as the fully observed MDP would in the most likely state.

use std::sync::Arc;

use belief_filter::{Controller, GenerativeModel, filter};
use pomdp_model::Pomdp;
use rand::RngCore;

use crate::ScenarioError;
use crate::heuristics::entropy;
use crate::mdp::{MdpSolution, argmax};

/// With `H(b)/ln|S|` the normalised entropy of the belief:
///
/// - if `H(b)/ln|S| > κ`, take `argmin_a E_z[H(b'_{a,z})]`, the action whose
///   posterior is expected to be least uncertain (eq. 34-36 for b'_{a,z}
///   and p(z|b_a); a resetting action leads to b₀ with its probability);
/// - otherwise the MDP action of the most likely state (as the ML heuristic).
///
/// κ is the threshold (Cassandra et al. leave it to the user). Ties go to the
/// lowest action index. It never weighs rewards while uncertain, which is the
/// heuristic's known weakness: it gathers information whether or not that
/// information pays.
pub struct EntropyController<'a> {
    pomdp: &'a Pomdp,
    mdp: Arc<MdpSolution>,
    threshold: f64,
    max_entropy: f64,
    initial_entropy: f64,
    /// The actions it may choose while uncertain (`None`: all).
    sensing: Option<Vec<usize>>,
}

impl Clone for EntropyController<'_> {
    fn clone(&self) -> Self {
        Self {
            pomdp: self.pomdp,
            mdp: Arc::clone(&self.mdp),
            threshold: self.threshold,
            max_entropy: self.max_entropy,
            initial_entropy: self.initial_entropy,
            sensing: self.sensing.clone(),
        }
    }
}

impl<'a> EntropyController<'a> {
    /// The heuristic on `pomdp` with normalised-entropy threshold κ =
    /// `threshold` in [0, 1].
    pub fn new(
        pomdp: &'a Pomdp,
        mdp: Arc<MdpSolution>,
        threshold: f64,
    ) -> Result<Self, ScenarioError> {
        if !(0.0..=1.0).contains(&threshold) {
            return Err(ScenarioError::Config(format!(
                "the entropy heuristic's threshold {threshold} must lie in [0, 1]"
            )));
        }
        Ok(Self {
            pomdp,
            mdp,
            threshold,
            max_entropy: (pomdp.n_states() as f64).ln().max(f64::MIN_POSITIVE),
            initial_entropy: entropy(&pomdp.initial().1),
            sensing: None,
        })
    }

    /// Restricts the choice while uncertain to `actions`: a problem whose
    /// declaration resets to a sharp b₀ (Longwood's `at_goal`) would
    /// otherwise "reduce entropy" by declaring.
    pub fn sensing_actions(mut self, actions: Vec<usize>) -> Self {
        self.sensing = Some(actions);
        self
    }

    /// E_z[H(b'_{a,z})] for action `a` at `belief`.
    pub fn expected_entropy(&self, belief: &[f64], a: usize) -> Result<f64, ScenarioError> {
        let reset = self.pomdp.reset_probability(&(), belief, a).clamp(0.0, 1.0);
        let mut expected = reset * self.initial_entropy;
        if reset < 1.0 {
            let predicted = filter::predict(self.pomdp, &(), belief, a)?;
            let likelihoods = filter::observation_likelihoods(self.pomdp, &(), &predicted, a)?;
            for (z, &pz) in likelihoods.iter().enumerate().filter(|&(_, &p)| p > 0.0) {
                let posterior = filter::update(self.pomdp, &(), &predicted, a, z)?;
                expected += (1.0 - reset) * pz * entropy(&posterior);
            }
        }
        Ok(expected)
    }
}

impl Controller<()> for EntropyController<'_> {
    fn act(&mut self, _: &(), belief: &[f64], _: &mut dyn RngCore) -> usize {
        if entropy(belief) / self.max_entropy <= self.threshold {
            return self.mdp.action(argmax(belief));
        }
        let mut best: Option<(usize, f64)> = None;
        let all: Vec<usize> = (0..self.pomdp.n_actions()).collect();
        for &a in self.sensing.as_ref().unwrap_or(&all) {
            // The filter accepts every belief the evaluation gives it; an
            // action it refuses is simply not a candidate.
            if let Ok(h) = self.expected_entropy(belief, a)
                && best.is_none_or(|(_, b)| h < b)
            {
                best = Some((a, h));
            }
        }
        best.map_or_else(|| self.mdp.action(argmax(belief)), |(a, _)| a)
    }
}

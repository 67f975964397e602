//! The lower bound: a set of alpha vectors, `V(b) = max_k α_k · b`, each
//! the value of a conditional plan starting with its action, and the policy
//! that acts by the maximising vector.

use belief_filter::Controller;
use rand::RngCore;

/// A belief stored densely with the list of its non-zero states, so that
/// dot products touch only its support.
#[derive(Debug, Clone, PartialEq)]
pub struct Belief {
    dense: Vec<f64>,
    support: Vec<u32>,
}

impl Belief {
    /// Wraps a dense belief (or any non-negative vector).
    pub fn new(dense: Vec<f64>) -> Self {
        let support = (0..dense.len() as u32)
            .filter(|&s| dense[s as usize] != 0.0)
            .collect();
        Self { dense, support }
    }

    /// The dense values.
    pub fn dense(&self) -> &[f64] {
        &self.dense
    }

    /// The states of non-zero probability, increasing.
    pub fn support(&self) -> &[u32] {
        &self.support
    }

    /// `Σ_s v(s) b(s)` over the support.
    pub fn dot(&self, v: &[f64]) -> f64 {
        self.support
            .iter()
            .map(|&s| v[s as usize] * self.dense[s as usize])
            .sum()
    }
}

/// Alpha vectors over |S| states, each with the action its plan starts with.
#[derive(Debug, Clone, PartialEq)]
pub struct AlphaVectors {
    n_states: usize,
    /// Vector k at `k * |S| .. (k + 1) * |S|`.
    data: Vec<f64>,
    actions: Vec<usize>,
}

impl AlphaVectors {
    /// An empty set over `n_states` states.
    pub fn new(n_states: usize) -> Self {
        Self {
            n_states,
            data: Vec::new(),
            actions: Vec::new(),
        }
    }

    /// Adds a vector whose plan starts with `action`.
    pub fn push(&mut self, alpha: &[f64], action: usize) {
        assert_eq!(
            alpha.len(),
            self.n_states,
            "alpha vector of the wrong length"
        );
        self.data.extend_from_slice(alpha);
        self.actions.push(action);
    }

    /// |S|.
    pub fn n_states(&self) -> usize {
        self.n_states
    }

    /// Number of vectors.
    pub fn len(&self) -> usize {
        self.actions.len()
    }

    /// Whether the set is empty.
    pub fn is_empty(&self) -> bool {
        self.actions.is_empty()
    }

    /// Vector `k`.
    pub fn vector(&self, k: usize) -> &[f64] {
        &self.data[k * self.n_states..(k + 1) * self.n_states]
    }

    /// The action vector `k`'s plan starts with.
    pub fn action(&self, k: usize) -> usize {
        self.actions[k]
    }

    /// The maximising vector at `belief` and its value (the first on ties);
    /// `None` for an empty set.
    pub fn best(&self, belief: &Belief) -> Option<(usize, f64)> {
        let mut best: Option<(usize, f64)> = None;
        for k in 0..self.len() {
            let v = belief.dot(self.vector(k));
            if best.is_none_or(|(_, b)| v > b) {
                best = Some((k, v));
            }
        }
        best
    }

    /// `V(b) = max_k α_k · b` (−∞ for an empty set).
    pub fn value(&self, belief: &[f64]) -> f64 {
        self.best(&Belief::new(belief.to_vec()))
            .map_or(f64::NEG_INFINITY, |(_, v)| v)
    }

    /// The policy acting by the maximising vector.
    pub fn policy(&self) -> AlphaPolicy {
        AlphaPolicy {
            alphas: self.clone(),
        }
    }
}

/// Acts by `argmax_k α_k · b` (the first on ties): the lower bound's greedy
/// policy, for evaluation by the same seeded trials as every controller.
#[derive(Debug, Clone, PartialEq)]
pub struct AlphaPolicy {
    alphas: AlphaVectors,
}

impl AlphaPolicy {
    /// The vectors behind the policy.
    pub fn alphas(&self) -> &AlphaVectors {
        &self.alphas
    }
}

impl Controller<()> for AlphaPolicy {
    fn act(&mut self, _: &(), belief: &[f64], _: &mut dyn RngCore) -> usize {
        self.alphas
            .best(&Belief::new(belief.to_vec()))
            .map_or(0, |(k, _)| self.alphas.action(k))
    }
}

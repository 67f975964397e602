//! The lower bound: a set of alpha vectors, `V(b) = max_k α_k · b`, each
//! the value of a conditional plan starting with its action, and the policy
//! that acts by the maximising vector.

use belief_filter::Controller;
use rand::RngCore;

/// A belief (or any non-negative vector) stored sparsely: its non-zero
/// states, increasing, and their values. Dot products and the sawtooth
/// touch only the support.
#[derive(Debug, Clone, PartialEq)]
pub struct Belief {
    n_states: usize,
    support: Vec<u32>,
    values: Vec<f64>,
}

impl Belief {
    /// The non-zero entries of a dense vector.
    pub fn new(dense: Vec<f64>) -> Self {
        let (support, values) = dense
            .iter()
            .enumerate()
            .filter(|&(_, &p)| p != 0.0)
            .map(|(s, &p)| (s as u32, p))
            .unzip();
        Self {
            n_states: dense.len(),
            support,
            values,
        }
    }

    /// From increasing states and their (non-zero) values.
    pub(crate) fn from_sparse(n_states: usize, support: Vec<u32>, values: Vec<f64>) -> Self {
        debug_assert!(support.windows(2).all(|w| w[0] < w[1]));
        Self {
            n_states,
            support,
            values,
        }
    }

    /// |S|.
    pub fn n_states(&self) -> usize {
        self.n_states
    }

    /// The states of non-zero value, increasing.
    pub fn support(&self) -> &[u32] {
        &self.support
    }

    /// The values at [`Belief::support`].
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    /// `(state, value)` over the support.
    pub fn iter(&self) -> impl Iterator<Item = (usize, f64)> + '_ {
        self.support
            .iter()
            .zip(&self.values)
            .map(|(&s, &p)| (s as usize, p))
    }

    /// The sum of the values.
    pub fn mass(&self) -> f64 {
        self.values.iter().sum()
    }

    /// The belief divided by its mass.
    pub fn normalised(&self) -> Self {
        let mass = self.mass();
        Self {
            n_states: self.n_states,
            support: self.support.clone(),
            values: self.values.iter().map(|p| p / mass).collect(),
        }
    }

    /// The dense vector.
    pub fn to_dense(&self) -> Vec<f64> {
        let mut out = vec![0.0; self.n_states];
        for (s, p) in self.iter() {
            out[s] = p;
        }
        out
    }

    /// `Σ_s v(s) b(s)` over the support.
    pub fn dot(&self, v: &[f64]) -> f64 {
        self.iter().map(|(s, p)| v[s] * p).sum()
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
    ///
    /// # Panics
    /// If `alpha` does not have one entry per state.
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

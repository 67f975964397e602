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
///
/// Stored densely (|S| values each) or sparsely: each vector's values on a
/// set of states (its domain) and, for every other state, its own `floor`,
/// a number proven below its plan's value at every state (see
/// `backup::sparse_lower_backup`), so a sparse vector lies below its plan's
/// value everywhere and stays a lower bound, with γ < 1 and with γ = 1.
#[derive(Debug, Clone, PartialEq)]
pub struct AlphaVectors {
    n_states: usize,
    storage: Storage,
    actions: Vec<usize>,
}

#[derive(Debug, Clone, PartialEq)]
enum Storage {
    /// Vector k at `k * |S| .. (k + 1) * |S|`.
    Dense(Vec<f64>),
    /// Vector k's domain at `states[offsets[k]..offsets[k + 1]]`
    /// (increasing), its values there in `values`, `floors[k]` elsewhere.
    Sparse {
        offsets: Vec<usize>,
        states: Vec<u32>,
        values: Vec<f64>,
        floors: Vec<f64>,
    },
}

impl AlphaVectors {
    /// An empty set of dense vectors over `n_states` states.
    pub fn new(n_states: usize) -> Self {
        Self {
            n_states,
            storage: Storage::Dense(Vec::new()),
            actions: Vec::new(),
        }
    }

    /// An empty set of sparse vectors over `n_states` states.
    pub fn new_sparse(n_states: usize) -> Self {
        Self {
            n_states,
            storage: Storage::Sparse {
                offsets: vec![0],
                states: Vec::new(),
                values: Vec::new(),
                floors: Vec::new(),
            },
            actions: Vec::new(),
        }
    }

    /// An empty set stored like this one.
    pub(crate) fn empty_like(&self) -> Self {
        match self.storage {
            Storage::Dense(_) => Self::new(self.n_states),
            Storage::Sparse { .. } => Self::new_sparse(self.n_states),
        }
    }

    /// Adds a vector whose plan starts with `action` (in a sparse set every
    /// entry is kept, with its smallest entry as the floor).
    ///
    /// # Panics
    /// If `alpha` does not have one entry per state.
    pub fn push(&mut self, alpha: &[f64], action: usize) {
        assert_eq!(
            alpha.len(),
            self.n_states,
            "alpha vector of the wrong length"
        );
        match &mut self.storage {
            Storage::Dense(data) => data.extend_from_slice(alpha),
            Storage::Sparse {
                offsets,
                states,
                values,
                floors,
            } => {
                states.extend(0..alpha.len() as u32);
                values.extend_from_slice(alpha);
                offsets.push(states.len());
                floors.push(alpha.iter().copied().fold(f64::INFINITY, f64::min));
            }
        }
        self.actions.push(action);
    }

    /// Adds a vector given on `domain` (increasing states) with `vals`
    /// there and `floor` at every other state (a dense set stores `floor`
    /// there).
    pub(crate) fn push_on(&mut self, domain: &[u32], vals: &[f64], floor: f64, action: usize) {
        debug_assert_eq!(domain.len(), vals.len());
        match &mut self.storage {
            Storage::Dense(data) => {
                let base = data.len();
                data.resize(base + self.n_states, floor);
                for (&s, &v) in domain.iter().zip(vals) {
                    data[base + s as usize] = v;
                }
            }
            Storage::Sparse {
                offsets,
                states,
                values,
                floors,
            } => {
                states.extend_from_slice(domain);
                values.extend_from_slice(vals);
                offsets.push(states.len());
                floors.push(floor);
            }
        }
        self.actions.push(action);
    }

    /// Adds vector `k` of `other` (stored alike).
    pub(crate) fn push_from(&mut self, other: &Self, k: usize) {
        match other.entries(k) {
            (Some(domain), vals) => self.push_on(domain, vals, other.floor(k), other.action(k)),
            (None, vals) => self.push(vals, other.action(k)),
        }
    }

    /// Vector `k`'s domain (`None`: every state) and its values there.
    pub(crate) fn entries(&self, k: usize) -> (Option<&[u32]>, &[f64]) {
        match &self.storage {
            Storage::Dense(data) => (None, &data[k * self.n_states..(k + 1) * self.n_states]),
            Storage::Sparse {
                offsets,
                states,
                values,
                ..
            } => {
                let r = offsets[k]..offsets[k + 1];
                (Some(&states[r.clone()]), &values[r])
            }
        }
    }

    /// Vector `k`'s value outside its domain (−∞ when dense: every state is
    /// in the domain).
    pub fn floor(&self, k: usize) -> f64 {
        match &self.storage {
            Storage::Dense(_) => f64::NEG_INFINITY,
            Storage::Sparse { floors, .. } => floors[k],
        }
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

    /// Whether the vectors are stored sparsely.
    pub fn is_sparse(&self) -> bool {
        matches!(self.storage, Storage::Sparse { .. })
    }

    /// Entries stored (|S| per dense vector, the domain per sparse one).
    pub fn stored_entries(&self) -> usize {
        match &self.storage {
            Storage::Dense(data) => data.len(),
            Storage::Sparse { values, .. } => values.len(),
        }
    }

    /// Bytes held by the vectors' values (and domains and floors, when
    /// sparse) and actions.
    pub fn bytes(&self) -> usize {
        let values = match &self.storage {
            Storage::Dense(data) => data.len() * 8,
            Storage::Sparse {
                offsets,
                states,
                values,
                floors,
            } => offsets.len() * 8 + states.len() * 4 + values.len() * 8 + floors.len() * 8,
        };
        values + self.actions.len() * 8
    }

    /// Vector `k` as |S| values.
    pub fn vector(&self, k: usize) -> Vec<f64> {
        match self.entries(k) {
            (None, vals) => vals.to_vec(),
            (Some(domain), vals) => {
                let mut out = vec![self.floor(k); self.n_states];
                for (&s, &v) in domain.iter().zip(vals) {
                    out[s as usize] = v;
                }
                out
            }
        }
    }

    /// Vector `k` at state `s`.
    pub fn get(&self, k: usize, s: usize) -> f64 {
        match self.entries(k) {
            (None, vals) => vals[s],
            (Some(domain), vals) => match domain.binary_search(&(s as u32)) {
                Ok(i) => vals[i],
                Err(_) => self.floor(k),
            },
        }
    }

    /// `α_k · b` for a sparse (possibly unnormalised) belief. When the
    /// domain holds the support this is the dense sum, bit for bit.
    pub fn dot(&self, k: usize, belief: &Belief) -> f64 {
        match self.entries(k) {
            (None, vals) => belief.dot(vals),
            (Some(domain), vals) => {
                // Merge the two increasing lists; the mass outside the
                // domain is valued at the floor.
                let mut inside = 0.0;
                let mut outside = 0.0;
                let mut i = 0;
                for (s, p) in belief.iter() {
                    while i < domain.len() && (domain[i] as usize) < s {
                        i += 1;
                    }
                    if i < domain.len() && domain[i] as usize == s {
                        inside += p * vals[i];
                    } else {
                        outside += p;
                    }
                }
                if outside > 0.0 {
                    inside + outside * self.floor(k)
                } else {
                    inside
                }
            }
        }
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
            let v = self.dot(k, belief);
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

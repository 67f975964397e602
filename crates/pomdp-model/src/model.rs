//! The validated tabular POMDP and its builder.

use rand::Rng;
use serde::{Deserialize, Serialize};

use crate::{CsrMatrix, ModelError};

/// Default tolerance on row sums, the one pomdp-solve uses.
pub const DEFAULT_TOLERANCE: f64 = 1e-5;

/// A finite set of states, actions or observations: a size and optional names.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Space {
    len: usize,
    names: Option<Vec<String>>,
}

impl Space {
    /// `len` elements numbered `0..len`.
    pub fn numbered(len: usize) -> Self {
        Self { len, names: None }
    }

    /// Named elements; the number of names is the size.
    pub fn named(names: Vec<String>) -> Self {
        Self {
            len: names.len(),
            names: Some(names),
        }
    }

    /// Number of elements.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether the set is empty.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The names, if the elements have names.
    pub fn names(&self) -> Option<&[String]> {
        self.names.as_deref()
    }

    /// `"3 (tiger-left)"` or `"3"`, for error messages.
    pub fn describe(&self, i: usize) -> String {
        match self.names.as_ref().and_then(|n| n.get(i)) {
            Some(name) => format!("{i} ({name})"),
            None => i.to_string(),
        }
    }

    /// The index of a name.
    pub fn index_of(&self, name: &str) -> Option<usize> {
        self.names.as_ref()?.iter().position(|n| n == name)
    }
}

/// One simulated step: the state reached, the observation received and the reward.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Step {
    /// s' ~ T(·|s,a).
    pub next_state: usize,
    /// z ~ O(·|s',a).
    pub observation: usize,
    /// R(s,a).
    pub reward: f64,
}

/// A validated tabular POMDP (S, A, Z, T, O, R, γ, b₀).
///
/// Obtained only from [`PomdpBuilder::build`] (or the readers, which use it),
/// so every instance has distributions for rows.
#[derive(Debug, Clone, PartialEq)]
pub struct Pomdp {
    pub(crate) data: PomdpData,
    /// `resets[s * |A| + a]`: T(·|s,a) is the initial belief.
    resets: Vec<bool>,
    /// Per action, the transpose of the observation matrix (|Z| × |S|).
    observations_by_z: Vec<CsrMatrix>,
}

/// The raw content of a POMDP, before validation. Also the saved-model payload.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct PomdpData {
    pub(crate) states: Space,
    pub(crate) actions: Space,
    pub(crate) observations: Space,
    pub(crate) discount: f64,
    /// Per action, |S| × |S|: row s, column s'.
    pub(crate) transitions: Vec<CsrMatrix>,
    /// Per action, |S| × |Z|: row s', column z.
    pub(crate) observation_model: Vec<CsrMatrix>,
    /// R(s,a) at `s * |A| + a`.
    pub(crate) rewards: Vec<f64>,
    pub(crate) initial_belief: Vec<f64>,
}

impl Pomdp {
    /// Starts a builder for a model with these states, actions and observations.
    pub fn builder(states: Space, actions: Space, observations: Space) -> PomdpBuilder {
        PomdpBuilder::new(states, actions, observations)
    }

    /// |S|.
    pub fn n_states(&self) -> usize {
        self.data.states.len()
    }
    /// |A|.
    pub fn n_actions(&self) -> usize {
        self.data.actions.len()
    }
    /// |Z|.
    pub fn n_observations(&self) -> usize {
        self.data.observations.len()
    }
    /// The states (size and names).
    pub fn states(&self) -> &Space {
        &self.data.states
    }
    /// The actions (size and names).
    pub fn actions(&self) -> &Space {
        &self.data.actions
    }
    /// The observations (size and names).
    pub fn observations(&self) -> &Space {
        &self.data.observations
    }
    /// The discount γ ∈ [0, 1].
    pub fn discount(&self) -> f64 {
        self.data.discount
    }
    /// T(·|·,a) as an |S| × |S| CSR matrix (row s, column s').
    pub fn transition(&self, action: usize) -> &CsrMatrix {
        &self.data.transitions[action]
    }
    /// O(·|·,a) as an |S| × |Z| CSR matrix (row s', column z).
    pub fn observation(&self, action: usize) -> &CsrMatrix {
        &self.data.observation_model[action]
    }
    /// O(z|·,a) as a |Z| × |S| CSR matrix: row z lists the next states s'
    /// that can emit z and their likelihoods (the transpose of
    /// [`Pomdp::observation`], kept so that conditioning a belief on z, the
    /// numerator of eq. 35, touches only those states).
    pub fn observation_by_z(&self, action: usize) -> &CsrMatrix {
        &self.observations_by_z[action]
    }
    /// Expected immediate reward R(s,a).
    pub fn reward(&self, state: usize, action: usize) -> f64 {
        self.data.rewards[state * self.n_actions() + action]
    }
    /// The initial belief b₀.
    pub fn initial_belief(&self) -> &[f64] {
        &self.data.initial_belief
    }
    /// Whether taking `action` in `state` restarts the problem: T(·|s,a) = b₀
    /// (the `.pomdp` format's `reset`, Tiger's door opening, the toy's
    /// declare_goal). Episodic simulations end there.
    pub fn resets(&self, state: usize, action: usize) -> bool {
        self.resets[state * self.n_actions() + action]
    }

    /// Samples one step from `state` under `action` with the caller's rng.
    pub fn sample<R: Rng + ?Sized>(&self, state: usize, action: usize, rng: &mut R) -> Step {
        let next_state = sample_row(self.transition(action), state, rng);
        let observation = sample_row(self.observation(action), next_state, rng);
        Step {
            next_state,
            observation,
            reward: self.reward(state, action),
        }
    }

    /// Samples a state from the initial belief.
    pub fn sample_initial_state<R: Rng + ?Sized>(&self, rng: &mut R) -> usize {
        sample_slice(&self.data.initial_belief, rng)
    }

    /// Total stored non-zeros of T(·|·,a).
    pub fn transition_nnz(&self, action: usize) -> usize {
        self.transition(action).nnz()
    }
}

/// Draws an index of a (sparse) row in proportion to its values.
fn sample_row<R: Rng + ?Sized>(m: &CsrMatrix, row: usize, rng: &mut R) -> usize {
    let (cols, vals) = m.row(row);
    let total: f64 = vals.iter().sum();
    let mut u = rng.random::<f64>() * total;
    for (&c, &v) in cols.iter().zip(vals) {
        if u < v {
            return c as usize;
        }
        u -= v;
    }
    // Rounding left u just above the last value: the last entry was drawn.
    *cols.last().expect("validated rows are never empty") as usize
}

/// Draws an index of a dense distribution in proportion to its values.
fn sample_slice<R: Rng + ?Sized>(p: &[f64], rng: &mut R) -> usize {
    let total: f64 = p.iter().sum();
    let mut u = rng.random::<f64>() * total;
    let mut last = 0;
    for (i, &v) in p.iter().enumerate() {
        if v > 0.0 {
            if u < v {
                return i;
            }
            u -= v;
            last = i;
        }
    }
    last
}

/// Assembles a [`Pomdp`] and validates it.
///
/// Unset transitions default to the identity, unset observations to a single
/// observation 0 with certainty only when |Z| = 1 (otherwise they must be
/// given), rewards to zero, the initial belief to uniform, the discount to 1.
#[derive(Debug, Clone)]
pub struct PomdpBuilder {
    data: PomdpData,
    transitions: Vec<Option<CsrMatrix>>,
    observation_model: Vec<Option<CsrMatrix>>,
    initial: Option<Vec<f64>>,
    tolerance: f64,
}

impl PomdpBuilder {
    fn new(states: Space, actions: Space, observations: Space) -> Self {
        let (ns, na) = (states.len(), actions.len());
        Self {
            data: PomdpData {
                states,
                actions,
                observations,
                discount: 1.0,
                transitions: Vec::new(),
                observation_model: Vec::new(),
                rewards: vec![0.0; ns * na],
                initial_belief: Vec::new(),
            },
            transitions: vec![None; na],
            observation_model: vec![None; na],
            initial: None,
            tolerance: DEFAULT_TOLERANCE,
        }
    }

    /// Sets γ.
    pub fn discount(mut self, discount: f64) -> Self {
        self.data.discount = discount;
        self
    }

    /// Sets T(·|·,a) (|S| × |S|, row s, column s').
    pub fn transition(mut self, action: usize, matrix: CsrMatrix) -> Self {
        self.transitions[action] = Some(matrix);
        self
    }

    /// Sets O(·|·,a) (|S| × |Z|, row s', column z).
    pub fn observation(mut self, action: usize, matrix: CsrMatrix) -> Self {
        self.observation_model[action] = Some(matrix);
        self
    }

    /// Sets R(s,a).
    pub fn reward(mut self, state: usize, action: usize, reward: f64) -> Self {
        let na = self.data.actions.len();
        self.data.rewards[state * na + action] = reward;
        self
    }

    /// Sets all of R(s,a) at once, laid out as `rewards[s * |A| + a]`.
    pub fn rewards(mut self, rewards: Vec<f64>) -> Self {
        self.data.rewards = rewards;
        self
    }

    /// Sets b₀.
    pub fn initial_belief(mut self, belief: Vec<f64>) -> Self {
        self.initial = Some(belief);
        self
    }

    /// Sets the tolerance on row sums (default [`DEFAULT_TOLERANCE`]).
    pub fn tolerance(mut self, tolerance: f64) -> Self {
        self.tolerance = tolerance;
        self
    }

    /// Validates and returns the model: sizes agree, every number is finite,
    /// probabilities are non-negative, every T(·|s,a) and O(·|s',a) row sums to
    /// 1 within the tolerance, γ ∈ [0, 1] and b₀ is a distribution.
    ///
    /// # Errors
    /// [`ModelError::MissingObservations`] and every rule of validation: [`ModelError::Empty`],
    /// [`ModelError::SizeMismatch`], [`ModelError::TooLarge`], [`ModelError::Discount`],
    /// [`ModelError::InvalidValue`], [`ModelError::RowSum`], [`ModelError::InitialBeliefSum`].
    pub fn build(self) -> Result<Pomdp, ModelError> {
        let Self {
            mut data,
            transitions,
            observation_model,
            initial,
            tolerance,
        } = self;
        let (ns, nz) = (data.states.len(), data.observations.len());
        data.transitions = transitions
            .into_iter()
            .map(|t| t.unwrap_or_else(|| CsrMatrix::identity(ns)))
            .collect();
        data.observation_model = observation_model
            .into_iter()
            .enumerate()
            .map(|(a, o)| match o {
                Some(o) => Ok(o),
                None if nz == 1 => CsrMatrix::from_triplets(ns, 1, (0..ns).map(|s| (s, 0, 1.0))),
                None => Err(ModelError::MissingObservations {
                    action: data.actions.describe(a),
                }),
            })
            .collect::<Result<_, _>>()?;
        data.initial_belief = initial.unwrap_or_else(|| vec![1.0 / ns as f64; ns]);
        Pomdp::from_data(data, tolerance)
    }
}

impl Pomdp {
    /// Validates raw data and computes the derived reset table.
    pub(crate) fn from_data(data: PomdpData, tolerance: f64) -> Result<Self, ModelError> {
        validate(&data, tolerance)?;
        let (ns, na) = (data.states.len(), data.actions.len());
        let support = data.initial_belief.iter().filter(|&&p| p != 0.0).count();
        let mut resets = vec![false; ns * na];
        for a in 0..na {
            for s in 0..ns {
                resets[s * na + a] =
                    row_equals_dense(&data.transitions[a], s, &data.initial_belief, support);
            }
        }
        let observations_by_z = data
            .observation_model
            .iter()
            .map(CsrMatrix::transpose)
            .collect();
        Ok(Self {
            data,
            resets,
            observations_by_z,
        })
    }
}

/// Whether row `row` of `m` equals `dense`, whose number of non-zeros is `support`.
fn row_equals_dense(m: &CsrMatrix, row: usize, dense: &[f64], support: usize) -> bool {
    let (cols, vals) = m.row(row);
    support == cols.len()
        && cols
            .iter()
            .zip(vals)
            .all(|(&c, &v)| (dense[c as usize] - v).abs() <= 1e-12)
}

/// Checks that sizes agree, every number is finite, probabilities are
/// non-negative, every T(·|s,a) and O(·|s',a) row sums to 1 within
/// `tolerance`, γ ∈ [0, 1] and b₀ is a distribution.
pub(crate) fn validate(data: &PomdpData, tolerance: f64) -> Result<(), ModelError> {
    let (ns, na, nz) = (
        data.states.len(),
        data.actions.len(),
        data.observations.len(),
    );
    if ns == 0 || na == 0 || nz == 0 {
        return Err(ModelError::Empty {
            states: ns,
            actions: na,
            observations: nz,
        });
    }
    for (what, space) in [
        ("state", &data.states),
        ("action", &data.actions),
        ("observation", &data.observations),
    ] {
        if let Some(names) = space.names()
            && names.len() != space.len()
        {
            return Err(ModelError::SizeMismatch {
                what: format!("{what} names vs {what}s"),
                expected: space.len(),
                found: names.len(),
            });
        }
    }
    let limit = u32::MAX as usize;
    for (what, size) in [("states", ns), ("observations", nz)] {
        if size > limit {
            return Err(ModelError::TooLarge { what, size, limit });
        }
    }
    if ns.checked_mul(na).is_none() {
        return Err(ModelError::TooLarge {
            what: "states x actions",
            size: usize::MAX,
            limit: usize::MAX,
        });
    }
    if !(0.0..=1.0).contains(&data.discount) {
        return Err(ModelError::Discount(data.discount));
    }
    for (what, expected, found) in [
        ("transition matrices vs actions", na, data.transitions.len()),
        (
            "observation matrices vs actions",
            na,
            data.observation_model.len(),
        ),
        ("rewards vs states x actions", ns * na, data.rewards.len()),
    ] {
        if found != expected {
            return Err(ModelError::SizeMismatch {
                what: what.to_string(),
                expected,
                found,
            });
        }
    }
    for (kind, row_kind, mats, cols) in [
        ("transition", "state", &data.transitions, ns),
        ("observation", "next state", &data.observation_model, nz),
    ] {
        for (a, m) in mats.iter().enumerate() {
            for (side, expected, found) in [("rows", ns, m.n_rows()), ("columns", cols, m.n_cols())]
            {
                if found != expected {
                    return Err(ModelError::SizeMismatch {
                        what: format!(
                            "{kind} matrix {side} for action {}",
                            data.actions.describe(a)
                        ),
                        expected,
                        found,
                    });
                }
            }
            m.check_structure()
                .map_err(|reason| ModelError::Structure {
                    what: format!("{kind} matrix for action {}", data.actions.describe(a)),
                    reason,
                })?;
            for (s, _, vals) in m.rows() {
                if let Some(&v) = vals.iter().find(|v| !v.is_finite() || **v < 0.0) {
                    return Err(ModelError::InvalidValue {
                        location: format!(
                            "{kind} row for action {}, {row_kind} {}",
                            data.actions.describe(a),
                            data.states.describe(s)
                        ),
                        value: v,
                    });
                }
                // `+ 0.0` turns the empty sum -0.0 into 0.
                let sum = vals.iter().sum::<f64>() + 0.0;
                if (sum - 1.0).abs() > tolerance {
                    return Err(ModelError::RowSum {
                        kind,
                        action: data.actions.describe(a),
                        row_kind,
                        row: data.states.describe(s),
                        sum,
                        tolerance,
                    });
                }
            }
        }
    }
    if let Some(i) = data.rewards.iter().position(|r| !r.is_finite()) {
        return Err(ModelError::InvalidValue {
            location: format!(
                "reward of state {}, action {}",
                data.states.describe(i / na),
                data.actions.describe(i % na)
            ),
            value: data.rewards[i],
        });
    }
    let b0 = &data.initial_belief;
    if b0.len() != ns {
        return Err(ModelError::SizeMismatch {
            what: "initial belief entries vs states".into(),
            expected: ns,
            found: b0.len(),
        });
    }
    if let Some(i) = b0.iter().position(|p| !p.is_finite() || *p < 0.0) {
        return Err(ModelError::InvalidValue {
            location: format!("the initial belief of state {}", data.states.describe(i)),
            value: b0[i],
        });
    }
    let sum: f64 = b0.iter().sum();
    if (sum - 1.0).abs() > tolerance {
        return Err(ModelError::InitialBeliefSum { sum, tolerance });
    }
    Ok(())
}

//! Controllers and belief collection (section 7: the sample beliefs that
//! E-PCA is fitted to).

use rand::RngCore;

use crate::{FilterError, GenerativeModel, filter};

/// Chooses an action from the current belief. Heuristics and compressed
/// policies both implement it, so they are interchangeable.
pub trait Controller<V> {
    /// The action to take given the visible part and the belief over the hidden part.
    fn act(&mut self, visible: &V, belief: &[f64], rng: &mut dyn RngCore) -> usize;

    /// Called when an episode starts (the problem was reset).
    fn reset(&mut self) {}
}

/// Beliefs gathered by [`collect_beliefs`]: an |S| × n matrix stored column
/// by column (column j is the belief at step j).
#[derive(Debug, Clone, PartialEq)]
pub struct BeliefSet {
    n_states: usize,
    data: Vec<f64>,
}

impl BeliefSet {
    /// An empty set of beliefs over `n_states` states.
    pub fn new(n_states: usize) -> Self {
        Self {
            n_states,
            data: Vec::new(),
        }
    }

    /// Appends one belief.
    pub fn push(&mut self, belief: &[f64]) {
        assert_eq!(belief.len(), self.n_states, "belief of the wrong length");
        self.data.extend_from_slice(belief);
    }

    /// |S|, the number of rows.
    pub fn n_states(&self) -> usize {
        self.n_states
    }

    /// n, the number of beliefs (columns).
    pub fn len(&self) -> usize {
        self.data.len().checked_div(self.n_states).unwrap_or(0)
    }

    /// Whether no belief has been collected.
    pub fn is_empty(&self) -> bool {
        self.data.is_empty()
    }

    /// Belief `j`.
    pub fn belief(&self, j: usize) -> &[f64] {
        &self.data[j * self.n_states..(j + 1) * self.n_states]
    }

    /// The column-major |S| × n data.
    pub fn as_column_major(&self) -> &[f64] {
        &self.data
    }
}

/// Runs `controller` on `model` for `n_steps` steps from the initial belief,
/// filtering exactly, and returns the belief at every step (the first is the
/// initial belief). Where the model resets, the episode restarts from the
/// initial belief and a fresh true state.
pub fn collect_beliefs<M: GenerativeModel>(
    model: &M,
    controller: &mut dyn Controller<M::Visible>,
    n_steps: usize,
    rng: &mut dyn RngCore,
) -> Result<BeliefSet, FilterError> {
    let mut set = BeliefSet::new(model.n_hidden());
    let (mut visible, mut hidden) = model.sample_initial(rng);
    let (_, mut belief) = model.initial();
    controller.reset();
    for _ in 0..n_steps {
        set.push(&belief);
        let action = controller.act(&visible, &belief, rng);
        let outcome = model.step(&visible, hidden, action, rng);
        if outcome.reset {
            (visible, hidden) = model.sample_initial(rng);
            belief = model.initial().1;
            controller.reset();
        } else {
            let (v, b) = filter::step(model, &visible, &belief, action, outcome.observation)?;
            visible = v;
            belief = b;
            hidden = outcome.hidden;
        }
    }
    Ok(set)
}

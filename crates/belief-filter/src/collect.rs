//! Controllers and belief collection (section 7: the sample beliefs that
//! E-PCA is fitted to).

use std::collections::HashSet;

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
    ///
    /// # Panics
    /// If `belief` is not of length [`BeliefSet::n_states`].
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

    /// The number of distinct beliefs (exact equality of every entry).
    pub fn distinct(&self) -> usize {
        let mut seen: HashSet<Vec<u64>> = HashSet::new();
        for j in 0..self.len() {
            seen.insert(self.belief(j).iter().map(|p| p.to_bits()).collect());
        }
        seen.len()
    }
}

/// When a collection episode ends and the problem restarts from b₀.
///
/// An episode always restarts at a reset of the model. It also restarts
/// after `horizon` steps (so that the sample keeps returning to the beliefs
/// near b₀, which matter most under discounting), and as soon as the true
/// hidden state enters an absorbing state (`absorbing[s]`): a state from
/// which no reward can ever be collected, whose later beliefs are all alike.
#[derive(Debug, Clone, PartialEq)]
pub struct CollectParams {
    /// Number of beliefs to collect (at least 1).
    pub samples: usize,
    /// Steps per episode at most (`None`: unlimited).
    pub horizon: Option<usize>,
    /// Per hidden state, whether entering it ends the episode (empty: none).
    pub absorbing: Vec<bool>,
}

impl CollectParams {
    /// `samples` beliefs, no horizon, no absorbing states.
    pub fn new(samples: usize) -> Self {
        Self {
            samples,
            horizon: None,
            absorbing: Vec::new(),
        }
    }

    /// Restarts episodes after `steps` steps.
    pub fn horizon(mut self, steps: usize) -> Self {
        self.horizon = Some(steps);
        self
    }

    /// Restarts episodes when the true state enters a state marked `true`.
    pub fn absorbing(mut self, absorbing: Vec<bool>) -> Self {
        self.absorbing = absorbing;
        self
    }

    /// Checks the parameters for a model with `n_hidden` hidden states.
    ///
    /// # Errors
    /// [`FilterError::InvalidParameter`] for no samples (`samples`), a zero
    /// horizon (`horizon`) or absorbing flags that are not one per hidden
    /// state (`absorbing`).
    pub fn check(self, n_hidden: usize) -> Result<Self, FilterError> {
        if self.samples == 0 {
            return Err(FilterError::InvalidParameter {
                name: "samples",
                reason: "at least one belief must be collected".into(),
            });
        }
        if self.horizon == Some(0) {
            return Err(FilterError::InvalidParameter {
                name: "horizon",
                reason: "an episode needs at least one step".into(),
            });
        }
        if !self.absorbing.is_empty() && self.absorbing.len() != n_hidden {
            return Err(FilterError::InvalidParameter {
                name: "absorbing",
                reason: format!(
                    "{} flags for a model with {n_hidden} hidden states",
                    self.absorbing.len()
                ),
            });
        }
        Ok(self)
    }
}

/// How a collection went: episodes and why they ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct CollectInfo {
    /// Episodes started (the first included).
    pub episodes: usize,
    /// Restarts at a reset of the model.
    pub resets: usize,
    /// Restarts because the episode reached the horizon.
    pub horizon_restarts: usize,
    /// Restarts because the true state entered an absorbing state.
    pub absorbing_restarts: usize,
}

/// Runs `controller` on `model` from the initial belief, filtering exactly,
/// until `params.samples` beliefs are collected (the first is the initial
/// belief), restarting episodes as [`CollectParams`] says.
///
/// # Errors
/// As [`CollectParams::check`], and the filter's errors on a step (such
/// as [`FilterError::ImpossibleObservation`] for a model whose simulation
/// and filter disagree).
pub fn collect_episodes<M: GenerativeModel>(
    model: &M,
    controller: &mut dyn Controller<M::Visible>,
    params: &CollectParams,
    rng: &mut dyn RngCore,
) -> Result<(BeliefSet, CollectInfo), FilterError> {
    let params = params.clone().check(model.n_hidden())?;
    let mut set = BeliefSet::new(model.n_hidden());
    let mut info = CollectInfo {
        episodes: 1,
        ..CollectInfo::default()
    };
    let (mut visible, mut hidden) = model.sample_initial(rng);
    let (_, mut belief) = model.initial();
    let mut episode_steps = 0;
    controller.reset();
    for _ in 0..params.samples {
        set.push(&belief);
        let action = controller.act(&visible, &belief, rng);
        let outcome = model.step(&visible, hidden, action, rng);
        episode_steps += 1;
        let restart = if outcome.reset {
            info.resets += 1;
            true
        } else if params.absorbing.get(outcome.hidden) == Some(&true) {
            info.absorbing_restarts += 1;
            true
        } else if params.horizon.is_some_and(|h| episode_steps >= h) {
            info.horizon_restarts += 1;
            true
        } else {
            false
        };
        if restart {
            (visible, hidden) = model.sample_initial(rng);
            belief = model.initial().1;
            controller.reset();
            episode_steps = 0;
            info.episodes += 1;
        } else {
            let (v, b) = filter::step(model, &visible, &belief, action, outcome.observation)?;
            visible = v;
            belief = b;
            hidden = outcome.hidden;
        }
    }
    Ok((set, info))
}

/// Runs `controller` on `model` for `n_steps` steps from the initial belief,
/// filtering exactly, and returns the belief at every step (the first is the
/// initial belief). Where the model resets, the episode restarts from the
/// initial belief and a fresh true state; episodes end nowhere else (see
/// [`collect_episodes`] for horizons and absorbing states).
///
/// # Errors
/// As [`collect_episodes`] (`n_steps = 0` is no error: an empty set).
pub fn collect_beliefs<M: GenerativeModel>(
    model: &M,
    controller: &mut dyn Controller<M::Visible>,
    n_steps: usize,
    rng: &mut dyn RngCore,
) -> Result<BeliefSet, FilterError> {
    if n_steps == 0 {
        return Ok(BeliefSet::new(model.n_hidden()));
    }
    Ok(collect_episodes(model, controller, &CollectParams::new(n_steps), rng)?.0)
}

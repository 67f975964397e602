//! The compressed belief space seen as a continuous MDP (Table 2, steps 2-3).

use belief_filter::{GenerativeModel, filter};
use epca::Compressor;
use fvi::{ActionModel, ContinuousMdp};

use crate::BeliefMdpError;

/// Below this, a reset probability is treated as zero; within this of one,
/// as one (the belief-wide test needs no per-state probing then).
const RESET_EPS: f64 = 1e-12;

/// How [`BeliefMdp`] represents a posterior.
#[derive(Debug, Clone, Copy)]
enum Posterior<'w> {
    /// Compressed, warm-started from these coordinates.
    Compressed(Option<&'w [f64]>),
    /// The exact belief.
    Exact,
}

/// One successor of a belief under an action.
#[derive(Debug, Clone, PartialEq)]
pub struct Successor<V> {
    /// Its probability: `p(z|b_a)` scaled by the probability of not
    /// resetting (eq. 36), or the reset probability itself.
    pub probability: f64,
    /// The observation that leads here; `None` for the reset successor.
    pub observation: Option<usize>,
    /// The visible part reached.
    pub visible: V,
    /// The compressed posterior b̃' (eq. 35, then eq. 26).
    pub coordinates: Vec<f64>,
}

/// Everything one action does to one belief, in compressed coordinates.
#[derive(Debug, Clone, PartialEq)]
pub struct BeliefTransition<V> {
    /// Eq. 32: `Σ_s R(s,a) b(s)`.
    pub reward: f64,
    /// Probability that the episode ends (a reset when γ = 1).
    pub terminal_probability: f64,
    /// The successors; their probabilities and `terminal_probability` sum to one.
    pub successors: Vec<Successor<V>>,
}

/// fvi's view of a transition of a model without a visible part: the
/// successors as (probability, compressed posterior).
impl From<BeliefTransition<()>> for ActionModel {
    fn from(t: BeliefTransition<()>) -> Self {
        ActionModel {
            reward: t.reward,
            successors: t
                .successors
                .into_iter()
                .map(|s| (s.probability, s.coordinates))
                .collect(),
            terminal_probability: t.terminal_probability,
        }
    }
}

/// The low-dimensional belief MDP of section 6: points are compressed
/// beliefs b̃, rewards are eq. 32 on the reconstruction, and transitions are
/// eq. 34-36 followed by compression.
///
/// **Resets.** A model step may restart the problem (Tiger's door, the toy's
/// declare-goal). With γ = 1 (the paper's setting) a reset ends the episode:
/// its probability becomes the [`ActionModel::terminal_probability`], worth
/// zero afterwards. With γ < 1 the problem goes on from the initial belief, so
/// the reset mass of a model that reports one leads to the compressed initial
/// belief b̃₀, whatever is observed; this is exactly what the simulator and
/// the evaluation do after such a reset. The non-resetting part of the belief
/// is filtered as usual. A tabular [`pomdp_model::Pomdp`] reports resets only
/// when γ = 1: with γ < 1 its reset rows are ordinary transitions to b₀
/// whose observation is filtered (see belief-filter's `GenerativeModel` impl).
///
/// **Visible part.** The filter's model may have a fully observed part
/// (`Visible`). [`BeliefMdp::transition`] handles any `Visible`; the
/// [`ContinuousMdp`] view, whose points are coordinate vectors only, exists
/// for `Visible = ()`. A model with a visible part (the people problem's
/// robot pose) would append an encoding of the pose to the coordinates and
/// decode it in `action_model`, or plan one belief MDP per visible value.
#[derive(Debug)]
pub struct BeliefMdp<'a, M: GenerativeModel, C> {
    model: &'a M,
    compressor: &'a C,
    initial_visible: M::Visible,
    initial_coordinates: Vec<f64>,
    absorbing: Vec<bool>,
    observation_floor: f64,
    /// Per action, whether it ends the episode from every state (empty: none).
    ending_actions: Vec<bool>,
}

impl<'a, M: GenerativeModel, C: Compressor> BeliefMdp<'a, M, C> {
    /// The belief MDP of `model` as seen through `compressor`, which must be
    /// fitted to distributions over the model's hidden states.
    ///
    /// # Errors
    /// [`BeliefMdpError::SizeMismatch`] when the compressor's distributions are not over the
    /// model's hidden states; the compressor's error on the initial belief.
    pub fn new(model: &'a M, compressor: &'a C) -> Result<Self, BeliefMdpError> {
        if compressor.dim() != model.n_hidden() {
            return Err(BeliefMdpError::SizeMismatch {
                what: "the compressor's distribution length vs the model's hidden states",
                expected: model.n_hidden(),
                found: compressor.dim(),
            });
        }
        let (initial_visible, b0) = model.initial();
        let mut mdp = Self {
            model,
            compressor,
            initial_visible,
            initial_coordinates: Vec::new(),
            absorbing: Vec::new(),
            observation_floor: 0.0,
            ending_actions: Vec::new(),
        };
        mdp.initial_coordinates = mdp.compress(&b0, None)?;
        Ok(mdp)
    }

    /// Marks hidden states as absorbing: a closed set of states where every
    /// reward is zero (see `absorbing_states`). Probability that enters
    /// them ends the episode ([`BeliefTransition::terminal_probability`]),
    /// which is exact: for a belief b' with mass α there,
    /// V*(b') = (1 − α) V*(b' restricted to the other states), since no
    /// action earns anything from the absorbed part. Without this, a
    /// compressed point mass on the absorbing state reconstructs to a belief
    /// that still holds reward, and the plan collects it again and again
    /// (RockSample's exit, Tag's tagged state).
    ///
    /// # Errors
    /// [`BeliefMdpError::SizeMismatch`] unless `absorbing` has one entry per hidden state.
    pub fn with_absorbing(mut self, absorbing: Vec<bool>) -> Result<Self, BeliefMdpError> {
        if !absorbing.is_empty() && absorbing.len() != self.model.n_hidden() {
            return Err(BeliefMdpError::SizeMismatch {
                what: "absorbing flags per hidden state",
                expected: self.model.n_hidden(),
                found: absorbing.len(),
            });
        }
        self.absorbing = absorbing;
        Ok(self)
    }

    /// Drops the observations whose probability `p(z|b_a)` is below
    /// `floor` times the total (default 0: none) and renormalises the rest,
    /// so a successor list holds at most 1/`floor` posteriors. A
    /// reconstructed belief (eq. 28) is positive on every state, so every
    /// observation has some probability and each would be projected; the
    /// dropped ones carry at most `floor · |Z|` of the mass in all. The most
    /// likely observation is always kept.
    ///
    /// # Errors
    /// [`BeliefMdpError::InvalidParameter`] unless 0 ≤ `floor` < 1.
    pub fn with_observation_floor(mut self, floor: f64) -> Result<Self, BeliefMdpError> {
        if !(0.0..1.0).contains(&floor) {
            return Err(BeliefMdpError::InvalidParameter {
                name: "observation_floor",
                reason: format!("must lie in [0, 1), got {floor}"),
            });
        }
        self.observation_floor = floor;
        Ok(self)
    }

    /// Makes each of `actions` end the episode from any belief: its
    /// transition is its reward (eq. 32) and terminal probability 1, no
    /// successor. For a problem whose trials stop at an action (a
    /// navigation goal declared), planned with γ < 1: a tabular model then
    /// reports no reset (the file's reset row goes on from b₀), and the
    /// plan would value a declaration by what follows it from b₀ rather
    /// than as the trial's end. Default: no such action.
    ///
    /// # Errors
    /// [`BeliefMdpError::ActionOutOfRange`] for an action the model lacks.
    pub fn with_ending_actions(mut self, actions: &[usize]) -> Result<Self, BeliefMdpError> {
        let n_actions = self.model.n_actions();
        let mut ending = vec![false; n_actions];
        for &a in actions {
            if a >= n_actions {
                return Err(BeliefMdpError::ActionOutOfRange {
                    action: a,
                    n_actions,
                });
            }
            ending[a] = true;
        }
        self.ending_actions = if actions.is_empty() {
            Vec::new()
        } else {
            ending
        };
        Ok(self)
    }

    /// The absorbing flags (empty: none).
    pub fn absorbing(&self) -> &[bool] {
        &self.absorbing
    }

    /// The model.
    pub fn model(&self) -> &'a M {
        self.model
    }

    /// The compressor.
    pub fn compressor(&self) -> &'a C {
        self.compressor
    }

    /// b̃₀, the compressed initial belief.
    pub fn initial_coordinates(&self) -> &[f64] {
        &self.initial_coordinates
    }

    /// Eq. 28: the belief that coordinates stand for.
    ///
    /// # Errors
    /// [`BeliefMdpError::Compression`] with the compressor's own error.
    pub fn reconstruct(&self, coordinates: &[f64]) -> Result<Vec<f64>, BeliefMdpError> {
        self.compressor
            .reconstruct(coordinates)
            .map_err(BeliefMdpError::compression)
    }

    /// Compresses a belief, warm-started from `warm_start` when given.
    /// Non-finite coordinates are an error.
    ///
    /// # Errors
    /// [`BeliefMdpError::Compression`] with the compressor's own error,
    /// [`BeliefMdpError::NonFiniteCoordinates`] for coordinates that are not finite.
    pub fn compress(
        &self,
        belief: &[f64],
        warm_start: Option<&[f64]>,
    ) -> Result<Vec<f64>, BeliefMdpError> {
        let x = self
            .compressor
            .project(belief, warm_start)
            .map_err(BeliefMdpError::compression)?;
        if x.iter().all(|v| v.is_finite()) {
            Ok(x)
        } else {
            Err(BeliefMdpError::NonFiniteCoordinates(x))
        }
    }

    /// What `action` does to the (full) belief `belief` with visible part
    /// `visible`: eq. 32 for the reward, eq. 34 to predict, eq. 36 for each
    /// `p(z|b_a)`, eq. 35 and compression for each observation of non-zero
    /// probability. Observations of probability zero (or below the smallest
    /// normal double, where normalising would overflow) are skipped, never
    /// divided by; the kept likelihoods are renormalised so that the row is a
    /// distribution to rounding. Projections are warm-started from
    /// `warm_start` (the parent's coordinates).
    ///
    /// # Errors
    /// [`BeliefMdpError::ActionOutOfRange`], [`BeliefMdpError::SizeMismatch`] for a belief of
    /// the wrong length, and the filter's or the compressor's errors.
    pub fn transition(
        &self,
        visible: &M::Visible,
        belief: &[f64],
        warm_start: Option<&[f64]>,
        action: usize,
    ) -> Result<BeliefTransition<M::Visible>, BeliefMdpError> {
        self.transition_as(visible, belief, Posterior::Compressed(warm_start), action)
    }

    /// [`BeliefMdp::transition`] without the compression: each successor's
    /// `coordinates` hold the exact posterior belief (eq. 35), and the reset
    /// successor holds b₀. For controllers whose averager measures distances
    /// between beliefs ([`crate::BeliefKnn`]).
    ///
    /// # Errors
    /// As [`BeliefMdp::transition`].
    pub fn exact_transition(
        &self,
        visible: &M::Visible,
        belief: &[f64],
        action: usize,
    ) -> Result<BeliefTransition<M::Visible>, BeliefMdpError> {
        self.transition_as(visible, belief, Posterior::Exact, action)
    }

    fn transition_as(
        &self,
        visible: &M::Visible,
        belief: &[f64],
        posterior: Posterior<'_>,
        action: usize,
    ) -> Result<BeliefTransition<M::Visible>, BeliefMdpError> {
        let model = self.model;
        if action >= model.n_actions() {
            return Err(BeliefMdpError::ActionOutOfRange {
                action,
                n_actions: model.n_actions(),
            });
        }
        if belief.len() != model.n_hidden() {
            return Err(BeliefMdpError::SizeMismatch {
                what: "belief entries vs the model's hidden states",
                expected: model.n_hidden(),
                found: belief.len(),
            });
        }
        let reward = model.expected_reward(visible, belief, action);
        if self.ending_actions.get(action).copied().unwrap_or(false) {
            return Ok(BeliefTransition {
                reward,
                terminal_probability: 1.0,
                successors: Vec::new(),
            });
        }
        let reset = model
            .reset_probability(visible, belief, action)
            .clamp(0.0, 1.0);
        let mut successors = Vec::new();
        let mut terminal_probability = 0.0;
        if reset < 1.0 - RESET_EPS {
            let staying = if reset <= RESET_EPS {
                belief.to_vec()
            } else {
                self.non_resetting_part(visible, belief, action)
            };
            let stay_mass = if reset <= RESET_EPS { 1.0 } else { 1.0 - reset };
            terminal_probability = self.filter_successors(
                visible,
                &staying,
                stay_mass,
                posterior,
                action,
                &mut successors,
            )?;
        }
        let nothing_left = successors.is_empty() && terminal_probability == 0.0;
        if reset > RESET_EPS || nothing_left {
            // All mass resets when nothing else is left (including rounding).
            let mass = if nothing_left { 1.0 } else { reset };
            if model.discount() >= 1.0 {
                terminal_probability += mass;
            } else {
                successors.push(Successor {
                    probability: mass,
                    observation: None,
                    visible: self.initial_visible.clone(),
                    coordinates: match posterior {
                        Posterior::Compressed(_) => self.initial_coordinates.clone(),
                        Posterior::Exact => model.initial().1,
                    },
                });
            }
        }
        Ok(BeliefTransition {
            reward,
            terminal_probability,
            successors,
        })
    }

    /// The belief restricted to the states where `action` does not reset,
    /// renormalised. The model tells reset probabilities only for whole
    /// beliefs, so each state of the support is probed with a point mass
    /// (O(support × |S|) for a tabular model; only mixed beliefs pay this).
    fn non_resetting_part(&self, visible: &M::Visible, belief: &[f64], action: usize) -> Vec<f64> {
        let mut unit = vec![0.0; belief.len()];
        let mut out = vec![0.0; belief.len()];
        for (s, &p) in belief.iter().enumerate() {
            if p > 0.0 {
                unit[s] = 1.0;
                if self.model.reset_probability(visible, &unit, action) < 0.5 {
                    out[s] = p;
                }
                unit[s] = 0.0;
            }
        }
        let total: f64 = out.iter().sum();
        out.iter_mut().for_each(|p| *p /= total);
        out
    }

    /// Eq. 34-36 on a belief that does not reset, each successor's
    /// probability scaled by `mass`. The predicted mass on absorbing states
    /// is taken out before the observations and returned (scaled by `mass`):
    /// it ends the episode.
    fn filter_successors(
        &self,
        visible: &M::Visible,
        belief: &[f64],
        mass: f64,
        posterior_as: Posterior<'_>,
        action: usize,
        out: &mut Vec<Successor<M::Visible>>,
    ) -> Result<f64, BeliefMdpError> {
        let model = self.model;
        let mut predicted = filter::predict(model, visible, belief, action)?;
        // A share of the predicted mass (rows of T may sum to 1 only to the
        // model's tolerance, so it is measured against the total).
        let absorbed: f64 = if self.absorbing.is_empty() {
            0.0
        } else {
            let total: f64 = predicted.iter().sum();
            predicted
                .iter()
                .zip(&self.absorbing)
                .filter(|(_, a)| **a)
                .map(|(p, _)| p)
                .sum::<f64>()
                / total
        };
        if absorbed >= 1.0 - RESET_EPS {
            return Ok(mass);
        }
        let (absorbed, mass) = if absorbed > RESET_EPS {
            for (p, _) in predicted
                .iter_mut()
                .zip(&self.absorbing)
                .filter(|(_, a)| **a)
            {
                *p = 0.0;
            }
            predicted.iter_mut().for_each(|p| *p /= 1.0 - absorbed);
            (mass * absorbed, mass * (1.0 - absorbed))
        } else {
            (0.0, mass)
        };
        let next_visible = model.next_visible(visible, action);
        let likelihoods =
            filter::observation_likelihoods(model, &next_visible, &predicted, action)?;
        let total: f64 = likelihoods
            .iter()
            .filter(|p| p.is_finite() && **p >= f64::MIN_POSITIVE)
            .sum();
        // The observation floor never drops the most likely observation.
        let floor = self.observation_floor * total;
        let most_likely = likelihoods
            .iter()
            .copied()
            .filter(|p| p.is_finite())
            .fold(0.0, f64::max);
        let first = out.len();
        let mut kept = 0.0;
        for (z, &p) in likelihoods.iter().enumerate() {
            // Subnormal likelihoods count as zero: normalising by them
            // overflows (1/p = ∞) and would turn the posterior into NaN.
            if !(p >= f64::MIN_POSITIVE && p.is_finite()) || (p < floor && p < most_likely) {
                continue;
            }
            let posterior = match filter::update(model, &next_visible, &predicted, action, z) {
                Ok(posterior) if posterior.iter().all(|q| q.is_finite()) => posterior,
                // p(z|b_a) > 0 but the numerator underflowed: as good as zero.
                Ok(_) | Err(belief_filter::FilterError::ImpossibleObservation { .. }) => continue,
                Err(e) => return Err(e.into()),
            };
            kept += p;
            out.push(Successor {
                probability: mass * p / total,
                observation: Some(z),
                visible: next_visible.clone(),
                coordinates: match posterior_as {
                    Posterior::Compressed(warm_start) => self.compress(&posterior, warm_start)?,
                    Posterior::Exact => posterior,
                },
            });
        }
        if kept < total {
            let scale = total / kept;
            out[first..].iter_mut().for_each(|s| s.probability *= scale);
        }
        if out.len() == first && absorbed > 0.0 {
            // Nothing observable survived rounding beside the absorbed part.
            return Ok(absorbed + mass);
        }
        Ok(absorbed)
    }
}

impl<M, C> ContinuousMdp for BeliefMdp<'_, M, C>
where
    M: GenerativeModel<Visible = ()>,
    C: Compressor,
{
    type Error = BeliefMdpError;

    fn dim(&self) -> usize {
        self.compressor.n_bases()
    }

    fn n_actions(&self) -> usize {
        self.model.n_actions()
    }

    /// Table 2, steps 2-3 for one point: reconstruct b from b̃ (eq. 28), then
    /// [`BeliefMdp::transition`] warm-started from b̃.
    fn action_model(&self, x: &[f64], action: usize) -> Result<ActionModel, BeliefMdpError> {
        let belief = self.reconstruct(x)?;
        Ok(self.transition(&(), &belief, Some(x), action)?.into())
    }
}

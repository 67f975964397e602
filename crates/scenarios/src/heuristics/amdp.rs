//! The augmented MDP (AMDP) of Roy & Thrun (1999): the belief summarised by
//! its most likely state and its discretised entropy, with an entropy
//! penalty on ending the episode, so that it "attempts to find the policy that
//! will result in the lowest-entropy belief in reaching the goal" (section 7).

use std::collections::{BTreeMap, HashSet, VecDeque};
use std::sync::Arc;

use belief_filter::{BeliefSet, Controller, GenerativeModel, filter};
use pomdp_model::Pomdp;
use rand::RngCore;

use fvi::{StopReason, TabularMdp, TabularRow, ViParams, value_iteration};

use crate::ScenarioError;
use crate::mdp::{MdpSolution, ValueIteration, argmax};

/// H(b) = −Σ b ln b, in nats.
pub fn entropy(belief: &[f64]) -> f64 {
    -belief
        .iter()
        .filter(|&&p| p > 0.0)
        .map(|&p| p * p.ln())
        .sum::<f64>()
}

/// How the augmented MDP is discretised and solved.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AmdpParams {
    /// Entropy bins, equal width over [0, ln |S|].
    pub entropy_bins: usize,
    /// λ of the entropy term: reward units per nat of belief entropy H(b)
    /// charged on the probability that the action ends the episode (at
    /// the goal, for the toy's declare_goal). Zero gives the plain
    /// belief-averaged reward of eq. 32.
    pub entropy_weight: f64,
    /// Value iteration limits on the augmented MDP.
    pub value_iteration: ValueIteration,
}

/// The solved augmented MDP: augmented state `s̄·bins + h̄` for most likely
/// state s̄ = argmax b and entropy bin h̄.
///
/// Its model is estimated from sampled beliefs, as Roy & Thrun build theirs
/// from beliefs that carry each statistic: for every sample b and action a
/// the exact filter gives, for every observation z with p(z|b_a) > 0, the
/// posterior's augmented state, which receives probability p(z|b_a) (eq. 36);
/// the reward is Σ_s R(s,a) b(s) (eq. 32); a reset ends the episode. Each
/// augmented state's model is the average over the samples that fall in it.
/// Posteriors that land in an augmented state no sample covers are added to
/// the samples, so every reachable augmented state has a model.
#[derive(Debug, Clone)]
pub struct Amdp {
    n_actions: usize,
    bins: usize,
    max_entropy: f64,
    /// Q(x, a) at `x * |A| + a`; only meaningful where `covered[x]`.
    q: Vec<f64>,
    covered: Vec<bool>,
    mdp: Arc<MdpSolution>,
}

/// Per action, the expected reward and the successor probabilities of one
/// augmented state; `None` where no sample fell.
type AugmentedModel = Option<Vec<(f64, Vec<(usize, f64)>)>>;

/// The averaged model of one (augmented state, action): reward, successor
/// probabilities (the rest of the mass ends the episode).
#[derive(Debug, Clone, Default)]
struct Accumulated {
    reward: f64,
    successors: BTreeMap<usize, f64>,
}

impl Amdp {
    /// Estimates the augmented model from `samples` and solves it by value
    /// iteration. `mdp` is the fully observed solution, used for beliefs whose
    /// augmented state no sample reached.
    pub fn build(
        pomdp: &Pomdp,
        samples: &BeliefSet,
        mdp: Arc<MdpSolution>,
        params: AmdpParams,
    ) -> Result<Self, ScenarioError> {
        if params.entropy_bins == 0 {
            return Err(ScenarioError::Config(
                "the AMDP needs at least one entropy bin".to_string(),
            ));
        }
        if !(params.entropy_weight.is_finite() && params.entropy_weight >= 0.0) {
            return Err(ScenarioError::Config(format!(
                "the AMDP's entropy weight {} must be a finite number >= 0",
                params.entropy_weight
            )));
        }
        if samples.is_empty() || samples.n_states() != pomdp.n_states() {
            return Err(ScenarioError::Config(format!(
                "the AMDP needs sample beliefs over the model's {} states (got {} beliefs over {})",
                pomdp.n_states(),
                samples.len(),
                samples.n_states()
            )));
        }
        let na = pomdp.n_actions();
        let n_aug = pomdp.n_states() * params.entropy_bins;
        let mut amdp = Self {
            n_actions: na,
            bins: params.entropy_bins,
            max_entropy: (pomdp.n_states() as f64).ln().max(f64::MIN_POSITIVE),
            q: vec![0.0; n_aug * na],
            covered: vec![false; n_aug],
            mdp,
        };
        let mut sums: Vec<Accumulated> = vec![Accumulated::default(); n_aug * na];
        let mut counts = vec![0usize; n_aug];
        let mut queue: VecDeque<Vec<f64>> = (0..samples.len())
            .map(|j| samples.belief(j).to_vec())
            .collect();
        let mut seen: HashSet<usize> = queue.iter().map(|b| amdp.augmented_state(b)).collect();
        while let Some(belief) = queue.pop_front() {
            let x = amdp.augmented_state(&belief);
            counts[x] += 1;
            for a in 0..na {
                let slot = &mut sums[x * na + a];
                let reset = pomdp.reset_probability(&(), &belief, a).clamp(0.0, 1.0);
                slot.reward += pomdp.expected_reward(&(), &belief, a)
                    - params.entropy_weight * reset * entropy(&belief);
                let stay = 1.0 - reset;
                if stay <= 0.0 {
                    continue;
                }
                let predicted = filter::predict(pomdp, &(), &belief, a)?;
                let likelihoods = filter::observation_likelihoods(pomdp, &(), &predicted, a)?;
                for (z, &pz) in likelihoods.iter().enumerate().filter(|&(_, &p)| p > 0.0) {
                    let posterior = filter::update(pomdp, &(), &predicted, a, z)?;
                    let y = amdp.augmented_state(&posterior);
                    *slot.successors.entry(y).or_insert(0.0) += stay * pz;
                    if seen.insert(y) {
                        queue.push_back(posterior);
                    }
                }
            }
        }
        let models: Vec<AugmentedModel> = (0..n_aug)
            .map(|x| {
                (counts[x] > 0).then(|| {
                    let c = counts[x] as f64;
                    (0..na)
                        .map(|a| {
                            let s = &sums[x * na + a];
                            let succ = s.successors.iter().map(|(&y, &p)| (y, p / c)).collect();
                            (s.reward / c, succ)
                        })
                        .collect()
                })
            })
            .collect();
        amdp.covered = counts.iter().map(|&c| c > 0).collect();
        amdp.solve(&models, pomdp.discount(), params.value_iteration)?;
        Ok(amdp)
    }

    /// Solves the augmented model with fvi's value iteration: one tabular
    /// row per (augmented state, action); augmented states no sample
    /// reached get rows that end the episode at once (nothing leads there,
    /// since every posterior's state was sampled).
    fn solve(
        &mut self,
        models: &[AugmentedModel],
        gamma: f64,
        limits: ValueIteration,
    ) -> Result<(), ScenarioError> {
        let na = self.n_actions;
        let mut rows = Vec::with_capacity(models.len() * na);
        for model in models {
            match model {
                Some(actions) => rows.extend(actions.iter().map(|(reward, succ)| {
                    let moving: f64 = succ.iter().map(|&(_, p)| p).sum();
                    TabularRow {
                        reward: *reward,
                        transitions: succ.clone(),
                        terminal_probability: (1.0 - moving).max(0.0),
                    }
                })),
                None => rows.extend((0..na).map(|_| TabularRow {
                    terminal_probability: 1.0,
                    ..TabularRow::default()
                })),
            }
        }
        let tabular = TabularMdp::new(models.len(), na, rows)?;
        let params = ViParams::new(gamma)
            .tolerance(limits.tolerance)
            .max_iterations(limits.max_iterations);
        let solution = value_iteration(&tabular, &params)?;
        if solution.info.stop != StopReason::Converged {
            return Err(ScenarioError::AmdpNotSolved {
                info: solution.info,
            });
        }
        self.q = tabular.q_values(gamma, &solution.values)?;
        Ok(())
    }

    /// The augmented state `argmax b · bins + entropy bin`.
    pub fn augmented_state(&self, belief: &[f64]) -> usize {
        argmax(belief) * self.bins + self.entropy_bin(belief)
    }

    /// The entropy bin of a belief.
    pub fn entropy_bin(&self, belief: &[f64]) -> usize {
        let h = entropy(belief) / self.max_entropy;
        ((h * self.bins as f64) as usize).min(self.bins - 1)
    }

    /// Number of augmented states the samples reached.
    pub fn n_covered(&self) -> usize {
        self.covered.iter().filter(|&&c| c).count()
    }

    /// The greedy action for a belief: the AMDP's choice at its augmented
    /// state; where no sample reached that state, the nearest covered entropy
    /// bin of the same most likely state; failing that, the MDP action.
    pub fn action(&self, belief: &[f64]) -> usize {
        let s = argmax(belief);
        let h = self.entropy_bin(belief);
        let nearest = (0..self.bins)
            .filter(|&b| self.covered[s * self.bins + b])
            .min_by_key(|&b| b.abs_diff(h));
        match nearest {
            Some(b) => {
                let x = s * self.bins + b;
                argmax(&self.q[x * self.n_actions..(x + 1) * self.n_actions])
            }
            None => self.mdp.action(s),
        }
    }
}

/// Acts greedily on a solved [`Amdp`].
#[derive(Debug, Clone)]
pub struct AmdpController {
    amdp: Arc<Amdp>,
}

impl AmdpController {
    /// The controller for a solved augmented MDP.
    pub fn new(amdp: Arc<Amdp>) -> Self {
        Self { amdp }
    }
}

impl Controller<()> for AmdpController {
    fn act(&mut self, _: &(), belief: &[f64], _: &mut dyn RngCore) -> usize {
        self.amdp.action(belief)
    }
}

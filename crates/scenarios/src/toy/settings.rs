//! The settings of the toy experiments (Figures 8-11 and 15), read from the
//! same TOML file as the two problem instances (`fixtures/toy.toml`).

use serde::{Deserialize, Serialize};

use crate::{ScenarioError, ToyConfig};

/// How sample beliefs are gathered (section 3): the exploration controller
/// run for `beliefs` steps.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CollectionSettings {
    /// Number of beliefs (the paper: 500).
    pub beliefs: usize,
    /// Probability of an exploration action (left, right or sense_corridor,
    /// uniformly) instead of the MDP action of the most likely state.
    pub explore_probability: f64,
}

/// How E-PCA is fitted (Table 1).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EpcaSettings {
    /// Sweep budget of one fit (the paper stopped "before it fully converged").
    pub max_iterations: usize,
    /// Relative change of the penalised objective that counts as converged.
    pub tolerance: f64,
    /// Random restarts; the lowest penalised objective is kept.
    pub restarts: usize,
    /// Whether the fit with l bases starts (its first start) from the fit
    /// with l − 1 (bases 1..=max of the compression experiment, fitted in
    /// order), so the error table does not rise where a cold start stalls.
    #[serde(default)]
    pub warm_start: bool,
}

/// The compression experiment (Figures 8-11) on the large instance.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CompressionSettings {
    /// The problem (the paper: N = 100, 200 states).
    pub model: ToyConfig,
    /// How the beliefs are gathered.
    pub collection: CollectionSettings,
    /// Bases 1..=max_bases are fitted for PCA and for E-PCA (the paper: 15).
    pub max_bases: usize,
    /// E-PCA fitting.
    pub epca: EpcaSettings,
}

/// Where the support points B̃* of the belief MDP come from (eq. 29).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Support {
    /// A regular grid over the bounding box of the compressed training
    /// beliefs, multilinear weights (the paper's Figure 15).
    Grid,
    /// The compressed training beliefs with 1-nearest-neighbour weights (the
    /// paper's variable-resolution scheme of section 7).
    Training,
    /// Both, 1-nearest-neighbour.
    Both,
}

/// The policy experiment (Figure 15) on the small instance.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PolicySettings {
    /// The problem (the paper: 40 states, a larger goal region).
    pub model: ToyConfig,
    /// How the training beliefs are gathered.
    pub collection: CollectionSettings,
    /// The numbers of bases planned with, for E-PCA and PCA.
    pub bases: Vec<usize>,
    /// E-PCA fitting.
    pub epca: EpcaSettings,
    /// The support points of the belief MDP of `policy.csv`.
    pub support: Support,
    /// At most this many nodes in a regular grid over the compressed beliefs
    /// (and at most this many training points).
    pub grid_points: usize,
    /// Bases at which E-PCA is also planned on a regular grid, for
    /// `policy-grid.csv` (empty: none).
    pub grid_comparison_bases: Vec<usize>,
    /// Trials per controller (the paper: 10,000).
    pub trials: usize,
    /// Trials, on their own seed, on which the best number of bases of each
    /// compressed method is chosen (so the reported trials do not choose it).
    pub selection_trials: usize,
    /// Steps per trial at most (a trial ends at declare_goal).
    pub horizon: usize,
    /// Entropy bins of the AMDP.
    pub amdp_entropy_bins: usize,
    /// λ of the AMDP's entropy term, reward per nat of H(b) on ending the
    /// episode (docs/toy.md).
    pub amdp_entropy_weight: f64,
    /// κ of the entropy heuristic: above this normalised entropy
    /// H(b)/ln|S| it minimises the expected posterior entropy.
    pub entropy_threshold: f64,
    /// Beliefs sampled (with the collection controller) to build the AMDP model.
    pub amdp_samples: usize,
}

/// The point-based baseline (Perseus, crate `pbvi`) on both instances, and
/// E-PCA planned on the large instance to compare with it at equal
/// planning time (issue 15).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BaselineSettings {
    /// Perseus iteration budget on the policy instance.
    pub max_iterations: usize,
    /// Steps of random exploration that collect Perseus's belief set.
    pub belief_steps: usize,
    /// Wall-clock cap (seconds) of Perseus on the policy instance; reaching
    /// it makes the result depend on the machine (the report says so).
    pub time_limit: f64,
    /// Bases of the E-PCA model (from the compression experiment) planned
    /// on the large instance.
    pub large_bases: usize,
    /// Trials of the large-instance comparison (their own seed).
    pub large_trials: usize,
    /// Caps on the training support points at which E-PCA's paper's
    /// controller (best bases) is also planned, scored on the selection
    /// trials: where the loss against the baseline lies (empty: none).
    pub support_sizes: Vec<usize>,
}

/// `sense_reward` was chosen after a first run (docs/toy.md): the main
/// policy rows are also measured with this alternative value.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensitivitySettings {
    /// The alternative `[policy.model] sense_reward`.
    pub sense_reward: f64,
    /// Trials per controller (their own seed).
    pub trials: usize,
}

/// What `--quick` changes: the same code path at CI size.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct QuickSettings {
    /// Beliefs of the compression experiment.
    pub compression_beliefs: usize,
    /// Largest number of bases of the compression experiment.
    pub max_bases: usize,
    /// E-PCA sweep budget (both experiments).
    pub epca_iterations: usize,
    /// Bases of the policy experiment.
    pub policy_bases: Vec<usize>,
    /// Grid nodes (and training points) of the policy experiment.
    pub grid_points: usize,
    /// Bases of the regular-grid comparison.
    pub grid_comparison_bases: Vec<usize>,
    /// Trials per controller.
    pub trials: usize,
    /// Selection trials per compressed controller.
    pub selection_trials: usize,
    /// Beliefs sampled for the AMDP model.
    pub amdp_samples: usize,
    /// Perseus iterations on the policy instance.
    pub baseline_iterations: usize,
    /// Trials of the large-instance comparison.
    pub large_trials: usize,
    /// Support-size caps of the loss measurement.
    pub support_sizes: Vec<usize>,
    /// Trials per controller of the sensitivity table.
    pub sensitivity_trials: usize,
}

/// Everything `cargo xtask reproduce toy` reads.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ToyExperiment {
    /// Figures 8-11.
    pub compression: CompressionSettings,
    /// Figure 15.
    pub policy: PolicySettings,
    /// The Perseus baseline.
    pub baseline: BaselineSettings,
    /// The `sense_reward` sensitivity table.
    pub sensitivity: SensitivitySettings,
    /// The `--quick` overrides.
    pub quick: QuickSettings,
}

impl ToyExperiment {
    /// Parses and checks the experiment settings from TOML text.
    pub fn from_toml(text: &str) -> Result<Self, ScenarioError> {
        crate::parse_checked(text, Self::check)
    }

    /// The settings with the `[quick]` overrides applied.
    pub fn quick(&self) -> Self {
        let mut s = self.clone();
        let q = &self.quick;
        s.compression.collection.beliefs = q.compression_beliefs;
        s.compression.max_bases = q.max_bases;
        s.compression.epca.max_iterations = q.epca_iterations;
        s.policy.epca.max_iterations = q.epca_iterations;
        s.policy.bases = q.policy_bases.clone();
        s.policy.grid_points = q.grid_points;
        s.policy.grid_comparison_bases = q.grid_comparison_bases.clone();
        s.policy.trials = q.trials;
        s.policy.selection_trials = q.selection_trials;
        s.policy.amdp_samples = q.amdp_samples;
        s.baseline.max_iterations = q.baseline_iterations;
        s.baseline.large_trials = q.large_trials;
        s.baseline.support_sizes = q.support_sizes.clone();
        s.sensitivity.trials = q.sensitivity_trials;
        s
    }

    /// The policy instance with the alternative `sense_reward`.
    pub fn sensitivity_model(&self) -> ToyConfig {
        ToyConfig {
            sense_reward: self.sensitivity.sense_reward,
            ..self.policy.model.clone()
        }
    }

    /// Checks every rule; the error names the value to change.
    pub fn check(&self) -> Result<(), ScenarioError> {
        let bad = |msg: String| Err(ScenarioError::Config(msg));
        self.compression.model.check()?;
        self.policy.model.check()?;
        for (name, c) in [
            ("compression", &self.compression.collection),
            ("policy", &self.policy.collection),
        ] {
            if c.beliefs < 2 {
                return bad(format!(
                    "[{name}.collection] beliefs = {} must be at least 2",
                    c.beliefs
                ));
            }
            crate::check_probability(
                &format!("[{name}.collection] explore_probability"),
                c.explore_probability,
            )?;
        }
        for (name, e) in [
            ("compression", &self.compression.epca),
            ("policy", &self.policy.epca),
        ] {
            if e.max_iterations == 0 || e.restarts == 0 {
                return bad(format!(
                    "[{name}.epca] max_iterations and restarts must be at least 1"
                ));
            }
            if !(e.tolerance.is_finite() && e.tolerance >= 0.0) {
                return bad(format!(
                    "[{name}.epca] tolerance = {} must be >= 0",
                    e.tolerance
                ));
            }
        }
        let states = 2 * self.compression.model.positions;
        for (name, max, beliefs) in [
            (
                "[compression] max_bases",
                self.compression.max_bases,
                self.compression.collection.beliefs,
            ),
            (
                "[quick] max_bases",
                self.quick.max_bases,
                self.quick.compression_beliefs,
            ),
        ] {
            if max == 0 || max > states.min(beliefs) {
                return bad(format!(
                    "{name} = {max} must lie in 1..={} (no more bases than states or beliefs)",
                    states.min(beliefs)
                ));
            }
        }
        let p = &self.policy;
        let policy_states = 2 * p.model.positions;
        for (name, bases, may_be_empty) in [
            ("[policy] bases", &p.bases, false),
            ("[quick] policy_bases", &self.quick.policy_bases, false),
            (
                "[policy] grid_comparison_bases",
                &p.grid_comparison_bases,
                true,
            ),
            (
                "[quick] grid_comparison_bases",
                &self.quick.grid_comparison_bases,
                true,
            ),
        ] {
            if (bases.is_empty() && !may_be_empty)
                || bases.iter().any(|&l| l == 0 || l > policy_states)
            {
                return bad(format!(
                    "{name} = {bases:?} must be a list of numbers in 1..={policy_states}"
                ));
            }
        }
        if p.trials < 2
            || self.quick.trials < 2
            || p.selection_trials < 2
            || self.quick.selection_trials < 2
        {
            return bad("trials must be at least 2 (a confidence interval needs two)".into());
        }
        if p.horizon == 0 || p.grid_points == 0 || self.quick.grid_points == 0 {
            return bad("[policy] horizon and grid_points must be at least 1".into());
        }
        if p.amdp_entropy_bins == 0 || p.amdp_samples == 0 || self.quick.amdp_samples == 0 {
            return bad("[policy] amdp_entropy_bins and amdp_samples must be at least 1".into());
        }
        if !(p.amdp_entropy_weight.is_finite() && p.amdp_entropy_weight >= 0.0) {
            return bad(format!(
                "[policy] amdp_entropy_weight = {} must be a finite number >= 0",
                p.amdp_entropy_weight
            ));
        }
        crate::check_probability("[policy] entropy_threshold", p.entropy_threshold)?;
        if self.quick.compression_beliefs < 2 || self.quick.epca_iterations == 0 {
            return bad("[quick] compression_beliefs must be >= 2 and epca_iterations >= 1".into());
        }
        self.check_baseline()
    }

    fn check_baseline(&self) -> Result<(), ScenarioError> {
        let bad = |msg: String| Err(ScenarioError::Config(msg));
        let b = &self.baseline;
        let q = &self.quick;
        if b.max_iterations == 0 || q.baseline_iterations == 0 || b.belief_steps == 0 {
            return bad(
                "[baseline] max_iterations, belief_steps and [quick] baseline_iterations must be at least 1"
                    .into(),
            );
        }
        if !(b.time_limit.is_finite() && b.time_limit > 0.0) {
            return bad(format!(
                "[baseline] time_limit = {} must be a finite number of seconds > 0",
                b.time_limit
            ));
        }
        let max = self.compression.max_bases.min(q.max_bases);
        if b.large_bases == 0 || b.large_bases > max {
            return bad(format!(
                "[baseline] large_bases = {} must lie in 1..={max} (bases fitted by the compression experiment, --quick included)",
                b.large_bases
            ));
        }
        if b.large_trials < 2
            || q.large_trials < 2
            || self.sensitivity.trials < 2
            || q.sensitivity_trials < 2
        {
            return bad(
                "[baseline] large_trials and [sensitivity] trials (and their [quick] values) must be at least 2"
                    .into(),
            );
        }
        if b.support_sizes
            .iter()
            .chain(&q.support_sizes)
            .any(|&n| n == 0)
        {
            return bad("[baseline] support_sizes (and [quick]) must be at least 1 each".into());
        }
        if self.sensitivity.sense_reward == self.policy.model.sense_reward {
            return bad(format!(
                "[sensitivity] sense_reward = {} is the main value: give the alternative",
                self.sensitivity.sense_reward
            ));
        }
        self.sensitivity_model()
            .check()
            .map_err(|e| ScenarioError::Config(format!("[sensitivity] sense_reward: {e}")))?;
        Ok(())
    }
}

//! The settings of `cargo xtask reproduce people`, read from
//! `fixtures/people.toml` (the problem in `[problem]`).

use serde::{Deserialize, Serialize};

use crate::ScenarioError;
use crate::maps::ResampleParams;
use crate::toy::EpcaSettings;

use super::PeopleConfig;

/// Everything `cargo xtask reproduce people` runs with.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PeopleExperiment {
    /// The problem.
    pub problem: PeopleConfig,
    /// The sample beliefs.
    pub beliefs: BeliefSettings,
    /// PCA and E-PCA.
    pub compression: CompressionSettings,
    /// Planning and evaluation.
    pub policy: PolicySettings,
    /// Figure 23's timings.
    pub fit_time: FitTimeSettings,
    /// What `--quick` changes.
    pub quick: QuickSettings,
}

/// How the sample beliefs are collected.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BeliefSettings {
    /// Number of beliefs (the paper: 500).
    pub samples: usize,
    /// Steps per collection episode at most.
    pub horizon: usize,
    /// Probability of a random move of the semi-random collector.
    pub explore_probability: f64,
}

/// The compression experiment and the compressors of the controllers.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CompressionSettings {
    /// `compression.csv` holds PCA for these numbers of bases.
    pub pca_bases: Vec<usize>,
    /// ... and E-PCA for these.
    pub epca_bases: Vec<usize>,
    /// The E-PCA controller's bases (the paper: 6).
    pub epca_controller_bases: usize,
    /// The PCA controller's bases (the paper: 40).
    pub pca_controller_bases: usize,
    /// E-PCA fitting.
    pub epca: EpcaSettings,
}

/// Planning and evaluation of the controllers of Figure 22.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PolicySettings {
    /// Value-iteration backups (the finite-horizon value, see [`super::plan_on_support`]).
    pub backups: usize,
    /// Seeded trials per controller.
    pub trials: usize,
    /// Steps per trial at most.
    pub horizon: usize,
    /// Closest's threshold, as a share of the uniform probability 1 / n_cells.
    pub closest_min_ratio: f64,
    /// The refinement of the Refined E-PCA controller (section 7), by
    /// transition disagreement ([`super::refine_exact`]); its seed is
    /// derived from the run's.
    pub refine: super::ExactRefineSettings,
    /// The search paths whose beliefs, at the pose each was seen at, are
    /// the support of the compressed controllers ([`super::exact_seen_support`]).
    pub search: super::SearchSettings,
    /// Steps of exact lookahead of the compressed controllers that keep
    /// exact beliefs (`pca`, `epca`, `refined epca`;
    /// [`super::ExactLookahead::with_depth`]); 1: the one-step rule.
    #[serde(default = "one")]
    pub lookahead: usize,
}

fn one() -> usize {
    1
}

/// Figure 23: fit times on coarser discretisations of the same beliefs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FitTimeSettings {
    /// Block sides k: the beliefs, laid on the whole person grid (every
    /// cell, walls included, as the paper's 20,230), summed over k × k blocks.
    pub blocks: Vec<usize>,
    /// Bases fitted at every discretisation, per method.
    pub epca_bases: usize,
    /// PCA bases.
    pub pca_bases: usize,
}

/// The `--quick` overrides (CI size).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct QuickSettings {
    /// A coarser person grid.
    pub person_cells: ResampleParams,
    /// Fewer beliefs.
    pub samples: usize,
    /// Fewer E-PCA sweeps.
    pub epca_iterations: usize,
    /// PCA bases of `compression.csv` and of the PCA controller.
    pub pca_bases: Vec<usize>,
    /// Fewer trials.
    pub trials: usize,
    /// Shorter trials.
    pub horizon: usize,
    /// Fewer discretisations.
    pub fit_blocks: Vec<usize>,
    /// Fewer search paths per collector.
    pub search_episodes: usize,
}

impl PeopleExperiment {
    /// Parses and checks the settings.
    ///
    /// # Errors
    /// [`ScenarioError::Parse`] or [`ScenarioError::Config`] naming the value.
    pub fn from_toml(text: &str) -> Result<Self, ScenarioError> {
        let s: Self = toml::from_str(text).map_err(|e| ScenarioError::Parse(e.to_string()))?;
        s.check()?;
        Ok(s)
    }

    /// Checks every value.
    ///
    /// # Errors
    /// [`ScenarioError::Config`] naming the value.
    pub fn check(&self) -> Result<(), ScenarioError> {
        self.problem.check()?;
        let bad = |m: String| Err(ScenarioError::Config(m));
        let b = &self.beliefs;
        if b.samples < 2 || b.horizon == 0 || !(0.0..=1.0).contains(&b.explore_probability) {
            return bad(format!(
                "beliefs: samples = {} (at least 2), horizon = {} (at least 1), \
                 explore_probability = {} (in [0, 1])",
                b.samples, b.horizon, b.explore_probability
            ));
        }
        let c = &self.compression;
        if c.epca_controller_bases == 0
            || c.pca_controller_bases == 0
            || c.pca_bases.contains(&0)
            || c.epca_bases.contains(&0)
        {
            return bad("compression: every number of bases must be at least 1".into());
        }
        let p = &self.policy;
        if p.backups == 0 || p.trials < 2 || p.horizon == 0 {
            return bad(format!(
                "policy: backups = {}, trials = {} (at least 2), horizon = {} must be positive",
                p.backups, p.trials, p.horizon
            ));
        }
        if !(1..=6).contains(&p.lookahead) {
            return bad(format!(
                "policy.lookahead = {} must lie in 1..=6 (the cost grows as 3^lookahead per step)",
                p.lookahead
            ));
        }
        if !(p.closest_min_ratio > 0.0 && p.closest_min_ratio.is_finite()) {
            return bad(format!(
                "policy.closest_min_ratio = {} must be a positive number",
                p.closest_min_ratio
            ));
        }
        let f = &p.refine;
        if f.episodes == 0
            || f.horizon == 0
            || f.min_visits == 0
            || !(0.0..=1.0).contains(&f.explore_probability)
            || f.threshold.is_nan()
            || f.threshold < 0.0
        {
            return bad(format!(
                "policy.refine: {f:?}: episodes, horizon and min_visits must be \
                 positive, explore_probability in [0, 1], threshold non-negative"
            ));
        }
        let r = &p.search;
        if r.episodes == 0
            || r.horizon == 0
            || r.per_pose == 0
            || !(0.0..=1.0).contains(&r.explore_probability)
        {
            return bad(format!(
                "policy.search: episodes = {}, horizon = {}, per_pose = {} (each at least 1), \
                 explore_probability = {} (in [0, 1])",
                r.episodes, r.horizon, r.per_pose, r.explore_probability
            ));
        }
        if self.fit_time.blocks.is_empty() || self.fit_time.blocks.contains(&0) {
            return bad("fit_time.blocks must list block sides of at least 1".into());
        }
        Ok(())
    }

    /// The settings with the `[quick]` overrides applied.
    pub fn quick(&self) -> Self {
        let mut s = self.clone();
        let q = &self.quick;
        s.problem.person_cells = q.person_cells;
        s.beliefs.samples = q.samples;
        s.compression.epca.max_iterations = q.epca_iterations;
        s.compression.pca_bases.clone_from(&q.pca_bases);
        s.compression.pca_controller_bases = q.pca_bases.iter().copied().max().unwrap_or(1);
        s.policy.trials = q.trials;
        s.policy.horizon = q.horizon;
        s.policy.backups = s.policy.backups.min(q.horizon);
        s.policy.refine.horizon = s.policy.refine.horizon.min(q.horizon);
        s.fit_time.blocks.clone_from(&q.fit_blocks);
        s.policy.search.episodes = q.search_episodes;
        s.policy.search.horizon = s.policy.search.horizon.min(q.horizon);
        s.fit_time.pca_bases = s.fit_time.pca_bases.min(s.compression.pca_controller_bases);
        s
    }
}

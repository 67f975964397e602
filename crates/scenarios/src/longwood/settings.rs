//! The settings of the Longwood experiments (Figures 2, 4, 13, 18), read
//! from `fixtures/longwood.toml`.

use serde::{Deserialize, Serialize};

use crate::ScenarioError;
use crate::nav::{GridNavConfig, HeadedConfig};
use crate::toy::EpcaSettings;
use crate::wean::WeanCompression;

/// The policy experiment of Figures 2 and 18.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LongwoodPolicy {
    /// Training beliefs for the compressions, support points and the AMDP.
    pub beliefs: usize,
    /// P(a random motion instead of the ML-MDP action) while collecting them.
    pub explore_probability: f64,
    /// Bases of the E-PCA controllers (the paper: 6).
    pub bases: usize,
    /// At most this many support points.
    pub grid_points: usize,
    /// Trials per controller.
    pub trials: usize,
    /// Trials of the Table-2 controller: the first this many of the same trials.
    pub table2_trials: usize,
    /// Steps per trial at most (a trial ends at `at_goal`).
    pub horizon: usize,
    /// Entropy bins of the AMDP.
    pub amdp_entropy_bins: usize,
    /// λ of the AMDP's entropy penalty on ending the episode.
    pub amdp_entropy_weight: f64,
    /// κ of the entropy heuristic (normalised entropy above which it senses).
    pub entropy_threshold: f64,
    /// E-PCA fitting.
    pub epca: EpcaSettings,
}

/// What `--quick` changes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LongwoodQuick {
    /// Cell side (m) of the headed problem (a coarser grid: fewer states).
    pub headed_resolution: f64,
    /// Beliefs of Figure 13.
    pub compression_beliefs: usize,
    /// Largest number of bases of Figure 13.
    pub max_bases: usize,
    /// E-PCA sweeps (both experiments).
    pub epca_iterations: usize,
    /// Training beliefs of the policy experiment.
    pub policy_beliefs: usize,
    /// Support points.
    pub grid_points: usize,
    /// Trials per controller.
    pub trials: usize,
    /// Trials of the Table-2 controller.
    pub table2_trials: usize,
    /// Steps per trial at most.
    pub horizon: usize,
}

/// Everything `cargo xtask reproduce longwood` reads.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LongwoodExperiment {
    /// The 107 × 75 model of Figure 13 (cells, no heading).
    pub grid: GridNavConfig,
    /// Figure 13's experiment (the same collection as Figure 12's).
    pub compression: WeanCompression,
    /// The headed model of Figures 2 and 18.
    pub headed: HeadedConfig,
    /// Figures 2 and 18's experiment.
    pub policy: LongwoodPolicy,
    /// The `--quick` overrides.
    pub quick: LongwoodQuick,
}

impl LongwoodExperiment {
    /// Parses and checks the settings from TOML text.
    pub fn from_toml(text: &str) -> Result<Self, ScenarioError> {
        let s: Self = toml::from_str(text).map_err(|e| ScenarioError::Parse(e.to_string()))?;
        s.check()?;
        Ok(s)
    }

    /// The settings with the `[quick]` overrides applied.
    pub fn quick(&self) -> Self {
        let mut s = self.clone();
        let q = &self.quick;
        s.headed.cells.resolution = q.headed_resolution;
        s.compression.beliefs = q.compression_beliefs;
        s.compression.max_bases = q.max_bases;
        s.compression.epca.max_iterations = q.epca_iterations;
        s.policy.epca.max_iterations = q.epca_iterations;
        s.policy.beliefs = q.policy_beliefs;
        s.policy.grid_points = q.grid_points;
        s.policy.trials = q.trials;
        s.policy.table2_trials = q.table2_trials;
        s.policy.horizon = q.horizon;
        s
    }

    /// Checks every rule; the error names the value to change.
    pub fn check(&self) -> Result<(), ScenarioError> {
        let bad = |m: String| Err(ScenarioError::Config(m));
        self.grid.check()?;
        self.headed.check()?;
        let (c, p, q) = (&self.compression, &self.policy, &self.quick);
        if c.beliefs < 2 || c.episode_steps == 0 || q.compression_beliefs < 2 {
            return bad(
                "[compression] beliefs (and [quick] compression_beliefs) must be >= 2 \
                 and episode_steps >= 1"
                    .into(),
            );
        }
        for (name, v) in [
            ("[compression] explore_probability", c.explore_probability),
            ("[policy] explore_probability", p.explore_probability),
            ("[policy] entropy_threshold", p.entropy_threshold),
        ] {
            if !(0.0..=1.0).contains(&v) {
                return bad(format!("{name} = {v} must lie in [0, 1]"));
            }
        }
        for (name, max, beliefs) in [
            ("[compression] max_bases", c.max_bases, c.beliefs),
            ("[quick] max_bases", q.max_bases, q.compression_beliefs),
            ("[policy] bases", p.bases, p.beliefs.min(q.policy_beliefs)),
        ] {
            if max == 0 || max > beliefs {
                return bad(format!("{name} = {max} must lie in 1..={beliefs}"));
            }
        }
        for (name, e) in [("[compression.epca]", &c.epca), ("[policy.epca]", &p.epca)] {
            if e.max_iterations == 0
                || e.restarts == 0
                || !(e.tolerance.is_finite() && e.tolerance >= 0.0)
            {
                return bad(format!(
                    "{name} needs max_iterations >= 1, restarts >= 1, tolerance >= 0"
                ));
            }
        }
        if q.epca_iterations == 0 {
            return bad("[quick] epca_iterations must be >= 1".into());
        }
        if p.table2_trials > p.trials || q.table2_trials > q.trials {
            return bad("table2_trials must not exceed trials".into());
        }
        if [p.trials, q.trials, p.table2_trials, q.table2_trials]
            .iter()
            .any(|&t| t < 2)
        {
            return bad("trials must be at least 2 (a confidence interval needs two)".into());
        }
        if [p.horizon, q.horizon, p.grid_points, q.grid_points].contains(&0) {
            return bad("[policy] horizon and grid_points must be at least 1".into());
        }
        if p.amdp_entropy_bins == 0
            || !(p.amdp_entropy_weight.is_finite() && p.amdp_entropy_weight >= 0.0)
        {
            return bad(
                "[policy] amdp_entropy_bins must be >= 1 and amdp_entropy_weight >= 0".into(),
            );
        }
        Ok(())
    }
}

//! The settings of the Wean Hall experiments (Figures 12, 16, 17), read from
//! `fixtures/wean.toml`.

use serde::{Deserialize, Serialize};

use crate::ScenarioError;
use crate::nav::{CorridorConfig, GridNavConfig};
use crate::toy::EpcaSettings;

/// The compression experiment of Figure 12.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WeanCompression {
    /// Beliefs collected (the paper: 500).
    pub beliefs: usize,
    /// The belief restarts from b₀ (uniform over free cells) every this many steps.
    pub episode_steps: usize,
    /// P(a uniformly random move instead of the controller's).
    pub explore_probability: f64,
    /// PCA and E-PCA are fitted for 1..=max_bases bases.
    pub max_bases: usize,
    /// E-PCA fitting.
    pub epca: EpcaSettings,
}

/// The policy experiment of Figures 16 and 17.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WeanPolicy {
    /// Training beliefs for the compressions and support points.
    pub beliefs: usize,
    /// P(a random motion instead of the collector's choice) while collecting them.
    pub explore_probability: f64,
    /// The collector declares the goal once P(at the goal) reaches this.
    pub declare_threshold: f64,
    /// Collection episodes restart from b₀ after this many steps.
    pub collect_horizon: usize,
    /// Bases of the E-PCA and PCA controllers (the paper: 5).
    pub bases: usize,
    /// At most this many support points.
    pub grid_points: usize,
    /// Observations less likely than this share of the total are not
    /// followed ([`belief_mdp::BeliefMdp::with_observation_floor`]).
    pub observation_floor: f64,
    /// Trials per controller (the paper: 1,000).
    pub trials: usize,
    /// Trials of the Table-2 controllers: the first this many of the same
    /// seeded trials (each step projects a posterior for every observation
    /// of the dense reconstruction, so they cost far more per step).
    pub table2_trials: usize,
    /// Steps per trial at most (a trial ends at `at_goal`).
    pub horizon: usize,
    /// The lab door (metres), for the report's count of trials that pass
    /// the goal to it (Figure 16's behaviour).
    pub lab_door: [f64; 2],
    /// E-PCA fitting.
    pub epca: EpcaSettings,
}

/// The point-based baseline (Perseus, crate `pbvi`) on the corridor.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WeanBaseline {
    /// Iteration cap (the deterministic stop).
    pub max_iterations: usize,
    /// Wall-clock budget in seconds (a cap; the run stops after the first
    /// iteration past it, so the result then depends on the machine).
    pub time_limit: f64,
    /// Random-exploration steps that collect its belief set.
    pub belief_steps: usize,
    /// Whether E-PCA's training beliefs join its belief set (random
    /// exploration declares a third of the time and never nears the goal).
    pub training_beliefs: bool,
}

/// What `--quick` changes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WeanQuick {
    /// Beliefs of Figure 12.
    pub compression_beliefs: usize,
    /// Largest number of bases of Figure 12.
    pub max_bases: usize,
    /// E-PCA sweeps (both experiments).
    pub epca_iterations: usize,
    /// Training beliefs of the policy experiment.
    pub policy_beliefs: usize,
    /// Support points.
    pub grid_points: usize,
    /// Trials per controller.
    pub trials: usize,
    /// Trials of the Table-2 controllers.
    pub table2_trials: usize,
    /// Steps per trial at most.
    pub horizon: usize,
    /// Perseus's iteration cap.
    pub baseline_iterations: usize,
}

/// Everything `cargo xtask reproduce wean` reads.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WeanExperiment {
    /// The 799-state model of Figure 12.
    pub grid: GridNavConfig,
    /// Figure 12's experiment.
    pub compression: WeanCompression,
    /// The corridor model of Figures 16-17.
    pub corridor: CorridorConfig,
    /// Figures 16-17's experiment.
    pub policy: WeanPolicy,
    /// The Perseus row of Figure 17's table.
    pub baseline: WeanBaseline,
    /// The `--quick` overrides.
    pub quick: WeanQuick,
}

impl WeanExperiment {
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
        s.compression.beliefs = q.compression_beliefs;
        s.compression.max_bases = q.max_bases;
        s.compression.epca.max_iterations = q.epca_iterations;
        s.policy.epca.max_iterations = q.epca_iterations;
        s.policy.beliefs = q.policy_beliefs;
        s.policy.grid_points = q.grid_points;
        s.policy.trials = q.trials;
        s.policy.table2_trials = q.table2_trials;
        s.policy.horizon = q.horizon;
        s.baseline.max_iterations = q.baseline_iterations;
        s
    }

    /// Checks every rule; the error names the value to change.
    pub fn check(&self) -> Result<(), ScenarioError> {
        let bad = |m: String| Err(ScenarioError::Config(m));
        self.grid.check()?;
        self.corridor.check()?;
        let c = &self.compression;
        if c.beliefs < 2 || c.episode_steps == 0 {
            return bad("[compression] beliefs must be >= 2 and episode_steps >= 1".into());
        }
        for (name, p) in [
            ("[compression] explore_probability", c.explore_probability),
            (
                "[policy] explore_probability",
                self.policy.explore_probability,
            ),
            ("[policy] declare_threshold", self.policy.declare_threshold),
        ] {
            if !(0.0..=1.0).contains(&p) {
                return bad(format!("{name} = {p} must lie in [0, 1]"));
            }
        }
        for (name, max, beliefs) in [
            ("[compression] max_bases", c.max_bases, c.beliefs),
            (
                "[quick] max_bases",
                self.quick.max_bases,
                self.quick.compression_beliefs,
            ),
        ] {
            if max == 0 || max > beliefs {
                return bad(format!("{name} = {max} must lie in 1..={beliefs}"));
            }
        }
        for (name, e) in [
            ("[compression.epca]", &c.epca),
            ("[policy.epca]", &self.policy.epca),
        ] {
            if e.max_iterations == 0
                || e.restarts == 0
                || !(e.tolerance.is_finite() && e.tolerance >= 0.0)
            {
                return bad(format!(
                    "{name} needs max_iterations >= 1, restarts >= 1, tolerance >= 0"
                ));
            }
        }
        let p = &self.policy;
        if p.bases == 0 || p.bases > p.beliefs.min(self.quick.policy_beliefs) {
            return bad(format!(
                "[policy] bases = {} must lie in 1..=the number of training beliefs",
                p.bases
            ));
        }
        if p.table2_trials > p.trials || self.quick.table2_trials > self.quick.trials {
            return bad("table2_trials must not exceed trials".into());
        }
        if p.trials < 2
            || self.quick.trials < 2
            || p.table2_trials < 2
            || self.quick.table2_trials < 2
        {
            return bad("trials must be at least 2 (a confidence interval needs two)".into());
        }
        if p.horizon == 0
            || p.collect_horizon == 0
            || self.quick.horizon == 0
            || p.grid_points == 0
            || self.quick.grid_points == 0
        {
            return bad(
                "[policy] horizon, collect_horizon and grid_points must be at least 1".into(),
            );
        }
        if !(0.0..1.0).contains(&p.observation_floor) {
            return bad(format!(
                "[policy] observation_floor = {} must lie in [0, 1)",
                p.observation_floor
            ));
        }
        let b = &self.baseline;
        if b.max_iterations == 0
            || self.quick.baseline_iterations == 0
            || !(b.time_limit.is_finite() && b.time_limit > 0.0)
        {
            return bad(
                "[baseline] max_iterations (and [quick] baseline_iterations) must be >= 1 and \
                 time_limit a positive number of seconds"
                    .into(),
            );
        }
        if self.quick.compression_beliefs < 2 || self.quick.epca_iterations == 0 {
            return bad("[quick] compression_beliefs must be >= 2 and epca_iterations >= 1".into());
        }
        Ok(())
    }
}

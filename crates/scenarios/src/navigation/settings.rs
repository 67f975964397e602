//! The settings of a map scenario (`fixtures/wean.toml`,
//! `fixtures/longwood.toml`): one schema for both, parametrised by the
//! navigation model's own constants.

use std::fmt::Debug;

use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

use super::collect::CollectorMotion;
use super::controllers::{NavHeuristic, ValueCap};
use super::trials::TrialParams;
use crate::ScenarioError;
use crate::maps::OccupancyMap;
use crate::nav::{
    CorridorConfig, CorridorNavigation, GridNavConfig, HeadedConfig, HeadedNavigation, NavProblem,
};
use crate::toy::EpcaSettings;

/// The compression experiment (Figures 12 and 13).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MapCompression {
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

/// A compression method of the policy experiment.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Method {
    /// E-PCA (nearest support point measured between reconstructed beliefs).
    Epca,
    /// PCA with the best bases (nearest support point in coordinates).
    Pca,
}

impl Method {
    /// The name in `policy.csv`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Epca => "epca",
            Self::Pca => "pca",
        }
    }
}

/// The policy experiment (Figures 16-17, Figures 2 and 18).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NavPolicy {
    /// Training beliefs for the compressions, support points and the AMDP.
    pub beliefs: usize,
    /// P(a random motion instead of the collector's choice) while collecting them.
    pub explore_probability: f64,
    /// The collector declares the goal once P(at the goal) reaches this.
    pub declare_threshold: f64,
    /// Collection episodes restart from b₀ after this many steps.
    pub collect_horizon: usize,
    /// How the collector moves when it neither explores nor declares
    /// (default `qmdp`, the Wean corridor's).
    #[serde(default)]
    pub collector_motion: CollectorMotion,
    /// The compressed controllers, in `policy.csv` order.
    pub methods: Vec<Method>,
    /// Bases of the compressed controllers.
    pub bases: usize,
    /// At most this many support points.
    pub grid_points: usize,
    /// Observations less likely than this share of the total are not
    /// followed ([`belief_mdp::BeliefMdp::with_observation_floor`]).
    pub observation_floor: f64,
    /// Whether the E-PCA plan and lookahead cap posterior values by the
    /// MDP's upper bound (default `none`, the Wean corridor's).
    #[serde(default)]
    pub cap: ValueCap,
    /// Whether the compressed plan and its lookahead treat `at_goal` as
    /// ending the episode, as a trial ends there
    /// ([`belief_mdp::BeliefMdp::with_ending_actions`]), rather than going
    /// on from b₀ as the γ < 1 model file says (default false, Wean's).
    #[serde(default)]
    pub declare_ends_episode: bool,
    /// Whether the capped E-PCA plan and lookahead raise every posterior's
    /// value to the never-ending policy's lower bound
    /// `min_s,motion R / (1 − γ)` (`belief_mdp::solve_capped_floored`;
    /// default false, Wean's).
    #[serde(default)]
    pub value_floor: bool,
    /// Nearest support beliefs a posterior's value is averaged over (the
    /// k of the paper's k-NN averager, section 6 after eq. 35; default 1,
    /// Wean's). Only the belief-metric (E-PCA) plan uses it.
    #[serde(default = "one")]
    pub neighbours: usize,
    /// The heuristic controllers, in `policy.csv` order.
    pub heuristics: Vec<NavHeuristic>,
    /// Trials per controller.
    pub trials: usize,
    /// Trials of the Table-2 controllers: the first this many of the same
    /// seeded trials (each step projects a posterior for every observation
    /// of the dense reconstruction, so they cost far more per step).
    pub table2_trials: usize,
    /// Steps per trial at most (a trial ends at `at_goal`).
    pub horizon: usize,
    /// A place beyond the goal (metres): the report counts the trials that
    /// pass the goal and reach it (Wean's lab door, Figure 16's behaviour).
    #[serde(default)]
    pub landmark: Option<[f64; 2]>,
    /// E-PCA fitting.
    pub epca: EpcaSettings,
}

fn one() -> usize {
    1
}

impl NavPolicy {
    /// The seeded trials of this experiment.
    pub fn trial_params(&self, seed: u64) -> TrialParams {
        TrialParams {
            trials: self.trials,
            horizon: self.horizon,
            seed,
        }
    }
}

/// The point-based baseline (Perseus, crate `pbvi`) on the policy problem.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Baseline {
    /// Iteration cap (the deterministic stop).
    pub max_iterations: usize,
    /// Wall-clock budget in seconds (a cap; the run stops after the first
    /// iteration past it, so the result then depends on the machine).
    pub time_limit: f64,
    /// Random-exploration steps that collect its belief set.
    pub belief_steps: usize,
    /// Whether E-PCA's training beliefs join its belief set.
    pub training_beliefs: bool,
}

/// What `--quick` changes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NavQuick {
    /// Cell side (m) of the policy problem, when it changes (a coarser grid: fewer states).
    #[serde(default)]
    pub resolution: Option<f64>,
    /// Beliefs of the compression experiment.
    pub compression_beliefs: usize,
    /// Its largest number of bases.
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

/// The constants of a policy problem's navigation model.
pub trait ModelConfig: Clone + Debug + PartialEq + Serialize + DeserializeOwned {
    /// The model they build.
    type Problem: NavProblem;
    /// The settings table's name (`corridor`, `headed`).
    const TABLE: &'static str;
    /// Checks every value that does not need the map.
    fn check(&self) -> Result<(), ScenarioError>;
    /// Resamples `map` and builds the model.
    fn build(&self, map: &OccupancyMap) -> Result<Self::Problem, ScenarioError>;
    /// Sets the cell side (metres).
    fn set_resolution(&mut self, metres: f64);
}

impl ModelConfig for CorridorConfig {
    type Problem = CorridorNavigation;
    const TABLE: &'static str = "corridor";
    fn check(&self) -> Result<(), ScenarioError> {
        CorridorConfig::check(self)
    }
    fn build(&self, map: &OccupancyMap) -> Result<CorridorNavigation, ScenarioError> {
        CorridorNavigation::new(map, self.clone())
    }
    fn set_resolution(&mut self, metres: f64) {
        self.cells.resolution = metres;
    }
}

impl ModelConfig for HeadedConfig {
    type Problem = HeadedNavigation;
    const TABLE: &'static str = "headed";
    fn check(&self) -> Result<(), ScenarioError> {
        HeadedConfig::check(self)
    }
    fn build(&self, map: &OccupancyMap) -> Result<HeadedNavigation, ScenarioError> {
        HeadedNavigation::new(map, self.clone())
    }
    fn set_resolution(&mut self, metres: f64) {
        self.cells.resolution = metres;
    }
}

/// Everything `cargo xtask reproduce wean|longwood` reads.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MapExperiment<M> {
    /// The cell-grid model of the compression experiment (no heading).
    pub grid: GridNavConfig,
    /// The compression experiment.
    pub compression: MapCompression,
    /// The policy problem's model (`[corridor]` for Wean, `[headed]` for Longwood).
    #[serde(alias = "corridor", alias = "headed")]
    pub model: M,
    /// The policy experiment.
    pub policy: NavPolicy,
    /// The Perseus row of the policy table.
    pub baseline: Baseline,
    /// The `--quick` overrides.
    pub quick: NavQuick,
}

impl<M: ModelConfig> MapExperiment<M> {
    /// Parses and checks the settings from TOML text.
    pub fn from_toml(text: &str) -> Result<Self, ScenarioError> {
        crate::parse_checked(text, Self::check)
    }

    /// The settings with the `[quick]` overrides applied.
    pub fn quick(&self) -> Self {
        let mut s = self.clone();
        let q = &self.quick;
        if let Some(r) = q.resolution {
            s.model.set_resolution(r);
        }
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
        self.model.check()?;
        let (c, p, q, b) = (&self.compression, &self.policy, &self.quick, &self.baseline);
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
            ("[policy] declare_threshold", p.declare_threshold),
        ] {
            crate::check_probability(name, v)?;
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
        if q.resolution.is_some_and(|r| !(r.is_finite() && r > 0.0)) {
            return bad("[quick] resolution must be a positive number of metres".into());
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
        if [
            p.horizon,
            q.horizon,
            p.grid_points,
            q.grid_points,
            p.collect_horizon,
            p.neighbours,
        ]
        .contains(&0)
        {
            return bad(
                "[policy] horizon, collect_horizon, grid_points and neighbours must be at least 1"
                    .into(),
            );
        }
        if !(0.0..1.0).contains(&p.observation_floor) {
            return bad(format!(
                "[policy] observation_floor = {} must lie in [0, 1)",
                p.observation_floor
            ));
        }
        for h in &p.heuristics {
            match *h {
                NavHeuristic::Amdp {
                    entropy_bins,
                    entropy_weight,
                } if entropy_bins == 0
                    || !(entropy_weight.is_finite() && entropy_weight >= 0.0) =>
                {
                    return bad("[policy] the amdp heuristic needs entropy_bins >= 1 and \
                         entropy_weight >= 0"
                        .into());
                }
                NavHeuristic::Entropy { threshold } => {
                    crate::check_probability(
                        "[policy] the entropy heuristic's threshold",
                        threshold,
                    )?;
                }
                _ => {}
            }
        }
        if b.max_iterations == 0
            || q.baseline_iterations == 0
            || !(b.time_limit.is_finite() && b.time_limit > 0.0)
        {
            return bad(
                "[baseline] max_iterations (and [quick] baseline_iterations) must be >= 1 and \
                 time_limit a positive number of seconds"
                    .into(),
            );
        }
        Ok(())
    }
}

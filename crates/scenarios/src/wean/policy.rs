//! Figures 16 and 17: controllers on the corridor problem, each over the
//! same seeded trials, with the true trajectory of every trial kept so the
//! report can say where each controller declared the goal.

use std::sync::Arc;

use belief_filter::{
    BeliefSet, CollectParams, Controller, GenerativeModel, collect_episodes, filter,
};
use belief_mdp::support::{SupportKind, compress_beliefs};
use belief_mdp::{
    BeliefKnn, BeliefLookahead, BeliefMdp, CompressedController, CompressedModelController,
    PlanParams, SupportAverager, solve, support_averager, trial_rng,
};
use epca::Compressor;
use fvi::Averager;
use rand::{Rng, RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::ScenarioError;
use crate::heuristics::{MlController, QmdpController};
use crate::mdp::{MdpSolution, ValueIteration, solve_mdp};
use crate::nav::{AT_GOAL, BACKWARD, CorridorNavigation, FORWARD};
use crate::wean::WeanPolicy;

/// Training beliefs for the corridor: episodes of [`GoalSeekingCollector`]
/// (a random motion with probability `explore_probability`, otherwise the
/// QMDP motion; `at_goal` once P(at the goal) reaches `declare_threshold`),
/// filtered exactly, restarting from b₀ at every `at_goal` and after
/// `collect_horizon` steps.
pub fn collect_corridor_beliefs(
    nav: &CorridorNavigation,
    settings: &WeanPolicy,
    seed: u64,
) -> Result<BeliefSet, ScenarioError> {
    let mdp = Arc::new(solve_mdp(nav.pomdp(), ValueIteration::default())?);
    let mut controller = GoalSeekingCollector::new(
        nav,
        mdp,
        settings.explore_probability,
        settings.declare_threshold,
    )?;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let params = CollectParams::new(settings.beliefs).horizon(settings.collect_horizon);
    Ok(collect_episodes(nav.pomdp(), &mut controller, &params, &mut rng)?.0)
}

/// The corridor's belief-collection controller, after section 3's
/// "exploration actions and the MDP solution": with probability
/// `explore_probability` forward or backward uniformly; otherwise `at_goal`
/// if the belief's mass on goal positions is at least `declare_threshold`,
/// else the motion of highest `Σ_s b(s) Q*(s, a)` (QMDP over the motions).
///
/// Why not the maximum-likelihood MDP action: it declares as soon as the
/// most likely state is the goal (14 motions on average), so its episodes
/// never reach the lab door, never return with a known heading, and the
/// sample holds almost no belief confident of the goal (7 of 1,000 with
/// P(goal) > 0.5, none above 0.7, measured on thickwean): the support
/// points then give the planner nothing to declare from.
#[derive(Debug, Clone)]
pub struct GoalSeekingCollector {
    mdp: Arc<MdpSolution>,
    goal: Vec<bool>,
    explore_probability: f64,
    declare_threshold: f64,
}

impl GoalSeekingCollector {
    /// The collector for `nav` with the solved MDP of its POMDP.
    ///
    /// # Errors
    /// [`ScenarioError::Config`] for a probability or threshold outside [0, 1].
    pub fn new(
        nav: &CorridorNavigation,
        mdp: Arc<MdpSolution>,
        explore_probability: f64,
        declare_threshold: f64,
    ) -> Result<Self, ScenarioError> {
        for (name, p) in [
            ("explore_probability", explore_probability),
            ("declare_threshold", declare_threshold),
        ] {
            if !(0.0..=1.0).contains(&p) {
                return Err(ScenarioError::Config(format!(
                    "[policy] {name} = {p} must lie in [0, 1]"
                )));
            }
        }
        let goal = (0..nav.pomdp().n_states())
            .map(|s| nav.is_goal_position(nav.pose_of(s).0))
            .collect();
        Ok(Self {
            mdp,
            goal,
            explore_probability,
            declare_threshold,
        })
    }
}

impl Controller<()> for GoalSeekingCollector {
    fn act(&mut self, _: &(), belief: &[f64], rng: &mut dyn RngCore) -> usize {
        if rng.random::<f64>() < self.explore_probability {
            return if rng.random::<bool>() {
                FORWARD
            } else {
                BACKWARD
            };
        }
        let at_goal: f64 = belief
            .iter()
            .zip(&self.goal)
            .filter(|(_, g)| **g)
            .map(|(p, _)| p)
            .sum();
        if at_goal >= self.declare_threshold {
            return AT_GOAL;
        }
        let q = self.mdp.belief_q(belief);
        if q[BACKWARD] > q[FORWARD] {
            BACKWARD
        } else {
            FORWARD
        }
    }
}

/// How a corridor trial ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Ending {
    /// `at_goal` at the goal.
    Goal,
    /// `at_goal` anywhere else.
    WrongPlace,
    /// The horizon ran out before any `at_goal`.
    Undeclared,
}

/// One trial: its return and the true path of the robot.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CorridorTrial {
    /// Total reward (γ = 1).
    pub reward: f64,
    /// How it ended.
    pub ending: Ending,
    /// The true position at every step, the start first.
    pub positions: Vec<u32>,
    /// The true heading (0 forward along the path, 1 backward).
    pub heading: u8,
}

impl CorridorTrial {
    /// Whether the robot went at least `margin` positions beyond the goal
    /// (on the side away from its start) before the trial ended.
    pub fn passed_goal(&self, goal: usize, margin: usize) -> bool {
        let start = self.positions[0] as usize;
        if start <= goal {
            self.positions.iter().any(|&p| p as usize >= goal + margin)
        } else {
            self.positions
                .iter()
                .any(|&p| (p as usize) + margin <= goal)
        }
    }

    /// Whether, after passing the goal by `margin`, the robot came within
    /// `radius` positions of `landmark` before the trial ended.
    pub fn reached_after_passing(
        &self,
        goal: usize,
        margin: usize,
        landmark: usize,
        radius: usize,
    ) -> bool {
        let start = self.positions[0] as usize;
        let beyond = |p: usize| {
            if start <= goal {
                p >= goal + margin
            } else {
                p + margin <= goal
            }
        };
        match self.positions.iter().position(|&p| beyond(p as usize)) {
            Some(k) => self.positions[k..]
                .iter()
                .any(|&p| (p as usize).abs_diff(landmark) <= radius),
            None => false,
        }
    }
}

/// Every trial of one controller and its summary.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CorridorEvaluation {
    /// `epca`, `epca-table2`, `pca`, `pca-table2`, `ml` or `qmdp`.
    pub controller: String,
    /// Bases of a compressed controller.
    pub bases: Option<usize>,
    /// The trials, in trial order.
    pub trials: Vec<CorridorTrial>,
    /// Mean reward.
    pub mean_reward: f64,
    /// Sample standard deviation of the reward.
    pub std_reward: f64,
    /// 95% confidence interval of the mean (mean ± 1.96 σ/√n).
    pub ci95: (f64, f64),
    /// Support points of the belief MDP (compressed controllers only).
    pub support_points: Option<usize>,
    /// Compressions that failed during the trials (compressed controllers only).
    pub compression_failures: Option<usize>,
    /// The planned value at b₀: V(b̃₀) for the compressed controllers; for
    /// the point-based baseline, its lower bound at b₀.
    #[serde(default)]
    pub planned_value: Option<f64>,
    /// The point-based baseline's upper bound at b₀.
    #[serde(default)]
    pub upper_bound: Option<f64>,
    /// How the plan was made, in words (the baseline's budget and stop).
    #[serde(default)]
    pub note: Option<String>,
    /// Wall-clock seconds of planning and of the trials.
    #[serde(default)]
    pub seconds: Option<(f64, f64)>,
}

impl CorridorEvaluation {
    /// The summary of `trials` (mean, sample standard deviation, 95% CI).
    pub fn new(controller: &str, bases: Option<usize>, trials: Vec<CorridorTrial>) -> Self {
        let n = trials.len() as f64;
        let mean = trials.iter().map(|t| t.reward).sum::<f64>() / n;
        let var = trials
            .iter()
            .map(|t| (t.reward - mean).powi(2))
            .sum::<f64>()
            / (n - 1.0).max(1.0);
        let half = 1.96 * var.sqrt() / n.sqrt();
        Self {
            controller: controller.to_string(),
            bases,
            trials,
            mean_reward: mean,
            std_reward: var.sqrt(),
            ci95: (mean - half, mean + half),
            support_points: None,
            compression_failures: None,
            planned_value: None,
            upper_bound: None,
            note: None,
            seconds: None,
        }
    }

    /// The share of trials that ended this way.
    pub fn share(&self, ending: Ending) -> f64 {
        self.trials.iter().filter(|t| t.ending == ending).count() as f64 / self.trials.len() as f64
    }

    /// Mean number of motions per trial.
    pub fn mean_motions(&self) -> f64 {
        self.trials
            .iter()
            .map(|t| (t.positions.len() - 1) as f64)
            .sum::<f64>()
            / self.trials.len() as f64
    }

    /// The `policy.csv` header: the toy's columns, then this problem's.
    pub const CSV_HEADER: &'static str = "controller,bases,trials,mean_reward,std_reward,ci95_low,ci95_high,\
         goal_rate,wrong_place_rate,undeclared_rate,mean_motions";

    /// One `policy.csv` line (no newline).
    pub fn to_csv_line(&self) -> String {
        format!(
            "{},{},{},{:e},{:e},{:e},{:e},{},{},{},{}",
            self.controller,
            self.bases.map(|b| b.to_string()).unwrap_or_default(),
            self.trials.len(),
            self.mean_reward,
            self.std_reward,
            self.ci95.0,
            self.ci95.1,
            self.share(Ending::Goal),
            self.share(Ending::WrongPlace),
            self.share(Ending::Undeclared),
            self.mean_motions()
        )
    }
}

/// Runs `trials` trials with controllers from `factory`, in parallel, trial
/// i on random stream i of `seed` (the same trials for every controller):
/// the true state is drawn from b₀, then each step the controller acts on
/// the exact belief, the model is simulated and the belief filtered, until
/// `at_goal` or the horizon.
pub fn run_corridor_trials<K, F>(
    nav: &CorridorNavigation,
    factory: F,
    trials: usize,
    horizon: usize,
    seed: u64,
) -> Result<Vec<CorridorTrial>, ScenarioError>
where
    K: Controller<()>,
    F: Fn() -> K + Sync,
{
    (0..trials)
        .into_par_iter()
        .map(|i| {
            let mut controller = factory();
            one_trial(nav, &mut controller, horizon, seed, i)
        })
        .collect()
}

fn one_trial(
    nav: &CorridorNavigation,
    controller: &mut dyn Controller<()>,
    horizon: usize,
    seed: u64,
    trial: usize,
) -> Result<CorridorTrial, ScenarioError> {
    let pomdp = nav.pomdp();
    let mut rng = trial_rng(seed, trial);
    let ((), mut state) = pomdp.sample_initial(&mut rng);
    let mut belief = pomdp.initial_belief().to_vec();
    controller.reset();
    let (start, heading) = nav.pose_of(state);
    let mut positions = vec![start as u32];
    let mut reward = 0.0;
    for _ in 0..horizon {
        let action = controller.act(&(), &belief, &mut rng);
        let outcome = pomdp.step(&(), state, action, &mut rng);
        reward += outcome.reward;
        if action == AT_GOAL {
            let ending = if nav.is_goal_position(nav.pose_of(state).0) {
                Ending::Goal
            } else {
                Ending::WrongPlace
            };
            return Ok(CorridorTrial {
                reward,
                ending,
                positions,
                heading: heading as u8,
            });
        }
        belief = filter::step(pomdp, &(), &belief, action, outcome.observation)?.1;
        state = outcome.hidden;
        positions.push(nav.pose_of(state).0 as u32);
    }
    Ok(CorridorTrial {
        reward,
        ending: Ending::Undeclared,
        positions,
        heading: heading as u8,
    })
}

/// The fully observed MDP of the corridor (for ML and QMDP).
pub fn corridor_mdp(nav: &CorridorNavigation) -> Result<Arc<MdpSolution>, ScenarioError> {
    Ok(Arc::new(solve_mdp(nav.pomdp(), ValueIteration::default())?))
}

/// The maximum-likelihood heuristic or QMDP over the seeded trials.
pub fn evaluate_corridor_heuristic(
    nav: &CorridorNavigation,
    name: &str,
    settings: &WeanPolicy,
    seed: u64,
) -> Result<CorridorEvaluation, ScenarioError> {
    let mdp = corridor_mdp(nav)?;
    let (t, h) = (settings.trials, settings.horizon);
    let trials = match name {
        "ml" => run_corridor_trials(nav, || MlController::new(mdp.clone()), t, h, seed)?,
        "qmdp" => run_corridor_trials(nav, || QmdpController::new(mdp.clone()), t, h, seed)?,
        other => {
            return Err(ScenarioError::Config(format!(
                "no corridor heuristic called {other:?} (ml, qmdp)"
            )));
        }
    };
    Ok(CorridorEvaluation::new(name, None, trials))
}

/// Which online controller acts on the planned compressed belief MDP.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum OnlineController {
    /// One-step lookahead on the exact belief's posteriors, each compressed
    /// ([`CompressedController`]).
    Lookahead,
    /// The paper's Table 2: compress the belief, act greedily on the
    /// low-dimensional model at b̃ ([`CompressedModelController`]).
    Table2,
}

/// How the averager measures the distance from a successor to the support
/// points.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SupportMetric {
    /// Euclidean distance between coordinates. For PCA this is the distance
    /// between the (linear) reconstructions, its bases being orthonormal.
    Coordinates,
    /// Euclidean distance between the reconstructed beliefs
    /// ([`BeliefKnn`]). E-PCA's coordinates are natural parameters, whose
    /// distance is dominated by states of negligible probability.
    Beliefs,
}

/// Plans on the belief MDP seen through `compressor` with the compressed
/// training beliefs as support points (1-nearest-neighbour under `metric`,
/// the paper's variable-resolution scheme; at most `settings.grid_points`),
/// then runs each requested online controller over the seeded trials.
#[allow(clippy::too_many_arguments)]
pub fn evaluate_corridor_compressed<C: Compressor + Clone + 'static>(
    nav: &CorridorNavigation,
    method: &str,
    compressor: &C,
    metric: SupportMetric,
    training: &BeliefSet,
    controllers: &[OnlineController],
    settings: &WeanPolicy,
    seed: u64,
) -> Result<Vec<CorridorEvaluation>, ScenarioError> {
    let mdp = BeliefMdp::new(nav.pomdp(), compressor)?
        .with_observation_floor(settings.observation_floor)?;
    let coordinates = compress_beliefs(compressor, training)?;
    let plan_params = PlanParams::new(SupportKind::Training, settings.grid_points).check()?;
    let mut averager = support_averager(&coordinates, mdp.initial_coordinates(), &plan_params)?;
    if metric == SupportMetric::Beliefs {
        averager = SupportAverager::Belief(BeliefKnn::new(compressor, averager.points(), 1)?);
    }
    let plan = solve(&mdp, averager, &plan_params)?;
    if plan.is_unbounded() {
        return Err(ScenarioError::Config(format!(
            "value iteration on the {method} belief MDP with {} bases diverged",
            compressor.n_bases()
        )));
    }
    let (t, h) = (settings.trials, settings.horizon);
    let bases = Some(compressor.n_bases());
    let mut out = Vec::new();
    for &kind in controllers {
        let (name, trials, failures) = match (kind, &plan.averager) {
            (OnlineController::Lookahead, SupportAverager::Belief(knn)) => {
                let proto = BeliefLookahead::new(&mdp, knn, plan.values())?;
                let trials = run_corridor_trials(nav, || proto.clone(), t, h, seed)?;
                (method.to_string(), trials, proto.failures().failures)
            }
            (OnlineController::Lookahead, averager) => {
                let proto = CompressedController::new(&mdp, averager, plan.values())?;
                let trials = run_corridor_trials(nav, || proto.clone(), t, h, seed)?;
                (method.to_string(), trials, proto.failures().failures)
            }
            (OnlineController::Table2, averager) => {
                let proto = CompressedModelController::new(&mdp, averager, plan.values())?;
                let t = settings.table2_trials.min(t);
                let trials = run_corridor_trials(nav, || proto.clone(), t, h, seed)?;
                (
                    format!("{method}-table2"),
                    trials,
                    proto.failures().failures,
                )
            }
        };
        let mut e = CorridorEvaluation::new(&name, bases, trials);
        e.support_points = Some(plan.averager.n_points());
        e.compression_failures = Some(failures);
        e.planned_value = Some(plan.value_at(mdp.initial_coordinates())?);
        out.push(e);
    }
    Ok(out)
}

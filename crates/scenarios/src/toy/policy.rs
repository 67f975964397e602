//! The policy experiment (Figure 15): E-PCA and PCA belief MDPs on a
//! regular grid, against the ML, AMDP and QMDP heuristics, each over the
//! same seeded trials.

use std::sync::Arc;

use belief_filter::{BeliefSet, Controller};
use belief_mdp::support::SupportKind;
use belief_mdp::{
    BeliefMdp, BeliefMdpError, Checked, CompressedController, CompressedModelController,
    ControllerFailures, Evaluation, EvaluationParams, PlanParams, evaluate, solve,
    support::compress_beliefs, support_averager,
};
use epca::Compressor;
use fvi::Averager;
use serde::{Deserialize, Serialize};

use crate::heuristics::{
    Amdp, AmdpController, AmdpParams, EntropyController, MlController, QmdpController,
};
use crate::mdp::{MdpSolution, ValueIteration, solve_mdp};
use crate::toy::{PolicySettings, Support, collect_toy_beliefs};
use crate::{ScenarioError, Toy};

/// One `policy.csv` row (plus the mean steps and success rate, which the
/// report uses).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PolicyRow {
    /// `epca`, `pca` (the paper's controller, Table 2), `epca-lookahead`,
    /// `pca-lookahead` (the online lookahead), or a heuristic's name.
    pub controller: String,
    /// Bases of a compressed controller; `None` for the heuristics.
    pub bases: Option<usize>,
    /// Number of trials.
    pub trials: usize,
    /// Mean total reward of a trial.
    pub mean_reward: f64,
    /// Sample standard deviation of the total reward.
    pub std_reward: f64,
    /// 95% confidence interval of the mean, low end.
    pub ci95_low: f64,
    /// 95% confidence interval of the mean, high end.
    pub ci95_high: f64,
    /// Mean steps per trial.
    pub mean_steps: f64,
    /// Fraction of trials that ended with the goal reward.
    pub success_rate: f64,
    /// Failed compressions or action evaluations of a compressed controller
    /// (always 0 for the heuristics; see [`belief_mdp::ControllerFailures`]).
    #[serde(default)]
    pub failures: usize,
    /// Steps where every action failed and a compressed controller fell
    /// back to action 0.
    #[serde(default)]
    pub fallbacks: usize,
    /// Mean reward on the selection trials (own seed), on which the best
    /// number of bases is chosen; `None` for the heuristics.
    #[serde(default)]
    pub selection_mean: Option<f64>,
}

impl PolicyRow {
    /// The CSV header of `policy.csv`.
    pub const CSV_HEADER: &'static str =
        "controller,bases,trials,mean_reward,std_reward,ci95_low,ci95_high";

    /// Summarises an evaluation. A trial counts as a success when it ended
    /// at declare_goal with a total of at least the goal reward plus the
    /// cheapest step cost for every other step (exact when, as in
    /// `fixtures/toy.toml`, moving and sensing cost the same).
    pub fn from_evaluation(
        controller: &str,
        bases: Option<usize>,
        eval: &Evaluation,
        toy: &Toy,
    ) -> Self {
        let c = toy.config();
        let cheapest = c.move_reward.min(c.sense_reward);
        let successes = eval
            .trials
            .iter()
            .filter(|t| {
                let floor = c.goal_reward + cheapest * t.steps.saturating_sub(1) as f64;
                t.ended && t.reward >= floor - 1e-9 * floor.abs().max(1.0)
            })
            .count();
        Self {
            controller: controller.to_string(),
            bases,
            trials: eval.trials.len(),
            mean_reward: eval.mean,
            std_reward: eval.std_dev,
            ci95_low: eval.ci95.0,
            ci95_high: eval.ci95.1,
            mean_steps: eval.mean_steps,
            success_rate: successes as f64 / eval.trials.len() as f64,
            failures: 0,
            fallbacks: 0,
            selection_mean: None,
        }
    }

    fn with_failures(mut self, failures: ControllerFailures) -> Self {
        self.failures = failures.failures;
        self.fallbacks = failures.fallbacks;
        self
    }

    /// The row as one CSV line (no newline), bases empty for heuristics.
    pub fn to_csv_line(&self) -> String {
        format!(
            "{},{},{},{:e},{:e},{:e},{:e}",
            self.controller,
            self.bases.map(|b| b.to_string()).unwrap_or_default(),
            self.trials,
            self.mean_reward,
            self.std_reward,
            self.ci95_low,
            self.ci95_high
        )
    }
}

/// The heuristic baselines.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Heuristic {
    /// Most likely state + MDP policy.
    Ml,
    /// Augmented MDP (most likely state × entropy bin, entropy term).
    Amdp,
    /// The entropy heuristic (Cassandra, Kaelbling & Kurien 1996).
    Entropy,
    /// QMDP.
    Qmdp,
}

impl Heuristic {
    /// Its `policy.csv` name.
    pub fn name(self) -> &'static str {
        match self {
            Self::Ml => "ml",
            Self::Amdp => "amdp",
            Self::Entropy => "entropy",
            Self::Qmdp => "qmdp",
        }
    }
}

fn evaluation_settings(
    settings: &PolicySettings,
    seed: u64,
) -> Result<Checked<EvaluationParams>, BeliefMdpError> {
    trials_settings(settings, settings.trials, seed)
}

fn trials_settings(
    settings: &PolicySettings,
    trials: usize,
    seed: u64,
) -> Result<Checked<EvaluationParams>, BeliefMdpError> {
    EvaluationParams {
        trials,
        horizon: settings.horizon,
        seed,
    }
    .check()
}

fn evaluate_with<K, F>(
    toy: &Toy,
    factory: F,
    settings: &PolicySettings,
    seed: u64,
) -> Result<Evaluation, ScenarioError>
where
    K: Controller<()>,
    F: Fn() -> K + Sync,
{
    Ok(evaluate(
        toy.pomdp(),
        factory,
        &evaluation_settings(settings, seed)?,
    )?)
}

/// Evaluates one heuristic over `settings.trials` trials seeded by `seed`
/// (the same trials for every controller). The AMDP's model is built from
/// `settings.amdp_samples` beliefs of the collection controller, seeded by
/// `seed + 1`.
pub fn evaluate_heuristic(
    toy: &Toy,
    heuristic: Heuristic,
    settings: &PolicySettings,
    seed: u64,
) -> Result<PolicyRow, ScenarioError> {
    let mdp: Arc<MdpSolution> = Arc::new(solve_mdp(toy.pomdp(), ValueIteration::default())?);
    let eval = match heuristic {
        Heuristic::Ml => evaluate_with(toy, || MlController::new(mdp.clone()), settings, seed)?,
        Heuristic::Qmdp => evaluate_with(toy, || QmdpController::new(mdp.clone()), settings, seed)?,
        Heuristic::Entropy => {
            let prototype =
                EntropyController::new(toy.pomdp(), mdp.clone(), settings.entropy_threshold)?;
            evaluate_with(toy, || prototype.clone(), settings, seed)?
        }
        Heuristic::Amdp => {
            let mut sampling = settings.collection.clone();
            sampling.beliefs = settings.amdp_samples;
            let samples = collect_toy_beliefs(toy, &sampling, seed.wrapping_add(1))?;
            let params = AmdpParams {
                entropy_bins: settings.amdp_entropy_bins,
                entropy_weight: settings.amdp_entropy_weight,
                value_iteration: ValueIteration::default(),
            };
            let amdp = Arc::new(Amdp::build(toy.pomdp(), &samples, mdp.clone(), params)?);
            evaluate_with(toy, || AmdpController::new(amdp.clone()), settings, seed)?
        }
    };
    Ok(PolicyRow::from_evaluation(
        heuristic.name(),
        None,
        &eval,
        toy,
    ))
}

/// What planning on a compressed belief space produced, beside the scores
/// of its two controllers.
#[derive(Debug, Clone, PartialEq)]
pub struct CompressedPolicy {
    /// The paper's controller ([`CompressedModelController`]: compress,
    /// then greedy on the low-dimensional model), named `<method>`.
    pub paper: PolicyRow,
    /// The online lookahead on the exact belief ([`CompressedController`]),
    /// named `<method>-lookahead`.
    pub lookahead: PolicyRow,
    /// Support points of the belief MDP.
    pub support_points: usize,
    /// Value at the compressed initial belief.
    pub initial_value: f64,
    /// Wall-clock seconds of planning (compressing the support, building
    /// the averager, value iteration), evaluation not included.
    pub plan_seconds: f64,
}

/// Plans on the belief MDP seen through `compressor` (Table 2: support
/// points B̃* from `support` — a regular grid of at most
/// `settings.grid_points` nodes over the bounding box of the compressed
/// `training` beliefs with multilinear weights, or the compressed training
/// beliefs themselves with 1-nearest-neighbour weights — then value
/// iteration with γ = the model's discount) and evaluates both controllers
/// on it over the same seeded trials: the paper's (compress, then greedy on
/// the low-dimensional model at b̃) and the online lookahead (exact belief,
/// one-step lookahead on V). With a `selection_seed`, each is also run on
/// `settings.selection_trials` trials seeded by it
/// ([`PolicyRow::selection_mean`]), on which a caller chooses the best
/// number of bases; with `None` no selection trials are run.
#[allow(clippy::too_many_arguments)]
pub fn evaluate_compressed<C: Compressor>(
    toy: &Toy,
    method: &str,
    compressor: &C,
    training: &BeliefSet,
    support: Support,
    settings: &PolicySettings,
    seed: u64,
    selection_seed: Option<u64>,
) -> Result<CompressedPolicy, ScenarioError> {
    let start = std::time::Instant::now();
    let mdp = BeliefMdp::new(toy.pomdp(), compressor)?;
    let coordinates = compress_beliefs(compressor, training)?;
    let kind = match support {
        Support::Grid => SupportKind::Grid,
        Support::Training => SupportKind::Training,
        Support::Both => SupportKind::Both,
    };
    let plan_settings = PlanParams::new(kind, settings.grid_points).check()?;
    let averager = support_averager(&coordinates, mdp.initial_coordinates(), &plan_settings)?;
    let plan = solve(&mdp, averager, &plan_settings)?;
    if plan.is_unbounded() {
        return Err(ScenarioError::Config(format!(
            "value iteration on the {method} belief MDP with {} bases diverged; \
             use more grid points or a stronger step cost",
            compressor.n_bases()
        )));
    }
    let initial_value = plan.value_at(mdp.initial_coordinates())?;
    let plan_seconds = start.elapsed().as_secs_f64();
    let bases = Some(compressor.n_bases());
    let selection = selection_seed
        .map(|s| trials_settings(settings, settings.selection_trials, s))
        .transpose()?;
    let select =
        |eval: &dyn Fn(&Checked<EvaluationParams>) -> Result<Evaluation, BeliefMdpError>| {
            selection
                .as_ref()
                .map(|s| eval(s).map(|e| e.mean))
                .transpose()
        };
    // The selection trials first: the failure counts then cover both sets.
    let paper = CompressedModelController::new(&mdp, &plan.averager, plan.values())?;
    let paper_selection = select(&|s| evaluate(toy.pomdp(), || paper.clone(), s))?;
    let eval = evaluate_with(toy, || paper.clone(), settings, seed)?;
    let mut paper_row =
        PolicyRow::from_evaluation(method, bases, &eval, toy).with_failures(paper.failures());
    paper_row.selection_mean = paper_selection;
    let lookahead = CompressedController::new(&mdp, &plan.averager, plan.values())?;
    let lookahead_selection = select(&|s| evaluate(toy.pomdp(), || lookahead.clone(), s))?;
    let eval = evaluate_with(toy, || lookahead.clone(), settings, seed)?;
    let mut lookahead_row =
        PolicyRow::from_evaluation(&format!("{method}-lookahead"), bases, &eval, toy)
            .with_failures(lookahead.failures());
    lookahead_row.selection_mean = lookahead_selection;
    Ok(CompressedPolicy {
        paper: paper_row,
        lookahead: lookahead_row,
        support_points: plan.averager.n_points(),
        initial_value,
        plan_seconds,
    })
}

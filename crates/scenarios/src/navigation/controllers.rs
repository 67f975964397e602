//! The controllers of the map scenarios over the seeded trials: the
//! heuristics (maximum likelihood, QMDP, AMDP, entropy) and the planned
//! compressed belief MDP with its two online controllers.

use std::sync::Arc;
use std::time::Instant;

use belief_filter::BeliefSet;
use belief_filter::mdp::{Resets, mdp_q};
use belief_mdp::support::{SupportKind, compress_beliefs};
use belief_mdp::{
    BeliefKnn, BeliefLookahead, BeliefMdp, CapRule, CompressedController,
    CompressedModelController, PlanParams, SupportAverager, solve, solve_capped_floored,
    support_averager,
};
use epca::Compressor;
use fvi::Averager;
use serde::{Deserialize, Serialize};

use super::collect::nav_mdp;
use super::evaluation::NavEvaluation;
use super::settings::NavPolicy;
use super::trials::{TrialParams, run_trials};
use crate::ScenarioError;
use crate::heuristics::{
    Amdp, AmdpController, AmdpParams, EntropyController, MlController, QmdpController,
};
use crate::mdp::ValueIteration;
use crate::nav::NavProblem;

/// A heuristic controller and its constants, as `[[policy.heuristics]]`
/// names it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum NavHeuristic {
    /// The MDP's action in the most likely state: the paper's maximum-
    /// likelihood heuristic, and the "conventional motion planner" of
    /// Figure 2(a) (its MDP policy is the shortest path to the goal).
    Ml,
    /// QMDP: the action of highest `Σ_s b(s) Q*(s, a)`.
    Qmdp,
    /// The augmented MDP (Roy & Thrun 1999) on (most likely state, entropy bin).
    Amdp {
        /// Entropy bins.
        entropy_bins: usize,
        /// λ of the entropy penalty on ending the episode.
        entropy_weight: f64,
    },
    /// The entropy heuristic (Cassandra, Kaelbling & Kurien 1996): senses
    /// with the motions while the normalised entropy exceeds `threshold`,
    /// otherwise acts as `ml`.
    Entropy {
        /// κ in [0, 1].
        threshold: f64,
    },
}

impl NavHeuristic {
    /// The name in `policy.csv`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Ml => "ml",
            Self::Qmdp => "qmdp",
            Self::Amdp { .. } => "amdp",
            Self::Entropy { .. } => "entropy",
        }
    }
}

/// A heuristic over the seeded trials of `settings` (`training` feeds the
/// AMDP's model).
pub fn evaluate_heuristic<P: NavProblem + ?Sized>(
    nav: &P,
    heuristic: NavHeuristic,
    training: &BeliefSet,
    settings: &NavPolicy,
    seed: u64,
) -> Result<NavEvaluation, ScenarioError> {
    let mdp = nav_mdp(nav)?;
    let params = settings.trial_params(seed);
    let trials = match heuristic {
        NavHeuristic::Ml => run_trials(nav, || MlController::new(mdp.clone()), params)?,
        NavHeuristic::Qmdp => run_trials(nav, || QmdpController::new(mdp.clone()), params)?,
        NavHeuristic::Entropy { threshold } => {
            let proto = EntropyController::new(nav.pomdp(), mdp.clone(), threshold)?
                .sensing_actions(nav.motions().to_vec());
            run_trials(nav, || proto.clone(), params)?
        }
        NavHeuristic::Amdp {
            entropy_bins,
            entropy_weight,
        } => {
            let amdp_params = AmdpParams {
                entropy_bins,
                entropy_weight,
                value_iteration: ValueIteration::default(),
            };
            let amdp = Arc::new(Amdp::build(nav.pomdp(), training, mdp, amdp_params)?);
            run_trials(nav, || AmdpController::new(amdp.clone()), params)?
        }
    };
    Ok(NavEvaluation::new(heuristic.name(), None, trials))
}

/// Which online controller acts on the planned compressed belief MDP.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum OnlineController {
    /// One-step lookahead on the exact belief's posteriors, each compressed
    /// ([`CompressedController`]; [`BeliefLookahead`] with belief distances).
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

/// Whether the belief-metric plan and its lookahead cap a posterior's
/// value by an upper bound on V* (`[policy] cap`; `belief_mdp::CapRule`).
/// The bound is the fully observed MDP's Q* (QMDP's value, the reset
/// `at_goal` continuing from b₀ as the belief MDP's does), cheap at
/// |S|·|A| per posterior. `at_goal` continues from b₀ as in the belief
/// MDP, or ends the episode with `[policy] declare_ends_episode`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ValueCap {
    /// No cap: a posterior takes its nearest support point's value (Wean).
    #[default]
    None,
    /// `min(V_nn, U(b'))`.
    Min,
    /// `min(U(b') + V_nn − U(r_nn), U(b'))`: the bound at the posterior
    /// less the nearest support belief's residual below the bound. Why for
    /// Longwood: with 1-NN alone, one step in open space leaves every
    /// posterior nearest the same support belief, every motion is worth the
    /// same and the robot turns on the spot at its start for the whole
    /// trial (measured, docs/longwood.md); the bound varies with where the
    /// posterior's mass is, so moving toward the goal is worth more.
    Residual,
}

/// Plans on the belief MDP seen through `compressor` (observations below
/// `settings.observation_floor` not followed) with the compressed training
/// beliefs as support points (1-nearest-neighbour under `metric`, the
/// paper's variable-resolution scheme; at most `settings.grid_points`),
/// then runs each requested online controller over the seeded trials (the
/// Table-2 controller over the first `settings.table2_trials`). Each row's
/// `seconds` holds the planning time and its trials' wall-clock time.
#[allow(clippy::too_many_arguments)]
pub fn evaluate_compressed<P, C>(
    nav: &P,
    method: &str,
    compressor: &C,
    metric: SupportMetric,
    training: &BeliefSet,
    controllers: &[OnlineController],
    settings: &NavPolicy,
    seed: u64,
) -> Result<Vec<NavEvaluation>, ScenarioError>
where
    P: NavProblem + ?Sized,
    C: Compressor + Clone + 'static,
{
    let start = Instant::now();
    let mut mdp = BeliefMdp::new(nav.pomdp(), compressor)?
        .with_observation_floor(settings.observation_floor)?;
    if settings.declare_ends_episode {
        mdp = mdp.with_ending_actions(&[nav.at_goal()])?;
    }
    let resets = if settings.declare_ends_episode {
        Resets::EndEpisode
    } else {
        Resets::Continue
    };
    let coordinates = compress_beliefs(compressor, training)?;
    let plan_params = PlanParams::new(SupportKind::Training, settings.grid_points).check()?;
    let mut averager = support_averager(&coordinates, mdp.initial_coordinates(), &plan_params)?;
    if metric == SupportMetric::Beliefs {
        averager = SupportAverager::Belief(BeliefKnn::new(
            compressor,
            averager.points(),
            settings.neighbours,
        )?);
    }
    let cap = match settings.cap {
        ValueCap::None => None,
        ValueCap::Min => Some(CapRule::Min),
        ValueCap::Residual => Some(CapRule::Residual),
    }
    .filter(|_| metric == SupportMetric::Beliefs);
    let upper = match cap {
        Some(_) => Some(
            mdp_q(
                nav.pomdp(),
                nav.pomdp().discount(),
                resets,
                &ValueIteration::default(),
            )?
            .0,
        ),
        None => None,
    };
    // The never-ending policy's value: min over states and motions of R / (1 − γ).
    let floor = if settings.value_floor && cap.is_some() {
        let pomdp = nav.pomdp();
        let worst = (0..pomdp.n_states())
            .flat_map(|s| nav.motions().iter().map(move |&a| pomdp.reward(s, a)))
            .fold(f64::INFINITY, f64::min);
        worst / (1.0 - pomdp.discount())
    } else {
        f64::NEG_INFINITY
    };
    let plan = match (&upper, cap, averager) {
        (Some(q), Some(rule), SupportAverager::Belief(knn)) => {
            solve_capped_floored(&mdp, knn, q, rule, floor, &plan_params, &|| {})?
        }
        (_, _, averager) => solve(&mdp, averager, &plan_params)?,
    };
    if plan.is_unbounded() {
        return Err(ScenarioError::Config(format!(
            "value iteration on the {method} belief MDP with {} bases diverged",
            compressor.n_bases()
        )));
    }
    let plan_seconds = start.elapsed().as_secs_f64();
    let params = settings.trial_params(seed);
    let bases = Some(compressor.n_bases());
    let mut out = Vec::new();
    for &kind in controllers {
        let trials_start = Instant::now();
        let (name, trials, failures) = match (kind, &plan.averager) {
            (OnlineController::Lookahead, SupportAverager::Belief(knn)) => {
                let mut proto = BeliefLookahead::new(&mdp, knn, plan.values())?;
                if let Some(q) = &upper {
                    proto = proto.with_upper_bound(q.clone())?;
                    if cap == Some(CapRule::Residual) {
                        proto = proto.with_residual()?;
                    }
                    proto = proto.with_floor(floor)?;
                }
                let trials = run_trials(nav, || proto.clone(), params)?;
                (method.to_string(), trials, proto.failures().failures)
            }
            (OnlineController::Lookahead, averager) => {
                let proto = CompressedController::new(&mdp, averager, plan.values())?;
                let trials = run_trials(nav, || proto.clone(), params)?;
                (method.to_string(), trials, proto.failures().failures)
            }
            (OnlineController::Table2, averager) => {
                let proto = CompressedModelController::new(&mdp, averager, plan.values())?;
                let t2 = TrialParams {
                    trials: settings.table2_trials.min(params.trials),
                    ..params
                };
                let trials = run_trials(nav, || proto.clone(), t2)?;
                (
                    format!("{method}-table2"),
                    trials,
                    proto.failures().failures,
                )
            }
        };
        let mut e = NavEvaluation::new(&name, bases, trials);
        e.support_points = Some(plan.averager.n_points());
        e.compression_failures = Some(failures);
        e.planned_value = Some(plan.value_at(mdp.initial_coordinates())?);
        e.seconds = Some((plan_seconds, trials_start.elapsed().as_secs_f64()));
        out.push(e);
    }
    Ok(out)
}

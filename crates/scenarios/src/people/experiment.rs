//! The experiment of Figures 19-23: the sample beliefs, the compressed
//! controllers (planned with the robot pose as the visible part) and the
//! time to find of every controller of Figure 22.

use belief_filter::{BeliefSet, CollectParams, Controller, GenerativeModel, collect_episodes};
use belief_mdp::{
    BeliefMdp, Checked, EvaluationParams, PlanParams, VisibleBeliefMdp, VisiblePlan,
    VisibleSupport, evaluate, solve_visible,
};
use epca::Compressor;
use fvi::KnnAverager;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::ScenarioError;

use super::{MostLikely, PeopleFinding, fully_observed_trial};

/// The paper's collector made semi-random (section 8, "Sample Belief
/// Collection"): drive to the maximum-likelihood cell, except that with
/// probability `explore` a uniformly random move is taken. Without the
/// random moves every episode would repeat one belief sequence: until the
/// person is found, the belief after "not seen" depends on the robot's path
/// only, and that path on the belief only.
#[derive(Debug, Clone)]
pub struct SemiRandom<'a> {
    inner: MostLikely<'a>,
    explore: f64,
}

impl<'a> SemiRandom<'a> {
    /// The collector with exploration probability `explore`.
    pub fn new(model: &'a PeopleFinding, explore: f64) -> Self {
        Self {
            inner: MostLikely::new(model),
            explore,
        }
    }
}

impl Controller<usize> for SemiRandom<'_> {
    fn act(&mut self, pose: &usize, belief: &[f64], rng: &mut dyn rand::RngCore) -> usize {
        use rand::Rng;
        if rng.random::<f64>() < self.explore {
            rng.random_range(0..crate::nav::AXES.len())
        } else {
            self.inner.act(pose, belief, rng)
        }
    }
}

/// Collects `samples` beliefs with [`SemiRandom`], episodes restarting
/// when the person is found or after `horizon` steps.
///
/// # Errors
/// The filter's errors (none for a sound model).
pub fn collect_people_beliefs(
    model: &PeopleFinding,
    samples: usize,
    horizon: usize,
    explore: f64,
    seed: u64,
) -> Result<BeliefSet, ScenarioError> {
    let mut absorbing = vec![false; model.n_cells() + 1];
    absorbing[model.found()] = true;
    let params = CollectParams::new(samples)
        .horizon(horizon)
        .absorbing(absorbing);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut collector = SemiRandom::new(model, explore);
    Ok(collect_episodes(model, &mut collector, &params, &mut rng)?.0)
}

/// The belief MDP of the people problem through `compressor`, with `found`
/// absorbing: predicted mass there ends the episode (terminal, worth 0), so
/// the point mass at `found`, which no training belief resembles, is never
/// compressed.
///
/// # Errors
/// As [`BeliefMdp::new`].
pub fn people_belief_mdp<'a, C: Compressor>(
    model: &'a PeopleFinding,
    compressor: &'a C,
) -> Result<BeliefMdp<'a, PeopleFinding, C>, ScenarioError> {
    let mut absorbing = vec![false; model.n_cells() + 1];
    absorbing[model.found()] = true;
    Ok(BeliefMdp::new(model, compressor)?.with_absorbing(absorbing)?)
}

/// How the seen-pose support ([`super::exact_seen_support`]) is collected.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SearchSettings {
    /// Search paths per collector (the MDP heuristic, Densest, Closest).
    pub episodes: usize,
    /// Steps per path.
    pub horizon: usize,
    /// Probability of a uniformly random move at each step.
    pub explore_probability: f64,
    /// E-PCA's support points per pose at most (evenly thinned), besides b̃₀.
    pub per_pose: usize,
    /// PCA's (the paper's PCA controller has "500 grid points").
    pub pca_per_pose: usize,
    /// Nearest neighbours by the L1 distance between reconstructions
    /// (eq. 28) rather than the Euclidean distance between coordinates.
    #[serde(default)]
    pub by_reconstruction: bool,
    /// Nearest neighbours chosen among this many nearest by what each move
    /// would see ([`super::ExactSupport::with_view_features`]; 0: off).
    #[serde(default)]
    pub view_neighbours: usize,
    /// With `view_neighbours`: the one of least chance of finding the
    /// person instead ([`super::ExactSupport::with_least_view`]).
    #[serde(default)]
    pub least_view: bool,
}

/// The beliefs of search paths, each with the pose it was seen at: from
/// the initial belief, a collector (cycling over the MDP heuristic,
/// Densest and Closest, each with random moves of probability
/// `explore_probability`) drives the robot and the filter is updated with
/// `not seen` at every step, for `horizon` steps or until `not seen` is
/// impossible. Until the person is found the belief depends only on the
/// robot's path, so these are the beliefs the belief MDP can reach without
/// ending; no person is simulated.
///
/// # Errors
/// The filter's errors other than an impossible `not seen`.
pub fn search_beliefs(
    model: &PeopleFinding,
    search: &SearchSettings,
    closest_min_ratio: f64,
    seed: u64,
) -> Result<Vec<(usize, Vec<f64>)>, ScenarioError> {
    use rand::Rng;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut out = Vec::new();
    for e in 0..3 * search.episodes {
        let mut collector: Box<dyn Controller<usize> + '_> = match e % 3 {
            0 => Box::new(MostLikely::new(model)),
            1 => Box::new(super::Densest::new(model)),
            _ => Box::new(super::Closest::new(model, closest_min_ratio)),
        };
        let (mut pose, mut belief) = model.initial();
        for _ in 0..search.horizon {
            out.push((pose, belief.clone()));
            let action = if rng.random::<f64>() < search.explore_probability {
                rng.random_range(0..crate::nav::AXES.len())
            } else {
                collector.act(&pose, &belief, &mut rng)
            };
            match belief_filter::filter::step(model, &pose, &belief, action, super::NOT_SEEN) {
                Ok((p, b)) => (pose, belief) = (p, b),
                Err(belief_filter::FilterError::ImpossibleObservation { .. }) => break,
                Err(e) => return Err(e.into()),
            }
        }
    }
    Ok(out)
}

/// Builds (T̃*, R̃*) over `support` and runs at most `backups` backups of
/// value iteration from V = 0: with γ = 1 and −1 per step that is the
/// optimal value over that many steps, a finite-horizon value where some
/// support points would otherwise need thousands of backups
/// (reconstructions with almost no mass in view).
///
/// # Errors
/// Planning failures.
pub fn plan_on_support<C: Compressor>(
    mdp: &BeliefMdp<'_, PeopleFinding, C>,
    support: &VisibleSupport<usize, KnnAverager>,
    backups: usize,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<VisiblePlan, ScenarioError> {
    let params = people_plan_params(backups)?;
    let vmdp = VisibleBeliefMdp::new(mdp, support)?;
    Ok(solve_visible(&vmdp, &params, progress)?)
}

/// The plan parameters of the compressed controllers: at most `backups`
/// backups from V = 0 (see [`plan_on_support`]).
fn people_plan_params(backups: usize) -> Result<Checked<PlanParams>, ScenarioError> {
    Ok(PlanParams {
        max_iterations: backups,
        tolerance: 1e-6,
        ..PlanParams::new(belief_mdp::support::SupportKind::Training, 1)
    }
    .check()?)
}

/// One row of `policy.csv`: a controller's time to find.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TimeToFind {
    /// The controller's name.
    pub controller: String,
    /// Its bases (0: none).
    pub bases: usize,
    /// Trials run.
    pub trials: usize,
    /// Mean steps to find; a trial not found within the horizon counts the
    /// horizon (so the mean is a lower bound when `found_rate < 1`).
    pub mean_time: f64,
    /// Sample standard deviation of the times.
    pub std_time: f64,
    /// 95% confidence interval of the mean, `mean ± 1.96 σ / √n`.
    pub ci95: (f64, f64),
    /// Share of trials in which the person was found.
    pub found_rate: f64,
    /// Controller failures (compressed controllers; 0 otherwise).
    pub failures: usize,
}

impl TimeToFind {
    /// Summarises per-trial times (`None`: not found within `horizon`).
    pub fn new(controller: &str, bases: usize, times: &[Option<usize>], horizon: usize) -> Self {
        let n = times.len() as f64;
        let t: Vec<f64> = times.iter().map(|t| t.unwrap_or(horizon) as f64).collect();
        let mean = t.iter().sum::<f64>() / n;
        let var = if t.len() > 1 {
            t.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)
        } else {
            0.0
        };
        let half = 1.96 * var.sqrt() / n.sqrt();
        Self {
            controller: controller.to_string(),
            bases,
            trials: times.len(),
            mean_time: mean,
            std_time: var.sqrt(),
            ci95: (mean - half, mean + half),
            found_rate: times.iter().filter(|t| t.is_some()).count() as f64 / n,
            failures: 0,
        }
    }
}

/// The time to find of a belief controller over seeded trials
/// ([`belief_mdp::evaluate`]): a trial's time is minus its return; a trial
/// that did not end was not found.
///
/// # Errors
/// Evaluation errors.
pub fn time_to_find<K, F>(
    model: &PeopleFinding,
    name: &str,
    bases: usize,
    factory: F,
    params: &Checked<EvaluationParams>,
) -> Result<TimeToFind, ScenarioError>
where
    K: Controller<usize>,
    F: Fn() -> K + Sync,
{
    let e = evaluate(model, factory, params)?;
    let times: Vec<Option<usize>> = e
        .trials
        .iter()
        .map(|t| t.ended.then_some((-t.reward).round() as usize))
        .collect();
    Ok(TimeToFind::new(name, bases, &times, params.horizon))
}

/// The fully observable bound over the same trials.
pub fn fully_observed_time(
    model: &PeopleFinding,
    params: &Checked<EvaluationParams>,
) -> TimeToFind {
    use rayon::prelude::*;
    let times: Vec<Option<usize>> = (0..params.trials)
        .into_par_iter()
        .map(|i| fully_observed_trial(model, params.seed, i, params.horizon))
        .collect();
    TimeToFind::new("fully observable", 0, &times, params.horizon)
}

/// Where the successors of a compressed controller's T̃* land: the
/// diagnostic of "frozen" beliefs (docs/people.md).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SuccessorStats {
    /// Support points.
    pub points: usize,
    /// (support point, action) pairs with a non-terminal successor.
    pub pairs: usize,
    /// Share of those pairs whose successor holds the same coordinates as
    /// the parent (the same belief, at the pose reached: the belief frozen).
    pub same_belief: f64,
    /// Share whose successor is b̃₀ of the pose reached (back to the start).
    pub to_initial: f64,
    /// Smallest and largest V over the support points.
    pub value_range: (f64, f64),
}

/// [`SuccessorStats`] of a plan on `support` (1-NN: one successor per pair).
pub fn successor_stats(
    support: &VisibleSupport<usize, KnnAverager>,
    plan: &VisiblePlan,
    initial: &[f64],
) -> SuccessorStats {
    use belief_mdp::Averager;
    let t = &plan.tabular;
    let (mut pairs, mut same, mut init) = (0usize, 0usize, 0usize);
    for i in 0..t.n_states() {
        let (_, xi) = support.support_point(i);
        for a in 0..t.n_actions() {
            for (j, p) in t.transitions(i, a) {
                if p <= 0.0 {
                    continue;
                }
                pairs += 1;
                let (_, xj) = support.support_point(j);
                same += usize::from(xj == xi);
                init += usize::from(xj == initial);
                break;
            }
        }
    }
    let v = &plan.solution.values;
    SuccessorStats {
        points: support.n_points(),
        pairs,
        same_belief: same as f64 / pairs.max(1) as f64,
        to_initial: init as f64 / pairs.max(1) as f64,
        value_range: (
            v.iter().copied().fold(f64::INFINITY, f64::min),
            v.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        ),
    }
}

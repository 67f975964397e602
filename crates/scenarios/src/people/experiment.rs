//! The experiment of Figures 19-23: the sample beliefs, the compressed
//! controllers (planned with the robot pose as the visible part) and the
//! time to find of every controller of Figure 22.

use belief_filter::{BeliefSet, CollectParams, Controller, collect_episodes};
use belief_mdp::refine::{VisibleRefinement, refine_visible};
use belief_mdp::support::deduplicate;
use belief_mdp::{
    BeliefMdp, Checked, EvaluationParams, PlanParams, RefineParams, VisibleBeliefMdp,
    VisibleController, VisiblePlan, VisibleSupport, evaluate, solve_visible,
};
use epca::Compressor;
use fvi::{KnnAverager, KnnWeighting};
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

/// The support of a compressed controller: at every robot pose, the same
/// `per_pose` compressed training beliefs (evenly spread over the distinct
/// ones) plus the compressed initial belief, 1-nearest-neighbour within
/// the pose (the paper's variable-resolution representation).
///
/// # Errors
/// No training coordinates, or fvi refusing the points.
pub fn pose_support(
    model: &PeopleFinding,
    training: &[Vec<f64>],
    initial: &[f64],
    per_pose: usize,
) -> Result<VisibleSupport<usize, KnnAverager>, ScenarioError> {
    let distinct = deduplicate(training.to_vec());
    let n = distinct.len();
    let mut points: Vec<Vec<f64>> = if n <= per_pose {
        distinct
    } else {
        (0..per_pose)
            .map(|i| distinct[i * n / per_pose].clone())
            .collect()
    };
    points.push(initial.to_vec());
    let points = deduplicate(points);
    let groups = (0..model.layout().nodes().len())
        .map(|pose| Ok((pose, KnnAverager::new(&points, 1, KnnWeighting::Uniform)?)))
        .collect::<Result<Vec<_>, fvi::FviError>>()?;
    Ok(VisibleSupport::new(groups)?)
}

/// Plans a compressed controller: the support of [`pose_support`], then
/// Table 2 steps 2-4 with the pose as the visible part.
///
/// # Errors
/// Compression or planning failures.
/// Value iteration runs at most `backups` backups from V = 0: with γ = 1 and
/// −1 per step that is the optimal value over that many steps, a finite-
/// horizon value where some support points would otherwise need thousands
/// of backups (reconstructions with almost no mass in view).
pub fn plan_people<C: Compressor>(
    mdp: &BeliefMdp<'_, PeopleFinding, C>,
    training: &[Vec<f64>],
    per_pose: usize,
    backups: usize,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<(VisibleSupport<usize, KnnAverager>, VisiblePlan), ScenarioError> {
    let support = pose_support(mdp.model(), training, mdp.initial_coordinates(), per_pose)?;
    let params = people_plan_params(backups)?;
    let vmdp = VisibleBeliefMdp::new(mdp, &support)?;
    let plan = solve_visible(&vmdp, &params, progress)?;
    Ok((support, plan))
}

/// The plan parameters of the compressed controllers: at most `backups`
/// backups from V = 0 (see [`plan_people`]).
fn people_plan_params(backups: usize) -> Result<Checked<PlanParams>, ScenarioError> {
    Ok(PlanParams {
        max_iterations: backups,
        tolerance: 1e-6,
        ..PlanParams::new(belief_mdp::support::SupportKind::Training, 1)
    }
    .check()?)
}

/// The Refined E-PCA controller (section 7): the support and plan of
/// [`plan_people`] refined by transition disagreement
/// ([`refine_visible`]), new points joining the pose they were seen at.
/// Returns the refined support, its plan and one report per round.
///
/// # Errors
/// Refinement or planning failures.
pub fn refine_people<C: Compressor>(
    mdp: &BeliefMdp<'_, PeopleFinding, C>,
    support: VisibleSupport<usize, KnnAverager>,
    plan: VisiblePlan,
    backups: usize,
    refine: &Checked<RefineParams>,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<VisibleRefinement<usize>, ScenarioError> {
    let params = people_plan_params(backups)?;
    Ok(refine_visible(
        mdp, support, plan, &params, refine, progress,
    )?)
}

/// A 1-nearest-neighbour support from encoded points `[pose group, b̃…]`
/// (as [`belief_mdp::Averager::point`] gives them), one group per robot
/// pose in pose order: how a saved refined support is read back.
///
/// # Errors
/// A pose without points, a point of the wrong group or length, or fvi
/// refusing the points.
pub fn support_from_points(
    model: &PeopleFinding,
    points: &[Vec<f64>],
) -> Result<VisibleSupport<usize, KnnAverager>, ScenarioError> {
    let groups = (0..model.layout().nodes().len())
        .map(|pose| {
            let mine: Vec<&[f64]> = points
                .iter()
                .filter(|p| p.first() == Some(&(pose as f64)))
                .map(|p| &p[1..])
                .collect();
            Ok((pose, KnnAverager::new(&mine, 1, KnnWeighting::Uniform)?))
        })
        .collect::<Result<Vec<_>, fvi::FviError>>()?;
    Ok(VisibleSupport::new(groups)?)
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

/// A compressed controller's time to find, with its failure count.
///
/// # Errors
/// Evaluation errors.
pub fn compressed_time_to_find<C: Compressor>(
    vmdp: &VisibleBeliefMdp<'_, '_, PeopleFinding, C, KnnAverager>,
    values: &[f64],
    name: &str,
    params: &Checked<EvaluationParams>,
) -> Result<TimeToFind, ScenarioError> {
    let controller = VisibleController::new(vmdp, values)?;
    let mut row = time_to_find(
        vmdp.belief_mdp().model(),
        name,
        vmdp.belief_mdp().compressor().n_bases(),
        || controller.clone(),
        params,
    )?;
    let f = controller.failures();
    row.failures = f.failures + f.fallbacks;
    Ok(row)
}

//! Refinement of the support points B̃* by transition disagreement (the
//! "Refined E-PCA" of section 7, Figure 22).
//!
//! The paper adds belief samples "where a statistic predicted from the model
//! disagrees with the statistic computed from experience", using
//! transition-probability disagreement. Here, for a 1-nearest-neighbour (or
//! k-NN) support, a *cell* is the set of beliefs whose nearest support point
//! is b̃*_i. One round:
//!
//! 1. Simulate `episodes` episodes on the real model with the current policy
//!    ([`CompressedController`], exact filtering), recording every step's
//!    compressed belief b̃_t, action a_t and what followed: the next
//!    compressed belief b̃_{t+1}, or the end of the episode (a reset when
//!    γ = 1; with γ < 1 a reset leads to b̃₀, as in [`BeliefMdp`]).
//! 2. For every visited (cell i, action a), compare the *predicted*
//!    distribution over next support points, the built row T̃*(i, a, ·) and
//!    its terminal probability, with the *seen* one, the average of the
//!    averager weights w(·, b̃_{t+1}) over the visits (terminal outcomes
//!    counted apart), by total-variation distance
//!    ½ Σ_j |seen_j − T̃*(i, a, j)| + ½ |seen_end − terminal|.
//! 3. Where a cell with at least `min_visits` visits disagrees by more than
//!    `threshold`, split it: add the mean of the beliefs seen in it as a new
//!    support point (skipped if it coincides with b̃*_i, where the
//!    disagreement comes from compression and no split can help). At most
//!    `max_new_points` per round, largest disagreement first.
//! 4. Rebuild (T̃*, R̃*) over the enlarged set and re-solve.
//!
//! Rounds stop early when no cell is split.
//!
//! [`refine_visible`] does the same with a visible part
//! ([`VisibleSupport`]): a cell is the set of (v, b̃) whose nearest support
//! point is in v's group, its split point the mean of the b̃ seen in it
//! joins that group, and the episodes are played by [`VisibleController`].
//! An episode also ends when the hidden state enters one of the belief
//! MDP's absorbing states (whose mass is terminal in T̃*).

use std::collections::BTreeMap;

use belief_filter::{Controller, FilterError, GenerativeModel, filter};
use epca::Compressor;
use fvi::{Averager, KnnAverager, TabularMdp};
use rayon::prelude::*;

use crate::params::{Checked, PlanParams, RefineParams};
use crate::plan::{Plan, SupportAverager, solve};
use crate::{
    BeliefMdp, BeliefMdpError, CompressedController, VisibleBeliefMdp, VisibleController,
    VisiblePlan, VisibleSupport, solve_visible, trial_rng,
};

/// What one refinement round found.
#[derive(Debug, Clone, PartialEq)]
pub struct RefineRound {
    /// Support points before the round.
    pub points_before: usize,
    /// (cell, action) pairs with enough visits to be judged.
    pub judged: usize,
    /// Largest total-variation disagreement among the judged pairs.
    pub max_disagreement: f64,
    /// Support points added.
    pub added: usize,
    /// V(b̃₀) after re-solving (before, if nothing was added).
    pub value_initial: f64,
}

/// What followed one recorded step.
#[derive(Debug, Clone, PartialEq)]
enum Next {
    Point(Vec<f64>),
    End,
}

/// One recorded step: compressed belief, action, what followed.
type Record = (Vec<f64>, usize, Next);

#[derive(Debug, Default)]
struct CellStats {
    visits: usize,
    seen: BTreeMap<usize, f64>,
    ended: f64,
    sum: Vec<f64>,
}

/// Refines the support of `plan` (see the module documentation) and returns
/// the final plan and one report per round. A grid support is first turned
/// into a k-NN support over the same nodes (k = `plan_params.neighbours`),
/// since splitting cells needs a point set; a k-NN support keeps its
/// metric (between beliefs for [`crate::BeliefKnn`], between coordinates
/// otherwise) when points are added.
///
/// # Errors
/// The errors of [`solve`] when rebuilding, and of the simulated episodes (as
/// [`crate::run_trial`]).
pub fn refine<M, C>(
    mdp: &BeliefMdp<'_, M, C>,
    plan: Plan,
    plan_params: &Checked<PlanParams>,
    params: &Checked<RefineParams>,
) -> Result<(Plan, Vec<RefineRound>), BeliefMdpError>
where
    M: GenerativeModel<Visible = ()>,
    C: Compressor,
{
    let mut plan = match plan.averager {
        SupportAverager::Knn(_) | SupportAverager::Belief(_) => plan,
        SupportAverager::Grid(_) => {
            let points = plan.averager.points();
            solve(mdp, knn(&points, plan_params)?, plan_params)?
        }
    };
    let mut rounds = Vec::new();
    for round in 0..params.rounds {
        let prototype = CompressedController::new(mdp, &plan.averager, plan.values())?;
        let records = simulate(mdp, &prototype, &plain_point(mdp), params, round)?;
        let (judged, max_disagreement, new_points) =
            disagreements(&plan.averager, &plan.tabular, &records, params);
        let points_before = plan.averager.n_points();
        let added = new_points.len();
        if added > 0 {
            let mut points = plan.averager.points();
            points.extend(new_points);
            plan = solve(
                mdp,
                rebuilt(&plan.averager, points, plan_params)?,
                plan_params,
            )?;
        }
        rounds.push(RefineRound {
            points_before,
            judged,
            max_disagreement,
            added,
            value_initial: plan.value_at(mdp.initial_coordinates())?,
        });
        if added == 0 {
            break;
        }
    }
    Ok((plan, rounds))
}

/// A refined support with a visible part and its plan (see
/// [`refine_visible`]).
pub type VisibleRefinement<V> = (
    VisibleSupport<V, KnnAverager>,
    VisiblePlan,
    Vec<RefineRound>,
);

/// [`refine`] with a visible part (see the module documentation): each new
/// point joins the group of the cell it splits, each group keeps its
/// k-NN's k and weighting, and (T̃*, R̃*) is rebuilt over the enlarged
/// support (`progress(done)` after each support point of a rebuild).
/// Support points are only ever added.
///
/// # Errors
/// The errors of [`solve_visible`] when rebuilding, of the simulated
/// episodes (as [`crate::run_trial`]), [`BeliefMdpError::UnknownVisible`]
/// when an episode reaches a visible part without a group, and
/// [`BeliefMdpError::SizeMismatch`] when `plan` does not fit `support`.
pub fn refine_visible<M, C>(
    mdp: &BeliefMdp<'_, M, C>,
    support: VisibleSupport<M::Visible, KnnAverager>,
    plan: VisiblePlan,
    plan_params: &Checked<PlanParams>,
    params: &Checked<RefineParams>,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<VisibleRefinement<M::Visible>, BeliefMdpError>
where
    M: GenerativeModel,
    M::Visible: Send + Sync,
    C: Compressor,
{
    let (mut support, mut plan) = (support, plan);
    let (visible0, _) = mdp.model().initial();
    let mut rounds = Vec::new();
    for round in 0..params.rounds {
        let (judged, max_disagreement, new_points) = {
            let vmdp = VisibleBeliefMdp::new(mdp, &support)?;
            let prototype = VisibleController::new(&vmdp, &plan.solution.values)?;
            let point = |k: &VisibleController<'_, '_, '_, M, C, KnnAverager>, v: &M::Visible| {
                let x = k.coordinates().unwrap_or_else(|| mdp.initial_coordinates());
                support.encode(v, x)
            };
            let records = simulate(mdp, &prototype, &point, params, round)?;
            disagreements(&support, &plan.tabular, &records, params)
        };
        let points_before = support.n_points();
        let added = new_points.len();
        if added > 0 {
            support = with_points(&support, &new_points)?;
            plan = solve_visible(
                &VisibleBeliefMdp::new(mdp, &support)?,
                plan_params,
                progress,
            )?;
        }
        let x0 = support.encode(&visible0, mdp.initial_coordinates())?;
        rounds.push(RefineRound {
            points_before,
            judged,
            max_disagreement,
            added,
            value_initial: support.interpolate(&x0, &plan.solution.values),
        });
        if added == 0 {
            break;
        }
    }
    Ok((support, plan, rounds))
}

/// `support` with the encoded points `[g, b̃…]` added to their groups.
fn with_points<V>(
    support: &VisibleSupport<V, KnnAverager>,
    new_points: &[Vec<f64>],
) -> Result<VisibleSupport<V, KnnAverager>, BeliefMdpError>
where
    V: Clone + PartialEq + std::fmt::Debug + Sync,
{
    let groups = support
        .visibles()
        .iter()
        .enumerate()
        .map(|(g, v)| {
            let old = support.averager(g);
            let mut points: Vec<&[f64]> = (0..old.n_points()).map(|i| old.point(i)).collect();
            points.extend(
                new_points
                    .iter()
                    .filter(|p| p[0] == g as f64)
                    .map(|p| &p[1..]),
            );
            let k = old.k().min(points.len());
            Ok((v.clone(), KnnAverager::new(&points, k, old.weighting())?))
        })
        .collect::<Result<Vec<_>, BeliefMdpError>>()?;
    VisibleSupport::new(groups)
}

/// The averager of `averager`'s kind over `points`: the belief metric stays
/// the belief metric; a coordinate k-NN (or a grid) becomes a coordinate k-NN.
fn rebuilt(
    averager: &SupportAverager,
    points: Vec<Vec<f64>>,
    params: &PlanParams,
) -> Result<SupportAverager, BeliefMdpError> {
    match averager {
        SupportAverager::Belief(b) => {
            let k = params.neighbours.clamp(1, points.len());
            Ok(SupportAverager::Belief(b.with_points(points, k)?))
        }
        SupportAverager::Knn(_) | SupportAverager::Grid(_) => knn(&points, params),
    }
}

fn knn(points: &[Vec<f64>], params: &PlanParams) -> Result<SupportAverager, BeliefMdpError> {
    let k = params.neighbours.clamp(1, points.len());
    Ok(SupportAverager::Knn(fvi::KnnAverager::new(
        points,
        k,
        fvi::KnnWeighting::Uniform,
    )?))
}

/// The support point a plain controller acted on: its coordinates (b̃₀
/// before its first compression).
fn plain_point<'a, M, C, A>(
    mdp: &'a BeliefMdp<'_, M, C>,
) -> impl Fn(&CompressedController<'_, '_, M, C, A>, &()) -> Result<Vec<f64>, BeliefMdpError> + Sync + 'a
where
    M: GenerativeModel<Visible = ()>,
    C: Compressor,
    A: Averager,
{
    |k, ()| {
        Ok(k.coordinates()
            .map_or_else(|| mdp.initial_coordinates().to_vec(), <[f64]>::to_vec))
    }
}

/// Runs the episodes of one round in parallel (clones of `prototype`) and
/// returns their records in episode order; `point` reads the support point
/// a controller acted on at a visible part (an error ends the round).
fn simulate<M, C, K, P>(
    mdp: &BeliefMdp<'_, M, C>,
    prototype: &K,
    point: &P,
    params: &Checked<RefineParams>,
    round: usize,
) -> Result<Vec<Record>, BeliefMdpError>
where
    M: GenerativeModel,
    C: Compressor,
    K: Controller<M::Visible> + Clone + Send + Sync,
    P: Fn(&K, &M::Visible) -> Result<Vec<f64>, BeliefMdpError> + Sync,
{
    let seed = params.seed ^ (round as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    let per_episode: Vec<Vec<Record>> = (0..params.episodes)
        .into_par_iter()
        .map(|e| episode(mdp, prototype.clone(), point, params.horizon, seed, e))
        .collect::<Result<_, _>>()?;
    Ok(per_episode.into_iter().flatten().collect())
}

/// One episode: every step's support point and action, and what followed
/// (the point acted on next, or the end). A step whose successor was never
/// acted on (the last of a truncated episode) is not recorded.
fn episode<M, C, K, P>(
    mdp: &BeliefMdp<'_, M, C>,
    mut controller: K,
    point: &P,
    horizon: usize,
    seed: u64,
    index: usize,
) -> Result<Vec<Record>, BeliefMdpError>
where
    M: GenerativeModel,
    C: Compressor,
    K: Controller<M::Visible>,
    P: Fn(&K, &M::Visible) -> Result<Vec<f64>, BeliefMdpError>,
{
    let model = mdp.model();
    let mut rng = trial_rng(seed, index);
    let (mut visible, mut hidden) = model.sample_initial(&mut rng);
    let mut belief = model.initial().1;
    controller.reset();
    let mut records: Vec<Record> = Vec::new();
    let mut pending: Option<(Vec<f64>, usize)> = None;
    for step in 0..horizon {
        let action = controller.act(&visible, &belief, &mut rng);
        let x = point(&controller, &visible)?;
        if let Some((px, pa)) = pending.take() {
            records.push((px, pa, Next::Point(x.clone())));
        }
        let outcome = model.step(&visible, hidden, action, &mut rng);
        let absorbed = mdp.absorbing().get(outcome.hidden) == Some(&true);
        if absorbed || (outcome.reset && model.discount() >= 1.0) {
            records.push((x, action, Next::End));
            break;
        }
        pending = Some((x, action));
        if outcome.reset {
            // γ < 1: the reset leads to b̃₀, which the next step acts on.
            (visible, hidden) = model.sample_initial(&mut rng);
            belief = model.initial().1;
            controller.reset();
            continue;
        }
        (visible, belief) =
            match filter::step(model, &visible, &belief, action, outcome.observation) {
                Ok(next) => next,
                Err(FilterError::ImpossibleObservation {
                    action,
                    observation,
                }) => {
                    return Err(BeliefMdpError::ImpossibleObservation {
                        trial: index,
                        step,
                        action,
                        observation,
                    });
                }
                Err(e) => return Err(e.into()),
            };
        hidden = outcome.hidden;
    }
    Ok(records)
}

/// Step 2-3 of a round: the number of judged (cell, action) pairs, the
/// largest disagreement and the new points.
fn disagreements<A: Averager>(
    averager: &A,
    tabular: &TabularMdp,
    records: &[Record],
    params: &Checked<RefineParams>,
) -> (usize, f64, Vec<Vec<f64>>) {
    let mut cells: BTreeMap<(usize, usize), CellStats> = BTreeMap::new();
    let mut weights = Vec::new();
    for (x, a, next) in records {
        let i = averager.nearest_point(x);
        let cell = cells.entry((i, *a)).or_default();
        cell.visits += 1;
        if cell.sum.is_empty() {
            cell.sum = vec![0.0; x.len()];
        }
        cell.sum.iter_mut().zip(x).for_each(|(s, v)| *s += v);
        match next {
            Next::End => cell.ended += 1.0,
            Next::Point(y) => {
                averager.weights(y, &mut weights);
                for &(j, w) in &weights {
                    *cell.seen.entry(j).or_insert(0.0) += w;
                }
            }
        }
    }
    let mut judged = 0;
    let mut max_disagreement: f64 = 0.0;
    let mut split: Vec<(f64, usize, Vec<f64>)> = Vec::new();
    for (&(i, a), cell) in &cells {
        if cell.visits < params.min_visits {
            continue;
        }
        judged += 1;
        let n = cell.visits as f64;
        let mut predicted: BTreeMap<usize, f64> = tabular.transitions(i, a).collect();
        let mut tv = (cell.ended / n - tabular.terminal_probability(i, a)).abs();
        for (j, &w) in &cell.seen {
            tv += (w / n - predicted.remove(j).unwrap_or(0.0)).abs();
        }
        tv += predicted.values().sum::<f64>();
        let tv = 0.5 * tv;
        max_disagreement = max_disagreement.max(tv);
        if tv > params.threshold {
            let mean: Vec<f64> = cell.sum.iter().map(|s| s / n).collect();
            let d2: f64 = mean
                .iter()
                .zip(averager.point(i))
                .map(|(p, q)| (p - q) * (p - q))
                .sum();
            if d2 > 1e-18 {
                split.push((tv, i, mean));
            }
        }
    }
    split.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
    let mut new_points: Vec<Vec<f64>> = Vec::new();
    for (_, _, p) in split {
        if new_points.len() >= params.max_new_points {
            break;
        }
        if !new_points.contains(&p) {
            new_points.push(p);
        }
    }
    (judged, max_disagreement, new_points)
}

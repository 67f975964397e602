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

use std::collections::BTreeMap;

use belief_filter::{Controller, FilterError, GenerativeModel, filter};
use epca::Compressor;
use fvi::Averager;
use rayon::prelude::*;

use crate::params::{Checked, PlanParams, RefineParams};
use crate::plan::{Plan, SupportAverager, solve};
use crate::{BeliefMdp, BeliefMdpError, CompressedController, trial_rng};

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
        let records = simulate(mdp, &plan, params, round)?;
        let (judged, max_disagreement, new_points) = disagreements(&plan, &records, params);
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

/// Runs the episodes of one round in parallel and returns their records in
/// episode order.
fn simulate<M, C>(
    mdp: &BeliefMdp<'_, M, C>,
    plan: &Plan,
    params: &Checked<RefineParams>,
    round: usize,
) -> Result<Vec<Record>, BeliefMdpError>
where
    M: GenerativeModel<Visible = ()>,
    C: Compressor,
{
    let prototype = CompressedController::new(mdp, &plan.averager, plan.values())?;
    let seed = params.seed ^ (round as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    let per_episode: Vec<Vec<Record>> = (0..params.episodes)
        .into_par_iter()
        .map(|e| episode(mdp, prototype.clone(), params.horizon, seed, e))
        .collect::<Result<_, _>>()?;
    Ok(per_episode.into_iter().flatten().collect())
}

fn episode<M, C, A>(
    mdp: &BeliefMdp<'_, M, C>,
    mut controller: CompressedController<'_, '_, M, C, A>,
    horizon: usize,
    seed: u64,
    index: usize,
) -> Result<Vec<Record>, BeliefMdpError>
where
    M: GenerativeModel<Visible = ()>,
    C: Compressor,
    A: Averager,
{
    let model = mdp.model();
    let mut rng = trial_rng(seed, index);
    let (_, mut hidden) = model.sample_initial(&mut rng);
    let mut belief = model.initial().1;
    controller.reset();
    let mut records: Vec<Record> = Vec::new();
    for step in 0..horizon {
        let action = controller.act(&(), &belief, &mut rng);
        let x = controller
            .coordinates()
            .map_or_else(|| mdp.initial_coordinates().to_vec(), <[f64]>::to_vec);
        let outcome = model.step(&(), hidden, action, &mut rng);
        if outcome.reset {
            if model.discount() >= 1.0 {
                records.push((x, action, Next::End));
                break;
            }
            records.push((x, action, Next::Point(mdp.initial_coordinates().to_vec())));
            hidden = model.sample_initial(&mut rng).1;
            belief = model.initial().1;
            controller.reset();
            continue;
        }
        belief = match filter::step(model, &(), &belief, action, outcome.observation) {
            Ok(((), b)) => b,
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
        let next = mdp.compress(&belief, Some(&x))?;
        records.push((x, action, Next::Point(next)));
    }
    Ok(records)
}

/// Step 2-3 of a round: the number of judged (cell, action) pairs, the
/// largest disagreement and the new points.
fn disagreements(
    plan: &Plan,
    records: &[Record],
    params: &Checked<RefineParams>,
) -> (usize, f64, Vec<Vec<f64>>) {
    let averager = &plan.averager;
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
        let mut predicted: BTreeMap<usize, f64> = plan.tabular.transitions(i, a).collect();
        let mut tv = (cell.ended / n - plan.tabular.terminal_probability(i, a)).abs();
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

//! The belief-metric plan with every successor's value capped by an upper
//! bound U on V* (the fast informed bound): value iteration on
//!
//! `V_i = max_a  R(r_i, a) + γ Σ_z p(z | r_i, a) min(V_{nn(b'_z)}, U(b'_z))`
//!
//! (eq. 30 with the cap inside), the same rule the capped
//! [`crate::BeliefLookahead`] acts by, so that plan and controller value a
//! posterior alike.
//!
//! Why inside the iteration and not only in the controller: a cap applied
//! to an uncapped plan mixes two value functions, the support values
//! (optimistic where a posterior's nearest support belief is more certain
//! than it) and the bound (loose where the belief is uncertain). Hallway2's
//! controller then met beliefs where an action that leaves the belief as it
//! is ("stay") was worth γ·U(b), more than moving on to the goal, and stayed
//! to the horizon (0.013 against 0.21 without the cap). Inside the iteration
//! a belief that maps to itself is worth γ times its own value, never more
//! than what leaving it earns, and every V_i is at most U at its support
//! belief (the fast informed bound dominates its own one-step lookahead).
//!
//! `min(·, u)` is monotone and 1-Lipschitz, so the capped operator is a
//! γ-contraction like eq. 30 and the iteration converges for γ < 1.
//!
//! [`CapRule::Residual`] carries from the nearest support belief not its
//! value but its residual below the bound, `V_j − U(r_j)`:
//!
//! `V_i = max_a  R(r_i, a) + γ Σ_z p(z | r_i, a) min(U(b'_z) + V_{nn} − U(r_{nn}), U(b'_z))`.
//!
//! The 1-nearest-neighbour averager (section 6, after eq. 35) gives a
//! posterior the value of a support belief that may be more certain than it
//! or hold its mass elsewhere (a corridor cell of the same shape); the bound
//! U(b'_z) is exact in where b'_z's mass is, and only the bound's looseness
//! is taken from the neighbour. Shifting by a fixed vector and `min(·, u)`
//! are both 1-Lipschitz, so this operator is a γ-contraction too.

use std::time::Instant;

use belief_filter::GenerativeModel;
use belief_filter::mdp::QFunction;
use epca::Compressor;
use fvi::{Averager, StopReason, TabularMdp, TabularRow, ViInfo, ViSolution};
use rayon::prelude::*;

use crate::params::{Checked, PlanParams};
use crate::{BeliefKnn, BeliefMdp, BeliefMdpError, Plan, SupportAverager};

/// How a posterior's value is formed from its nearest support beliefs and
/// the upper bound U (module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum CapRule {
    /// `min(V_nn, U(b'))`: the support value, capped.
    #[default]
    Min,
    /// `min(U(b') + V_nn − U(r_nn), U(b'))`: the bound at the posterior,
    /// less the neighbour's residual below the bound.
    Residual,
}

/// One (support point, action) row: the successors' probabilities, caps
/// and nearest support points.
struct CappedRow {
    reward: f64,
    terminal: f64,
    /// `(p, u)`: a posterior of probability p whose value is capped at u.
    successors: Vec<(f64, f64)>,
    /// The k nearest support points of each successor, in order.
    neighbours: Vec<u32>,
}

impl CappedRow {
    /// `R + γ Σ_z p_z min(mean_{j ∈ nn_k(b'_z)} X_j (+ u_z), u_z)`, with
    /// `carried` = X the support values (Min) or their residuals below
    /// the bound (Residual, which adds u_z back).
    fn backup(&self, carried: &[f64], k: usize, gamma: f64, rule: CapRule, floor: f64) -> f64 {
        let future: f64 = self
            .successors
            .iter()
            .zip(self.neighbours.chunks_exact(k))
            .map(|(&(p, u), near)| {
                let x = near.iter().map(|&j| carried[j as usize]).sum::<f64>() / k as f64;
                let v = match rule {
                    CapRule::Min => x,
                    CapRule::Residual => u + x,
                };
                p * v.min(u).max(floor)
            })
            .sum();
        self.reward + gamma * future
    }
}

/// Builds the capped rows over `knn`'s support beliefs and runs the capped
/// value iteration (module docs); `on_row` is called once per row built.
/// The plan's tabular MDP is the uncapped one over the same rows (the
/// successors' probabilities summed per support point), for its size and
/// for [`crate::refine`].
///
/// # Errors
/// γ = 1 (the cap needs a contraction), `upper` not over the model's
/// states, the model failing at a support belief, or fvi refusing the rows.
pub fn solve_capped<M, C>(
    mdp: &BeliefMdp<'_, M, C>,
    knn: BeliefKnn,
    upper: &QFunction,
    params: &Checked<PlanParams>,
    on_row: &(dyn Fn() + Sync),
) -> Result<Plan, BeliefMdpError>
where
    M: GenerativeModel<Visible = ()>,
    C: Compressor,
{
    solve_capped_with(mdp, knn, upper, CapRule::Min, params, on_row)
}

/// [`solve_capped`] with the posterior's value formed by `rule`.
///
/// # Errors
/// As [`solve_capped`].
pub fn solve_capped_with<M, C>(
    mdp: &BeliefMdp<'_, M, C>,
    knn: BeliefKnn,
    upper: &QFunction,
    rule: CapRule,
    params: &Checked<PlanParams>,
    on_row: &(dyn Fn() + Sync),
) -> Result<Plan, BeliefMdpError>
where
    M: GenerativeModel<Visible = ()>,
    C: Compressor,
{
    solve_capped_floored(mdp, knn, upper, rule, f64::NEG_INFINITY, params, on_row)
}

/// [`solve_capped_with`] with every posterior's value raised to at least
/// `floor`, a lower bound on V* (e.g. `min R(s, motion) / (1 − γ)`, what a
/// policy that never ends the episode gets): `max(rule's value, floor)`.
/// Why: the residual rule's `U(b') + V_nn − U(r_nn)` is no average of
/// support values, so nothing keeps it above what any policy achieves; a
/// support point whose posteriors fall back on itself carries the bound's
/// one-step gap g as a residual of −g/(1 − γ). `f64::NEG_INFINITY` is
/// [`solve_capped_with`].
///
/// # Errors
/// As [`solve_capped`], and a NaN `floor`.
pub fn solve_capped_floored<M, C>(
    mdp: &BeliefMdp<'_, M, C>,
    knn: BeliefKnn,
    upper: &QFunction,
    rule: CapRule,
    floor: f64,
    params: &Checked<PlanParams>,
    on_row: &(dyn Fn() + Sync),
) -> Result<Plan, BeliefMdpError>
where
    M: GenerativeModel<Visible = ()>,
    C: Compressor,
{
    if floor.is_nan() {
        return Err(BeliefMdpError::InvalidParameter {
            name: "floor",
            reason: "the value floor is NaN".into(),
        });
    }
    let gamma = mdp.model().discount();
    if gamma >= 1.0 {
        return Err(BeliefMdpError::InvalidParameter {
            name: "cap",
            reason: "capping successor values needs a discount below 1".into(),
        });
    }
    if upper.n_states() != mdp.model().n_hidden() {
        return Err(BeliefMdpError::SizeMismatch {
            what: "upper bound's states vs the model's hidden states",
            expected: mdp.model().n_hidden(),
            found: upper.n_states(),
        });
    }
    let start = Instant::now();
    let n = knn.n_points();
    let k = knn.k();
    let n_actions = mdp.model().n_actions();
    let rows: Vec<CappedRow> = (0..n * n_actions)
        .into_par_iter()
        .map(|row| {
            let t = mdp.exact_transition(&(), knn.belief(row / n_actions), row % n_actions)?;
            on_row();
            let mut neighbours = Vec::with_capacity(t.successors.len() * k);
            let successors = t
                .successors
                .iter()
                .map(|s| {
                    let near = knn.nearest(&s.coordinates);
                    neighbours.extend(near.iter().map(|&j| j as u32));
                    (s.probability, upper.value(&s.coordinates))
                })
                .collect();
            Ok(CappedRow {
                reward: t.reward,
                terminal: t.terminal_probability,
                successors,
                neighbours,
            })
        })
        .collect::<Result<_, BeliefMdpError>>()?;
    let w = 1.0 / k as f64;
    let tabular = TabularMdp::new(
        n,
        n_actions,
        rows.iter()
            .map(|r| TabularRow {
                reward: r.reward,
                transitions: r
                    .neighbours
                    .chunks_exact(k)
                    .zip(&r.successors)
                    .flat_map(|(near, &(p, _))| near.iter().map(move |&j| (j as usize, p * w)))
                    .collect(),
                terminal_probability: r.terminal,
            })
            .collect(),
    )?;
    let build_seconds = start.elapsed().as_secs_f64();
    let start = Instant::now();
    let support_bound: Vec<f64> = match rule {
        CapRule::Min => vec![0.0; n],
        CapRule::Residual => (0..n).map(|j| upper.value(knn.belief(j))).collect(),
    };
    let solution = iterate(&rows, &support_bound, rule, floor, k, gamma, params);
    Ok(Plan {
        averager: SupportAverager::Belief(knn),
        tabular,
        solution,
        build_seconds,
        solve_seconds: start.elapsed().as_secs_f64(),
    })
}

/// Synchronous capped value iteration from V = 0, in parallel over support
/// points; each value is computed by one thread in a fixed order, so the
/// result is the same bit for bit whatever the thread count.
/// `support_bound`: U at each support belief (subtracted from the values
/// carried to a posterior under [`CapRule::Residual`]).
fn iterate(
    rows: &[CappedRow],
    support_bound: &[f64],
    rule: CapRule,
    floor: f64,
    k: usize,
    gamma: f64,
    params: &PlanParams,
) -> ViSolution {
    let n = support_bound.len();
    let n_actions = rows.len() / n.max(1);
    let mut values = vec![0.0; n];
    let mut residual = f64::INFINITY;
    let mut iterations = 0;
    let mut stop = StopReason::MaxIterations;
    while iterations < params.max_iterations {
        let carried: Vec<f64> = match rule {
            CapRule::Min => values.clone(),
            CapRule::Residual => values
                .iter()
                .zip(support_bound)
                .map(|(v, u)| v - u)
                .collect(),
        };
        let next: Vec<f64> = (0..n)
            .into_par_iter()
            .map(|i| {
                rows[i * n_actions..(i + 1) * n_actions]
                    .iter()
                    .map(|r| r.backup(&carried, k, gamma, rule, floor))
                    .fold(f64::NEG_INFINITY, f64::max)
            })
            .collect();
        residual = next
            .iter()
            .zip(&values)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        values = next;
        iterations += 1;
        if residual <= params.tolerance {
            stop = StopReason::Converged;
            break;
        }
    }
    ViSolution {
        values,
        info: ViInfo {
            iterations,
            residual,
            stop,
            error_bound: Some(gamma / (1.0 - gamma) * residual),
        },
    }
}

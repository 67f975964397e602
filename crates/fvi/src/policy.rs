//! Acting on a fitted value function: one-step lookahead from any point,
//! or the greedy action of the nearest support point.

use crate::FviError;
use crate::averager::{Averager, check_query, check_values};
use crate::bellman::check_gamma;
use crate::mdp::ContinuousMdp;
use crate::tabular::ROW_TOLERANCE;

/// The outcome of a one-step lookahead.
#[derive(Debug, Clone, PartialEq)]
pub struct Lookahead {
    /// The action of largest Q value (lowest index on ties).
    pub action: usize,
    /// `Q(x, a)` for every action.
    pub q_values: Vec<f64>,
}

/// Greedy action by one-step lookahead from any point `x`:
/// `Q(x, a) = R(x, a) + γ Σ_{(p, x')} p · V̂(x')` with
/// `V̂(x') = Σ_j w(b̃*_j, x') V(b̃*_j)` from the averager — the bracket of
/// eq. 30 evaluated off the support points with the transition of eq. 36
/// (terminal outcomes contribute zero).
///
/// # Errors
/// The MDP and averager disagree on the dimension, the MDP has no actions,
/// `x` is not `dim()` finite coordinates, `values` not one finite number per
/// support point, γ outside [0, 1], the model fails
/// ([`FviError::LookaheadModel`]) or returns an invalid action model
/// (probabilities must sum to 1 within [`ROW_TOLERANCE`]).
pub fn lookahead<M, A>(
    mdp: &M,
    averager: &A,
    values: &[f64],
    gamma: f64,
    x: &[f64],
) -> Result<Lookahead, FviError>
where
    M: ContinuousMdp + ?Sized,
    A: Averager + ?Sized,
{
    crate::mdp::check_dimensions(mdp, averager)?;
    if mdp.n_actions() == 0 {
        return Err(FviError::NoActions);
    }
    check_gamma(gamma)?;
    check_query(x, averager.dim())?;
    check_values(values, averager.n_points())?;
    let mut weights = Vec::new();
    let mut q_values = Vec::with_capacity(mdp.n_actions());
    for a in 0..mdp.n_actions() {
        let model = mdp
            .action_model(x, a)
            .map_err(|e| FviError::LookaheadModel {
                action: a,
                source: Box::new(e),
            })?;
        model.check(averager.dim(), ROW_TOLERANCE, &|| {
            format!("lookahead, action {a}")
        })?;
        let mut expected = 0.0;
        for (p, next) in &model.successors {
            if *p > 0.0 {
                averager.weights(next, &mut weights);
                let v: f64 = weights.iter().map(|&(j, w)| w * values[j]).sum();
                expected += p * v;
            }
        }
        q_values.push(model.reward + gamma * expected);
    }
    Ok(Lookahead {
        action: argmax(&q_values),
        q_values,
    })
}

/// The greedy action table's entry for the support point nearest to `x`
/// (`actions[i]` is the action of support point `i`, e.g. from
/// [`TabularMdp::greedy_actions`](crate::TabularMdp::greedy_actions)).
///
/// # Errors
/// `x` is not `dim()` finite coordinates, or `actions` is not one per support point.
pub fn nearest_action<A: Averager + ?Sized>(
    averager: &A,
    actions: &[usize],
    x: &[f64],
) -> Result<usize, FviError> {
    if actions.len() != averager.n_points() {
        return Err(FviError::SizeMismatch {
            what: "actions vs support points",
            expected: averager.n_points(),
            found: actions.len(),
        });
    }
    check_query(x, averager.dim())?;
    Ok(actions[averager.nearest_point(x)])
}

/// The index of the largest entry, lowest index on ties.
fn argmax(q: &[f64]) -> usize {
    let mut best = 0;
    for (a, &v) in q.iter().enumerate() {
        if v > q[best] {
            best = a;
        }
    }
    best
}

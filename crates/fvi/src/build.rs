//! Table 2, steps 2-3: the tabular MDP (T̃*, R̃*) over an averager's support points.

use std::sync::atomic::{AtomicUsize, Ordering};

use rayon::prelude::*;

use crate::FviError;
use crate::averager::Averager;
use crate::mdp::ContinuousMdp;
use crate::tabular::{ROW_TOLERANCE, RowAssembler, TabularMdp};

/// Settings of [`build_tabular`].
#[derive(Debug, Clone, PartialEq)]
pub struct BuildParams {
    /// How far an [`ActionModel`](crate::ActionModel)'s successor
    /// probabilities plus terminal probability may be from 1 (default
    /// [`ROW_TOLERANCE`]). Rows are kept as the model gives them, not renormalised.
    pub tolerance: f64,
}

impl Default for BuildParams {
    fn default() -> Self {
        Self {
            tolerance: ROW_TOLERANCE,
        }
    }
}

/// Builds the tabular MDP whose states are the averager's support points
/// `B̃*` (eq. 29).
///
/// For every support point `i` and action `a` (Table 2, steps 2-3):
/// `R̃*(i, a)` is the model's reward (eq. 31-32), and every successor
/// `(p, x')` adds `p · w(b̃*_j, x')` to `T̃*(i, a, j)` for each support point
/// `j` with a non-zero averager weight (eq. 36); duplicate columns are
/// merged and the terminal probability is kept beside the row.
///
/// Runs in parallel over support points on the current rayon pool; each
/// row is computed by one thread in a fixed order, so the result is the
/// same bit for bit whatever the number of threads. When several points
/// fail, the error of the lowest point (then action) is returned.
///
/// # Errors
/// The MDP and averager disagree on the dimension, the MDP has no actions,
/// the tolerance is negative or not finite, the model fails
/// ([`FviError::Model`], with point and action), or an action model is
/// invalid: non-finite reward, negative or non-finite probability, terminal
/// probability outside [0, 1], a successor of the wrong length or with a
/// non-finite coordinate, or probabilities that do not sum to 1.
pub fn build_tabular<M, A>(
    mdp: &M,
    averager: &A,
    params: &BuildParams,
) -> Result<TabularMdp, FviError>
where
    M: ContinuousMdp + ?Sized,
    A: Averager + ?Sized,
{
    build_tabular_observed(mdp, averager, params, &|_| {})
}

/// [`build_tabular`] calling `progress(done)` after each support point,
/// where `done` counts the points finished so far (from any thread, so calls
/// may interleave; every count from 1 to `n_points()` is passed once when
/// the build succeeds). The result does not depend on the observer.
///
/// # Errors
/// As [`build_tabular`].
pub fn build_tabular_observed<M, A>(
    mdp: &M,
    averager: &A,
    params: &BuildParams,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<TabularMdp, FviError>
where
    M: ContinuousMdp + ?Sized,
    A: Averager + ?Sized,
{
    crate::mdp::check_dimensions(mdp, averager)?;
    let n_actions = mdp.n_actions();
    if n_actions == 0 {
        return Err(FviError::NoActions);
    }
    if !(params.tolerance.is_finite() && params.tolerance >= 0.0) {
        return Err(FviError::Parameter {
            name: "tolerance",
            value: params.tolerance.to_string(),
            reason: "must be a finite number >= 0",
        });
    }
    let n_states = averager.n_points();
    let done = AtomicUsize::new(0);
    let blocks: Vec<Result<RowAssembler, FviError>> = (0..n_states)
        .into_par_iter()
        .map_init(
            || (Vec::new(), Vec::new()),
            |(weights, entries), i| {
                let mut block = RowAssembler::with_capacity(n_actions, 0);
                for a in 0..n_actions {
                    let (reward, terminal) =
                        point_row(mdp, averager, params.tolerance, i, a, weights, entries)?;
                    block.push(reward, entries, terminal);
                }
                progress(done.fetch_add(1, Ordering::Relaxed) + 1);
                Ok(block)
            },
        )
        .collect();
    let mut all = RowAssembler::with_capacity(n_states * n_actions, 0);
    for block in blocks {
        all.append(block?);
    }
    Ok(all.finish(n_states, n_actions))
}

/// Evaluates the model at support point `i` for action `a`, checks it, and
/// fills `entries` with the unmerged `(j, p · w_j(x'))` pairs; returns the
/// reward and the terminal probability.
fn point_row<M, A>(
    mdp: &M,
    averager: &A,
    tolerance: f64,
    i: usize,
    a: usize,
    weights: &mut Vec<(usize, f64)>,
    entries: &mut Vec<(usize, f64)>,
) -> Result<(f64, f64), FviError>
where
    M: ContinuousMdp + ?Sized,
    A: Averager + ?Sized,
{
    let model = mdp
        .action_model(averager.point(i), a)
        .map_err(|e| FviError::Model {
            point: i,
            action: a,
            source: Box::new(e),
        })?;
    let location = || format!("support point {i}, action {a}");
    model.check(averager.dim(), tolerance, &location)?;
    entries.clear();
    for (p, next) in &model.successors {
        if *p > 0.0 {
            averager.weights(next, weights);
            entries.extend(weights.iter().map(|&(j, w)| (j, p * w)));
        }
    }
    Ok((model.reward, model.terminal_probability))
}

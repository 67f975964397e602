//! Table 2, steps 2-3: the tabular MDP (T̃*, R̃*) over an averager's support points.

use std::ops::Range;
use std::sync::atomic::{AtomicUsize, Ordering};

use rayon::prelude::*;

use crate::FviError;
use crate::averager::Averager;
use crate::mdp::ContinuousMdp;
use crate::tabular::{ROW_TOLERANCE, RowAssembler, TabularMdp, TabularPart};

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
    check_build(mdp, params)?;
    let n_actions = mdp.n_actions();
    let n_states = averager.n_points();
    let rows = build_rows(mdp, averager, params, 0..n_states, progress)?;
    Ok(rows.finish(n_states, n_actions))
}

/// The rows of the support points in `points` only, as [`build_tabular`]
/// computes them: one process's share of a build split across processes
/// (belief-mdp's distributed build). [`TabularMdp::from_parts`] joins the
/// parts of `0..n_points()` into the tabular MDP [`build_tabular`] returns,
/// bit for bit, since every row is computed alone and in a fixed order.
/// `progress(done)` counts the points of this part.
///
/// # Errors
/// As [`build_tabular`]; a range past `n_points()` is
/// [`FviError::SizeMismatch`].
pub fn build_tabular_part<M, A>(
    mdp: &M,
    averager: &A,
    params: &BuildParams,
    points: Range<usize>,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<TabularPart, FviError>
where
    M: ContinuousMdp + ?Sized,
    A: Averager + ?Sized,
{
    crate::mdp::check_dimensions(mdp, averager)?;
    if points.end > averager.n_points() || points.start > points.end {
        return Err(FviError::SizeMismatch {
            what: "end of a part's support points vs support points",
            expected: averager.n_points(),
            found: points.end,
        });
    }
    check_build(mdp, params)?;
    let rows = build_rows(mdp, averager, params, points.clone(), progress)?;
    Ok(rows.into_part(points))
}

/// The checks of [`build_tabular_observed`] that need no support point.
fn check_build<M: ContinuousMdp + ?Sized>(mdp: &M, params: &BuildParams) -> Result<(), FviError> {
    if mdp.n_actions() == 0 {
        return Err(FviError::NoActions);
    }
    if !(params.tolerance.is_finite() && params.tolerance >= 0.0) {
        return Err(FviError::InvalidParameter {
            name: "tolerance",
            value: params.tolerance.to_string(),
            reason: "must be a finite number >= 0",
        });
    }
    Ok(())
}

/// The rows of `points`, in parallel over the points, joined in point
/// order (the error of the lowest failing point, then action).
fn build_rows<M, A>(
    mdp: &M,
    averager: &A,
    params: &BuildParams,
    points: Range<usize>,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<RowAssembler, FviError>
where
    M: ContinuousMdp + ?Sized,
    A: Averager + ?Sized,
{
    let n_actions = mdp.n_actions();
    let done = AtomicUsize::new(0);
    let n_rows = points.len() * n_actions;
    let blocks: Vec<Result<RowAssembler, FviError>> = points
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
    let mut all = RowAssembler::with_capacity(n_rows, 0);
    for block in blocks {
        all.append(block?);
    }
    Ok(all)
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

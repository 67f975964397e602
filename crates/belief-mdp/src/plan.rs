//! From compressed training beliefs to a solved belief MDP: support points
//! and averager, the tabular MDP (T̃*, R̃*) and value iteration (Table 2).

use std::time::Instant;

use belief_filter::GenerativeModel;
use epca::Compressor;
use fvi::{
    ActionModel, Averager, BuildParams, ContinuousMdp, GridAverager, GridMode, KnnAverager,
    KnnWeighting, StopReason, TabularMdp, ViParams, ViSolution, build_tabular, value_iteration,
};

use crate::belief_knn::BeliefSpace;
use crate::params::{Checked, PlanParams};
use crate::support::{self, BoundingBox, SupportKind};
use crate::{BeliefKnn, BeliefMdp, BeliefMdpError};

/// The averager over the support points B̃*: a regular grid, or k nearest
/// neighbours over an arbitrary point set.
#[derive(Debug, Clone, PartialEq)]
pub enum SupportAverager {
    /// A regular grid over the bounding box of the training coordinates.
    Grid(GridAverager),
    /// k-nearest-neighbour over training points (and grid nodes).
    Knn(KnnAverager),
    /// k-nearest-neighbour between reconstructed beliefs ([`BeliefKnn`]).
    Belief(BeliefKnn),
}

impl Averager for SupportAverager {
    fn n_points(&self) -> usize {
        match self {
            Self::Grid(g) => g.n_points(),
            Self::Knn(k) => k.n_points(),
            Self::Belief(b) => b.n_points(),
        }
    }

    fn dim(&self) -> usize {
        match self {
            Self::Grid(g) => g.dim(),
            Self::Knn(k) => k.dim(),
            Self::Belief(b) => b.dim(),
        }
    }

    fn point(&self, i: usize) -> &[f64] {
        match self {
            Self::Grid(g) => g.point(i),
            Self::Knn(k) => k.point(i),
            Self::Belief(b) => b.point(i),
        }
    }

    fn weights(&self, x: &[f64], out: &mut Vec<(usize, f64)>) {
        match self {
            Self::Grid(g) => g.weights(x, out),
            Self::Knn(k) => k.weights(x, out),
            Self::Belief(b) => b.weights(x, out),
        }
    }

    fn nearest_point(&self, x: &[f64]) -> usize {
        match self {
            Self::Grid(g) => g.nearest_point(x),
            Self::Knn(k) => k.nearest_point(x),
            Self::Belief(b) => b.nearest_point(x),
        }
    }
}

impl SupportAverager {
    /// The support points, one vector each.
    pub fn points(&self) -> Vec<Vec<f64>> {
        (0..self.n_points())
            .map(|i| self.point(i).to_vec())
            .collect()
    }

    /// The most averager weights one successor can spread over (for memory
    /// estimates): 1 for a cell grid, 2^d for a multilinear grid over d
    /// non-degenerate axes, k for k nearest neighbours.
    pub fn max_weights(&self) -> usize {
        match self {
            Self::Grid(g) if g.mode() == GridMode::Cell => 1,
            Self::Grid(g) => 1 << g.counts().iter().filter(|&&c| c > 1).count().min(30),
            Self::Knn(k) => k.k(),
            Self::Belief(b) => b.k(),
        }
    }
}

/// A solved belief MDP.
#[derive(Debug, Clone)]
pub struct Plan {
    /// The averager over the support points.
    pub averager: SupportAverager,
    /// The tabular MDP (T̃*, R̃*) over the support points.
    pub tabular: TabularMdp,
    /// V at the support points and how value iteration went.
    pub solution: ViSolution,
    /// Wall-clock seconds spent building the tabular MDP.
    pub build_seconds: f64,
    /// Wall-clock seconds spent in value iteration.
    pub solve_seconds: f64,
}

impl Plan {
    /// V at the support points.
    pub fn values(&self) -> &[f64] {
        &self.solution.values
    }

    /// V at any point, through the averager.
    ///
    /// # Errors
    /// [`BeliefMdpError::Fvi`] for a point of the wrong dimension or not finite.
    pub fn value_at(&self, x: &[f64]) -> Result<f64, BeliefMdpError> {
        Ok(self.averager.try_interpolate(x, &self.solution.values)?)
    }

    /// Whether value iteration certified that the values diverge (γ = 1).
    pub fn is_unbounded(&self) -> bool {
        matches!(self.solution.info.stop, StopReason::Unbounded { .. })
    }
}

/// Builds the averager over B̃* from the compressed training beliefs and
/// b̃₀ (both are inside the grid's bounding box; b̃₀ is added to point sets).
///
/// # Errors
/// No training point, points of different lengths or not finite, a grid
/// budget too small for the dimension, or an averager fvi refuses.
pub fn support_averager(
    training: &[Vec<f64>],
    initial: &[f64],
    params: &Checked<PlanParams>,
) -> Result<SupportAverager, BeliefMdpError> {
    let mut all: Vec<Vec<f64>> = training.to_vec();
    all.push(initial.to_vec());
    let bounds = BoundingBox::of_points(&all)?;
    let grid =
        || -> Result<Vec<usize>, BeliefMdpError> { support::grid_counts(&bounds, params.n_points) };
    let spread = |points: Vec<Vec<f64>>| -> Vec<Vec<f64>> {
        let distinct = support::deduplicate(points);
        let n = distinct.len();
        if n <= params.n_points {
            distinct
        } else {
            (0..params.n_points)
                .map(|i| distinct[i * n / params.n_points].clone())
                .collect()
        }
    };
    let knn = |points: Vec<Vec<f64>>| -> Result<SupportAverager, BeliefMdpError> {
        let k = params.neighbours.min(points.len());
        Ok(SupportAverager::Knn(KnnAverager::new(
            &points,
            k,
            KnnWeighting::Uniform,
        )?))
    };
    match params.support {
        SupportKind::Grid => {
            let counts = grid()?;
            Ok(SupportAverager::Grid(GridAverager::new(
                &bounds.lower,
                &bounds.upper,
                &counts,
                params.grid_mode,
            )?))
        }
        SupportKind::Training => {
            let mut points = spread(training.to_vec());
            points.push(initial.to_vec());
            knn(support::deduplicate(points))
        }
        SupportKind::Both => {
            let mut points = support::grid_points(&bounds, &grid()?);
            points.extend(spread(training.to_vec()));
            points.push(initial.to_vec());
            knn(support::deduplicate(points))
        }
    }
}

/// An upper bound on the bytes the tabular MDP over `n_points` support
/// points takes: `n_points · |A|` rows of at most `(|Z| + 1) · weights`
/// entries of 12 bytes (a `u32` column and an `f64`), plus per-row
/// bookkeeping, plus the training beliefs (`samples · |S|` doubles).
pub fn estimated_bytes(
    n_states: usize,
    n_actions: usize,
    n_observations: usize,
    n_points: usize,
    weights_per_successor: usize,
    samples: usize,
) -> u128 {
    let rows = n_points as u128 * n_actions as u128;
    let entries = rows * (n_observations as u128 + 1) * weights_per_successor as u128;
    entries * 12 + rows * 24 + samples as u128 * n_states as u128 * 8
}

/// Table 2 steps 2-4 on the given support: builds (T̃*, R̃*) with fvi's
/// builder (in parallel, deterministic) and runs value iteration (eq. 30)
/// with the model's discount.
///
/// With the belief metric ([`SupportAverager::Belief`]) a row starts from
/// the support point's reconstructed belief r(b̃*_i) (eq. 28), and each exact
/// posterior (eq. 34-36) goes to its nearest support beliefs directly,
/// without being projected and reconstructed first: the compression enters
/// through the support beliefs only, as in the [`crate::BeliefLookahead`]
/// controller that acts on the plan (and the projections, the costly part
/// of a build, are saved: Tag's build took 356 s with them).
///
/// # Errors
/// The model or compressor failing at a support point, or fvi refusing
/// the tabular MDP or the discount.
pub fn solve<M, C>(
    mdp: &BeliefMdp<'_, M, C>,
    averager: SupportAverager,
    params: &Checked<PlanParams>,
) -> Result<Plan, BeliefMdpError>
where
    M: GenerativeModel<Visible = ()>,
    C: Compressor,
{
    solve_observed(mdp, averager, params, &|| {})
}

/// [`solve`], calling `on_row` once per (support point, action) row built
/// (`n_points · |A|` calls, from the builder's threads: a progress bar's
/// tick); the plan is the same.
///
/// # Errors
/// As [`solve`].
pub fn solve_observed<M, C>(
    mdp: &BeliefMdp<'_, M, C>,
    averager: SupportAverager,
    params: &Checked<PlanParams>,
    on_row: &(dyn Fn() + Sync),
) -> Result<Plan, BeliefMdpError>
where
    M: GenerativeModel<Visible = ()>,
    C: Compressor,
{
    solve_with(mdp, averager, params, on_row, &InOneProcess)
}

/// How the tabular MDP is built: in this process ([`InOneProcess`]) or
/// across ranks ([`crate::distributed`]); the rows are the same bits.
pub(crate) trait TabularBuilder {
    /// Table 2 steps 2-3 over `averager`'s support points.
    fn build<M, A>(&self, mdp: &M, averager: &A) -> Result<TabularMdp, BeliefMdpError>
    where
        M: ContinuousMdp + ?Sized,
        A: Averager + ?Sized;
}

/// fvi's builder, in parallel on this process's rayon pool.
struct InOneProcess;

impl TabularBuilder for InOneProcess {
    fn build<M, A>(&self, mdp: &M, averager: &A) -> Result<TabularMdp, BeliefMdpError>
    where
        M: ContinuousMdp + ?Sized,
        A: Averager + ?Sized,
    {
        Ok(build_tabular(mdp, averager, &BuildParams::default())?)
    }
}

/// [`solve_observed`] with the tabular MDP built by `builder`.
pub(crate) fn solve_with<M, C, B>(
    mdp: &BeliefMdp<'_, M, C>,
    averager: SupportAverager,
    params: &Checked<PlanParams>,
    on_row: &(dyn Fn() + Sync),
    builder: &B,
) -> Result<Plan, BeliefMdpError>
where
    M: GenerativeModel<Visible = ()>,
    C: Compressor,
    B: TabularBuilder,
{
    let start = Instant::now();
    let tabular = match &averager {
        SupportAverager::Belief(knn) => {
            let rows = ObservedRows {
                mdp,
                on_row,
                exact: true,
            };
            builder.build(&rows, &BeliefSpace(knn))?
        }
        _ => {
            let rows = ObservedRows {
                mdp,
                on_row,
                exact: false,
            };
            builder.build(&rows, &averager)?
        }
    };
    let build_seconds = start.elapsed().as_secs_f64();
    let start = Instant::now();
    let params = ViParams::new(mdp.model().discount())
        .tolerance(params.tolerance)
        .max_iterations(params.max_iterations);
    let solution = value_iteration(&tabular, &params)?;
    let solve_seconds = start.elapsed().as_secs_f64();
    Ok(Plan {
        averager,
        tabular,
        solution,
        build_seconds,
        solve_seconds,
    })
}

/// The belief MDP, reporting every row the builder asks for. With `exact`,
/// points are beliefs and successors the exact posteriors
/// ([`BeliefMdp::exact_transition`]); otherwise points and successors are
/// compressed coordinates (eq. 28, 34-36, then eq. 26).
struct ObservedRows<'a, 'b, 'm, M: GenerativeModel, C> {
    mdp: &'a BeliefMdp<'m, M, C>,
    on_row: &'b (dyn Fn() + Sync),
    exact: bool,
}

impl<M, C> ContinuousMdp for ObservedRows<'_, '_, '_, M, C>
where
    M: GenerativeModel<Visible = ()>,
    C: Compressor,
{
    type Error = BeliefMdpError;

    fn dim(&self) -> usize {
        if self.exact {
            self.mdp.model().n_hidden()
        } else {
            self.mdp.dim()
        }
    }

    fn n_actions(&self) -> usize {
        ContinuousMdp::n_actions(self.mdp)
    }

    fn action_model(&self, x: &[f64], action: usize) -> Result<ActionModel, BeliefMdpError> {
        let row = if self.exact {
            self.mdp
                .exact_transition(&(), x, action)
                .map(ActionModel::from)
        } else {
            self.mdp.action_model(x, action)
        };
        (self.on_row)();
        row
    }
}

//! The outer loop of Table 1: random starts, sweeps (B̃ step, U step, and
//! for the normalised link the offset step), stop criteria and the info.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

use crate::batched::{self, Sweep};
use crate::comm::{Collective, SingleProcess, check_message_sizes};
use crate::family::Family;
use crate::model::EpcaData;
use crate::params::{EpcaValidParams, FitInfo, IterationReport, StopReason};
use crate::problem::{Problem, State, half_ridge};
use crate::unbatched;
use crate::{Distributions, EpcaError, EpcaModel, Shard, SparseDistributions};

/// Which implementation of a sweep to run.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Path {
    Batched,
    Unbatched,
}

impl<F: Family> EpcaValidParams<F> {
    /// Fits E-PCA to `data` (Table 1) with the batched, parallel sweep.
    ///
    /// # Errors
    /// [`EpcaError::TooManyBases`] when l exceeds what the data allows;
    /// [`EpcaError::Decomposition`] if a dense solve fails.
    pub fn fit(&self, data: Distributions<'_>) -> Result<EpcaModel<F>, EpcaError> {
        self.fit_with_observer(data, |_| {})
    }

    /// Like [`EpcaValidParams::fit`], calling `observer` after every sweep.
    ///
    /// # Errors
    /// As [`EpcaValidParams::fit`].
    pub fn fit_with_observer(
        &self,
        data: Distributions<'_>,
        observer: impl FnMut(&IterationReport),
    ) -> Result<EpcaModel<F>, EpcaError> {
        run(
            self,
            Problem::new::<F>(data),
            observer,
            Path::Batched,
            None,
            &SingleProcess,
        )
    }

    /// Like [`EpcaValidParams::fit_with_observer`], for data given by its
    /// non-zero entries: nothing of size |S| × n is allocated when the means
    /// matrix is larger than [`EpcaValidParams::max_stored_means`] (it is
    /// then streamed block by block), so a million states fit in memory.
    ///
    /// # Errors
    /// As [`EpcaValidParams::fit`].
    pub fn fit_sparse(
        &self,
        data: &SparseDistributions,
        observer: impl FnMut(&IterationReport),
    ) -> Result<EpcaModel<F>, EpcaError> {
        run(
            self,
            Problem::from_sparse::<F>(data),
            observer,
            Path::Batched,
            None,
            &SingleProcess,
        )
    }

    /// Fits E-PCA across the ranks of `comm`, each calling this with its own
    /// `shard` ([`Shard::read`] or [`Shard::from_sparse`] for its rank):
    /// rank r runs the B̃ step (eq. 26) on its share of the column blocks
    /// and the U step (eq. 27) on its share of the row blocks; B̃ and the
    /// offsets are gathered after the first, U after the second, and block
    /// sums are added in block order across ranks. Every rank returns the
    /// same model, equal bit for bit to [`EpcaValidParams::fit_sparse`] of
    /// the whole data with streamed means (`max_stored_means(0)`; for the
    /// exponential link of eq. 6 stored means give the same bits too),
    /// whatever the number of ranks. The means are always streamed here.
    /// `observer` is called on every rank with the same reports.
    ///
    /// # Errors
    /// As [`EpcaValidParams::fit`]; [`EpcaError::InvalidParameter`] when the
    /// shard was cut for another rank or number of ranks than `comm`'s, or
    /// a message would exceed an MPI count (2³¹ − 1 numbers).
    pub fn fit_distributed(
        &self,
        shard: &Shard,
        comm: &impl Collective,
        observer: impl FnMut(&IterationReport),
    ) -> Result<EpcaModel<F>, EpcaError> {
        let (rank, ranks) = shard.rank_of();
        if (rank, ranks) != (comm.rank(), comm.size()) {
            return Err(EpcaError::InvalidParameter {
                name: "shard",
                reason: format!(
                    "the shard is rank {rank} of {ranks}, but this process is rank {} of {}",
                    comm.rank(),
                    comm.size()
                ),
            });
        }
        let (d, n) = (shard.n_rows(), shard.n_cols());
        check_message_sizes(d, n, self.n_bases())?;
        let p = Problem::from_columns::<F>(d, n, |j| shard.column(j), comm);
        run(&self.streamed(), p, observer, Path::Batched, None, comm)
    }

    /// Like [`EpcaValidParams::fit`], with the first start warm: the bases
    /// and coordinates of `previous` (a fit with one basis fewer to the same
    /// data) plus one new basis and coordinate row drawn as a random start
    /// would draw them; the other `restarts − 1` starts are random. The
    /// lowest penalised objective wins, as always. Fitting l = 1, 2, … this
    /// way starts every fit near the previous optimum, which (with zeros in
    /// the data, where no finite optimum exists) keeps the error table from
    /// rising where a cold start would stall in a worse local minimum.
    ///
    /// # Errors
    /// As [`EpcaValidParams::fit`], and [`EpcaError::SizeMismatch`] when
    /// `previous` has other than l − 1 bases or another data shape.
    pub fn fit_extending(
        &self,
        data: Distributions<'_>,
        previous: &EpcaModel<F>,
    ) -> Result<EpcaModel<F>, EpcaError> {
        let l = self.n_bases();
        let checks = [
            (
                "bases of the warm-start model (l - 1)",
                l - 1,
                crate::Compressor::n_bases(previous),
            ),
            (
                "states of the warm-start model",
                data.n_rows(),
                crate::Compressor::dim(previous),
            ),
            (
                "training distributions of the warm-start model",
                data.n_cols(),
                previous.n_train(),
            ),
        ];
        for (what, expected, found) in checks {
            if expected != found {
                return Err(EpcaError::SizeMismatch {
                    what,
                    expected,
                    found,
                });
            }
        }
        run(
            self,
            Problem::new::<F>(data),
            |_| {},
            Path::Batched,
            Some(previous),
            &SingleProcess,
        )
    }

    /// The straightforward implementation: one column of B̃ or row of U at a
    /// time, sequential, scalar `exp`. Same steps as [`EpcaValidParams::fit`]
    /// (up to rounding); it exists as a reference and a benchmark baseline.
    ///
    /// # Errors
    /// As [`EpcaValidParams::fit`].
    pub fn fit_unbatched(
        &self,
        data: Distributions<'_>,
        observer: impl FnMut(&IterationReport),
    ) -> Result<EpcaModel<F>, EpcaError> {
        run(
            self,
            Problem::new::<F>(data),
            observer,
            Path::Unbatched,
            None,
            &SingleProcess,
        )
    }
}

/// A random start; `store_means` allocates the |S| × n means matrix.
fn initial_state(
    rng: &mut ChaCha8Rng,
    d: usize,
    n: usize,
    l: usize,
    scale: f64,
    store_means: bool,
) -> State {
    let normal = Normal::new(0.0, scale).expect("scale was checked to be finite and > 0");
    let u = (0..d * l).map(|_| normal.sample(rng)).collect();
    let bt = (0..l * n).map(|_| normal.sample(rng)).collect();
    State {
        u,
        bt,
        offsets: vec![0.0; n],
        means: if store_means {
            vec![0.0; d * n]
        } else {
            Vec::new()
        },
    }
}

/// One start; returns the final state, its objective history and stop reason.
fn run_start<F: Family>(
    params: &EpcaValidParams<F>,
    p: &Problem,
    mut st: State,
    restart: usize,
    path: Path,
    observer: &mut dyn FnMut(&IterationReport),
    comm: &dyn Collective,
) -> (State, Vec<f64>, f64, f64, StopReason) {
    let s = Sweep {
        l: params.n_bases(),
        ridge: params.ridge(),
        normalized: params.is_normalized(),
    };
    let ridge_of = |st: &State| half_ridge(&st.u, s.ridge) + half_ridge(&st.bt, s.ridge);
    // Initial objective (and, for footnote 5, optimal initial offsets).
    let mut objective = match path {
        Path::Batched => {
            let (value, sums) = batched::evaluate::<F>(p, &mut st, s, comm);
            if s.normalized {
                value + batched::offset_step::<F>(p, &mut st, &sums, comm)
            } else {
                value
            }
        }
        Path::Unbatched => {
            let mut value = ridge_of(&st);
            if s.normalized {
                unbatched::offset_step::<F>(p, &mut st, s);
            }
            value += unbatched_total::<F>(p, &st, s);
            value
        }
    } + p.dual_constant;
    let mut history = vec![objective];
    let mut stop = StopReason::MaxIterations;
    for iteration in 1..=params.max_iterations() {
        let (columns, rows, mut value) = match path {
            Path::Batched => {
                let (columns, _) = batched::b_step::<F>(p, &mut st, s, comm);
                let u = batched::u_step::<F>(p, &mut st, s, comm);
                let mut value = u.row_total + half_ridge(&st.bt, s.ridge);
                if s.normalized {
                    let own = &u.col_sums[p.cols.clone()];
                    value += batched::offset_step::<F>(p, &mut st, own, comm);
                }
                (columns, u.backtracked, value)
            }
            Path::Unbatched => {
                let (columns, _) = unbatched::b_step::<F>(p, &mut st, s);
                let (row_total, rows) = unbatched::u_step::<F>(p, &mut st, s);
                let mut value = row_total + half_ridge(&st.bt, s.ridge);
                if s.normalized {
                    value += unbatched::offset_step::<F>(p, &mut st, s);
                }
                (columns, rows, value)
            }
        };
        value += p.dual_constant;
        let divergence = value - ridge_of(&st);
        observer(&IterationReport {
            restart,
            iteration,
            objective: value,
            divergence,
            backtracked_columns: columns,
            backtracked_rows: rows,
        });
        let previous = objective;
        objective = value;
        history.push(value);
        if divergence <= params.min_loss() {
            stop = StopReason::MinLoss;
            break;
        }
        if (previous - value).abs() <= params.tolerance() * previous.abs() {
            stop = StopReason::Converged;
            break;
        }
    }
    // Polish the coordinates for the final U (B̃ steps alone, each lowering
    // the objective), so that projecting a training column reproduces them.
    for _ in 0..params.refine_steps() {
        let column_total = match path {
            Path::Batched => batched::b_step::<F>(p, &mut st, s, comm).1,
            Path::Unbatched => unbatched::b_step::<F>(p, &mut st, s).1,
        };
        let value = column_total + half_ridge(&st.u, s.ridge) + p.dual_constant;
        let done = (objective - value).abs() <= 1e-12 * objective.abs();
        objective = value;
        if done {
            break;
        }
    }
    let divergence = objective - ridge_of(&st);
    (st, history, objective, divergence, stop)
}

/// Σ_j column objectives (without ridge on U) by the straightforward path.
fn unbatched_total<F: Family>(p: &Problem, st: &State, s: Sweep) -> f64 {
    let (d, l) = (p.d, s.l);
    let mut total = 0.0;
    for j in 0..p.n {
        let bt_j = &st.bt[j * l..(j + 1) * l];
        for (i, &b) in unbatched::dense(p).column(j).iter().enumerate() {
            let theta = st.offsets[j]
                + bt_j
                    .iter()
                    .enumerate()
                    .map(|(a, &x)| st.u[a * d + i] * x)
                    .sum::<f64>();
            total += F::potential(F::mean(theta)) - b * theta;
        }
    }
    total
}

/// A random start whose first l − 1 bases and coordinate rows are those of
/// `previous` (the new basis and coordinate row stay as drawn).
fn extend_start<F: Family>(
    mut st: State,
    previous: &EpcaModel<F>,
    d: usize,
    n: usize,
    l: usize,
) -> State {
    st.u[..d * (l - 1)].copy_from_slice(previous.basis());
    let old = previous.coordinates();
    for j in 0..n {
        st.bt[j * l..j * l + l - 1].copy_from_slice(&old[j * (l - 1)..(j + 1) * (l - 1)]);
    }
    st.offsets.copy_from_slice(previous.offsets());
    st
}

fn run<F: Family>(
    params: &EpcaValidParams<F>,
    p: Problem<'_>,
    mut observer: impl FnMut(&IterationReport),
    path: Path,
    warm: Option<&EpcaModel<F>>,
    comm: &dyn Collective,
) -> Result<EpcaModel<F>, EpcaError> {
    let (d, n, l) = (p.d, p.n, params.n_bases());
    if l > d {
        return Err(EpcaError::TooManyBases {
            requested: l,
            max: d,
            why: "no more bases than the dimension of the distributions",
        });
    }
    let store_means = path == Path::Batched
        && d.checked_mul(n)
            .and_then(|e| e.checked_mul(size_of::<f64>()))
            .is_some_and(|bytes| bytes <= params.max_stored_means());
    let mut rng = ChaCha8Rng::seed_from_u64(params.seed());
    let mut best: Option<(State, Vec<f64>, f64, f64, StopReason, usize)> = None;
    let mut finals = Vec::with_capacity(params.restarts());
    for restart in 0..params.restarts() {
        let st = initial_state(&mut rng, d, n, l, params.init_scale(), store_means);
        let st = match warm {
            Some(previous) if restart == 0 => extend_start(st, previous, d, n, l),
            _ => st,
        };
        let (st, history, last, divergence, stop) =
            run_start(params, &p, st, restart, path, &mut observer, comm);
        finals.push(last);
        if best.as_ref().is_none_or(|b| last < b.2) {
            best = Some((st, history, last, divergence, stop, restart));
        }
    }
    let (st, history, objective, divergence, stop, best_restart) =
        best.expect("at least one restart ran");
    let info = FitInfo {
        iterations: history.len() - 1,
        objective_history: history,
        objective,
        divergence,
        stop,
        restart_objectives: finals,
        best_restart,
    };
    Ok(EpcaModel::from_fit(EpcaData {
        dim: d,
        n_bases: l,
        normalized: params.is_normalized(),
        ridge: params.ridge(),
        basis: st.u,
        coordinates: st.bt,
        offsets: st.offsets,
        mean_coordinates: Vec::new(),
        info,
    }))
}

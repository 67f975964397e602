//! The data of one fit in the forms the sweeps need: sparse by column and
//! by row (beliefs are mostly zeros), column masses and the constant Σ F*(b).
//! A rank of a distributed fit holds the columns and rows it owns
//! ([`Layout`]); one process owns them all.

use std::ops::Range;

use rayon::prelude::*;

use crate::comm::{Collective, Layout, SingleProcess};
use crate::family::Family;
use crate::{Distributions, SparseDistributions};

/// The data B of a fit, sparse by column (the owned columns) and by row
/// (the owned rows), with the masses and Σ F*(b); `dense` is the caller's
/// dense matrix when there is one (the straightforward path needs it).
pub(crate) struct Problem<'a> {
    pub dense: Option<Distributions<'a>>,
    pub d: usize,
    pub n: usize,
    /// The columns of the B̃ step this rank owns.
    pub cols: Range<usize>,
    /// The rows of the U step this rank owns.
    pub rows: Range<usize>,
    /// m_j = Σ_i b_ij for the owned columns (index j − cols.start).
    pub col_mass: Vec<f64>,
    /// Σ_ij F*(b_ij), so the objective is the divergence itself.
    pub dual_constant: f64,
    /// Every rank's layout, in rank order.
    layouts: Vec<Layout>,
    csc_ptr: Vec<usize>,
    csc_idx: Vec<usize>,
    csc_val: Vec<f64>,
    csr_ptr: Vec<usize>,
    csr_idx: Vec<usize>,
    csr_val: Vec<f64>,
}

impl<'a> Problem<'a> {
    /// From dense data (kept for the straightforward path).
    pub fn new<F: Family>(data: Distributions<'a>) -> Self {
        let mut p = Self::from_sparse::<F>(&SparseDistributions::from_dense(data));
        p.dense = Some(data);
        p
    }

    /// From sparse data, in one process.
    pub fn from_sparse<F: Family>(data: &SparseDistributions) -> Self {
        let (d, n) = (data.n_rows(), data.n_cols());
        Self::from_columns::<F>(d, n, |j| data.column(j), &SingleProcess)
    }

    /// This rank's part of a d × n problem from its own columns
    /// (`column(j)` for j in its [`Layout`] column range): the columns are
    /// kept, and their entries are sent to the ranks owning their rows (an
    /// all-to-all, once per fit), which build the rows they own. F*(0) = 0
    /// for both families, so Σ F*(b) runs over the non-zero entries only;
    /// it is summed column by column in column order on every rank.
    pub fn from_columns<'c, F: Family>(
        d: usize,
        n: usize,
        column: impl Fn(usize) -> (&'c [usize], &'c [f64]),
        comm: &dyn Collective,
    ) -> Self {
        let layouts = Layout::all(d, n, comm.size());
        let Layout { cols, rows } = layouts[comm.rank()].clone();
        let mut send_idx = vec![Vec::new(); layouts.len()];
        let mut send_val = vec![Vec::new(); layouts.len()];
        let mut csc_ptr = Vec::with_capacity(cols.len() + 1);
        let (mut csc_idx, mut csc_val) = (Vec::new(), Vec::new());
        let mut col_mass = Vec::with_capacity(cols.len());
        let mut duals = Vec::with_capacity(cols.len());
        csc_ptr.push(0);
        for j in cols.clone() {
            let (rows_j, values) = column(j);
            let mut mass = 0.0;
            let mut dual = 0.0;
            for (&i, &v) in rows_j.iter().zip(values) {
                dual += F::dual(v);
                csc_idx.push(i);
                csc_val.push(v);
                mass += v;
                let owner = layouts.partition_point(|l| l.rows.end <= i);
                send_idx[owner].extend([i as u64, j as u64]);
                send_val[owner].push(v);
            }
            duals.push(dual);
            col_mass.push(mass);
            csc_ptr.push(csc_idx.len());
        }
        let counts: Vec<usize> = layouts.iter().map(|l| l.cols.len()).collect();
        let mut dual_constant = 0.0;
        for dual in comm.gather(&duals, &counts) {
            dual_constant += dual;
        }
        // The owned rows, filled from the ranks in rank order (so by
        // increasing column within each row, as a transpose in one process).
        let got_idx = comm.exchange_indices(send_idx);
        let got_val = comm.exchange_values(send_val);
        let mut csr_ptr = vec![0usize; rows.len() + 1];
        for pairs in &got_idx {
            for pair in pairs.chunks_exact(2) {
                csr_ptr[pair[0] as usize - rows.start + 1] += 1;
            }
        }
        for i in 0..rows.len() {
            csr_ptr[i + 1] += csr_ptr[i];
        }
        let mut fill = csr_ptr.clone();
        let mut csr_idx = vec![0usize; csr_ptr[rows.len()]];
        let mut csr_val = vec![0.0; csr_ptr[rows.len()]];
        for (pairs, values) in got_idx.iter().zip(&got_val) {
            for (pair, &v) in pairs.chunks_exact(2).zip(values) {
                let i = pair[0] as usize - rows.start;
                csr_idx[fill[i]] = pair[1] as usize;
                csr_val[fill[i]] = v;
                fill[i] += 1;
            }
        }
        Self {
            dense: None,
            d,
            n,
            cols,
            rows,
            col_mass,
            dual_constant,
            layouts,
            csc_ptr,
            csc_idx,
            csc_val,
            csr_ptr,
            csr_idx,
            csr_val,
        }
    }

    /// Every rank's number of owned columns times `per` (the sizes of a
    /// gather of per-column values).
    pub fn col_counts(&self, per: usize) -> Vec<usize> {
        self.layouts.iter().map(|l| per * l.cols.len()).collect()
    }

    /// Every rank's number of owned rows times `per`.
    pub fn row_counts(&self, per: usize) -> Vec<usize> {
        self.layouts.iter().map(|l| per * l.rows.len()).collect()
    }

    /// Every rank's rows, in rank order.
    pub fn row_ranges(&self) -> impl Iterator<Item = Range<usize>> + '_ {
        self.layouts.iter().map(|l| l.rows.clone())
    }

    /// Uᵀ B for the owned columns (l × cols, column-major), from the
    /// sparse columns.
    pub fn ut_b(&self, u: &[f64], l: usize) -> Vec<f64> {
        let d = self.d;
        let mut out = vec![0.0; l * self.cols.len()];
        out.par_chunks_mut(l)
            .enumerate()
            .with_min_len(16)
            .for_each(|(j, o)| {
                for k in self.csc_ptr[j]..self.csc_ptr[j + 1] {
                    let (i, v) = (self.csc_idx[k], self.csc_val[k]);
                    for (a, oa) in o.iter_mut().enumerate() {
                        *oa += v * u[a * d + i];
                    }
                }
            });
        out
    }

    /// B [B̃ᵀ | c] for the owned rows (rows × (l+1), row-major), from the
    /// sparse rows.
    pub fn b_bt_aug(&self, bt: &[f64], offsets: &[f64], l: usize) -> Vec<f64> {
        let mut out = vec![0.0; (l + 1) * self.rows.len()];
        out.par_chunks_mut(l + 1)
            .enumerate()
            .with_min_len(64)
            .for_each(|(i, o)| {
                for k in self.csr_ptr[i]..self.csr_ptr[i + 1] {
                    let (j, v) = (self.csr_idx[k], self.csr_val[k]);
                    for a in 0..l {
                        o[a] += v * bt[j * l + a];
                    }
                    o[l] += v * offsets[j];
                }
            });
        out
    }
}

/// The iterate of a fit.
#[derive(Clone)]
pub(crate) struct State {
    /// U, d × l column-major.
    pub u: Vec<f64>,
    /// B̃, l × n column-major.
    pub bt: Vec<f64>,
    /// Per-column offsets c (normalised link only; zero otherwise).
    pub offsets: Vec<f64>,
    /// f(U B̃ + 1cᵀ), d × n column-major (batched path only).
    pub means: Vec<f64>,
}

impl State {
    /// U (read-only) beside B̃, the offsets and the means, for the half-steps.
    pub(crate) fn split(&mut self) -> (&[f64], &mut [f64], &mut [f64], &mut [f64]) {
        (&self.u, &mut self.bt, &mut self.offsets, &mut self.means)
    }
}

/// (λ/2) ‖x‖².
pub(crate) fn half_ridge(x: &[f64], ridge: f64) -> f64 {
    0.5 * ridge * x.iter().map(|v| v * v).sum::<f64>()
}

pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Backtracking line search on one convex block (the guard of eq. 26/27):
/// tries x_old + t·δ for t = 2^-first, 2^-(first+1), … and accepts the first
/// finite objective ≤ `baseline`. On failure it restores x_old (calling
/// `eval` on it, so side effects such as stored means are consistent) and
/// returns `None` as the step used. `eval` returns the block's penalised
/// objective at its argument. Returns the final objective and the number of
/// halvings of the accepted step.
pub(crate) fn backtrack(
    x: &mut [f64],
    x_old: &[f64],
    delta: &[f64],
    first: i32,
    baseline: f64,
    mut eval: impl FnMut(&[f64]) -> f64,
) -> (f64, Option<i32>) {
    const MAX_HALVINGS: i32 = 30;
    if delta.iter().all(|&v| v == 0.0) {
        x.copy_from_slice(x_old);
        return (eval(x), None);
    }
    for h in first..=MAX_HALVINGS {
        let t = 0.5f64.powi(h);
        for ((xi, &o), &di) in x.iter_mut().zip(x_old).zip(delta) {
            *xi = o + t * di;
        }
        let value = eval(x);
        if value <= baseline {
            return (value, Some(h));
        }
    }
    x.copy_from_slice(x_old);
    (eval(x), None)
}

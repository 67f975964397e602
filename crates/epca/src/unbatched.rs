//! The straightforward sweep: one column of B̃, then one row of U, at a
//! time, each with its own pass over the dense data, scalar exponentials
//! and no parallelism. It computes the same guarded Newton steps as the
//! batched sweep and serves as its reference (tests) and baseline (bench).

use crate::Distributions;
use crate::batched::Sweep;
use crate::family::Family;
use crate::linalg::newton_direction;
use crate::problem::{Problem, State, backtrack, dot, half_ridge};

/// The dense data: the straightforward path is only run by
/// `fit_unbatched`, which takes dense data.
pub(crate) fn dense<'a>(p: &Problem<'a>) -> Distributions<'a> {
    p.dense
        .expect("the straightforward path is only run on dense data")
}

/// Σ F(f(θ)) − b·θ over (θ, b) pairs, each f(θ) into `means`, plus the
/// ridge on `x`: the penalised objective of one column or row.
fn line_objective<F: Family>(
    terms: impl Iterator<Item = (f64, f64)>,
    means: &mut [f64],
    x: &[f64],
    ridge: f64,
) -> f64 {
    let mut value = 0.0;
    for ((theta, b), mean) in terms.zip(means.iter_mut()) {
        *mean = F::mean(theta);
        value += F::potential(*mean) - b * theta;
    }
    value + half_ridge(x, ridge)
}

/// Penalised objective of column j at x = [b̃_j; c_j] and f(θ) into `means`.
pub(crate) fn column_objective<F: Family>(
    p: &Problem,
    u: &[f64],
    s: Sweep,
    j: usize,
    x: &[f64],
    means: &mut [f64],
) -> f64 {
    let (d, l) = (p.d, s.l);
    let b = dense(p).column(j);
    let terms = (0..d).map(|i| {
        (
            x[l] + (0..l).map(|a| u[a * d + i] * x[a]).sum::<f64>(),
            b[i],
        )
    });
    line_objective::<F>(terms, means, &x[..l], s.ridge)
}

/// Penalised objective of row i of U at x and f(θ) into `means`.
pub(crate) fn row_objective<F: Family>(
    p: &Problem,
    st: &State,
    s: Sweep,
    i: usize,
    x: &[f64],
    means: &mut [f64],
) -> f64 {
    let (d, l) = (p.d, s.l);
    let values = dense(p).values();
    let terms = (0..p.n).map(|j| {
        (
            st.offsets[j] + dot(x, &st.bt[j * l..(j + 1) * l]),
            values[j * d + i],
        )
    });
    line_objective::<F>(terms, means, x, s.ridge)
}

/// Hessian Σ_t w_t φ_t φ_tᵀ + λI (row-major k × k) and gradient
/// Σ_t r_t φ_t + λx over `count` terms, `term(t, φ)` writing φ_t and
/// returning (w_t, r_t); the ridge is on the first `x.len()` coordinates:
/// eq. 14 and eq. 20 for a column, eq. 11 and eq. 27 for a row.
fn line_system(
    count: usize,
    k: usize,
    x: &[f64],
    ridge: f64,
    mut term: impl FnMut(usize, &mut [f64]) -> (f64, f64),
) -> (Vec<f64>, Vec<f64>) {
    let mut h = vec![0.0; k * k];
    let mut g = vec![0.0; k];
    let mut phi = vec![0.0; k];
    for t in 0..count {
        let (w, r) = term(t, &mut phi);
        for a in 0..k {
            g[a] += r * phi[a];
            for c in 0..k {
                h[a * k + c] += w * phi[a] * phi[c];
            }
        }
    }
    for (a, &xa) in x.iter().enumerate() {
        h[a * k + a] += ridge;
        g[a] += ridge * xa;
    }
    (h, g)
}

/// Hessian (row-major k × k, k = l or l + 1 with the offset) and gradient
/// of column j's penalised objective at x, given its means f(θ): eq. 14 and
/// eq. 20 plus the ridge (and the offset's row for footnote 5).
pub(crate) fn column_system<F: Family>(
    p: &Problem,
    u: &[f64],
    s: Sweep,
    j: usize,
    x: &[f64],
    means: &[f64],
) -> (Vec<f64>, Vec<f64>) {
    let (d, l) = (p.d, s.l);
    let k = l + usize::from(s.normalized);
    let b = dense(p).column(j);
    line_system(d, k, &x[..l], s.ridge, |i, phi| {
        for (a, pa) in phi.iter_mut().enumerate() {
            *pa = if a < l { u[a * d + i] } else { 1.0 };
        }
        (F::variance(means[i]), means[i] - b[i])
    })
}

/// Hessian (l × l) and gradient of row i's penalised objective at x, given
/// the row's means: eq. 11 and the matrix of eq. 27 plus the ridge.
pub(crate) fn row_system<F: Family>(
    p: &Problem,
    st: &State,
    s: Sweep,
    i: usize,
    x: &[f64],
    means: &[f64],
) -> (Vec<f64>, Vec<f64>) {
    let (d, l) = (p.d, s.l);
    let values = dense(p).values();
    line_system(p.n, l, x, s.ridge, |j, phi| {
        phi.copy_from_slice(&st.bt[j * l..(j + 1) * l]);
        (F::variance(means[j]), means[j] - values[j * d + i])
    })
}

/// Eq. 26 for every column, one at a time. Returns the number of columns
/// that backtracked and Σ_j column objectives.
pub(crate) fn b_step<F: Family>(p: &Problem, st: &mut State, s: Sweep) -> (usize, f64) {
    let (d, l) = (p.d, s.l);
    let k = l + usize::from(s.normalized);
    let mut means = vec![0.0; d];
    let mut backtracked = 0;
    let mut total = 0.0;
    for j in 0..p.n {
        let mut x: Vec<f64> = st.bt[j * l..(j + 1) * l].to_vec();
        x.push(st.offsets[j]);
        let baseline = column_objective::<F>(p, &st.u, s, j, &x, &mut means);
        let (h, g) = column_system::<F>(p, &st.u, s, j, &x, &means);
        let mut delta = vec![0.0; l + 1];
        if let Some(step) = newton_direction(&h, k, &g) {
            delta[..k].copy_from_slice(&step);
        }
        let x_old = x.clone();
        let (value, halvings) = backtrack(&mut x, &x_old, &delta, 0, baseline, |x| {
            column_objective::<F>(p, &st.u, s, j, x, &mut means)
        });
        total += value;
        if halvings != Some(0) {
            backtracked += 1;
        }
        st.bt[j * l..(j + 1) * l].copy_from_slice(&x[..l]);
        st.offsets[j] = x[l];
    }
    (backtracked, total)
}

/// Eq. 27 for every row, one at a time. Returns Σ row objectives and the
/// number of rows that backtracked.
pub(crate) fn u_step<F: Family>(p: &Problem, st: &mut State, s: Sweep) -> (f64, usize) {
    let (d, l) = (p.d, s.l);
    let mut means = vec![0.0; p.n];
    let mut total = 0.0;
    let mut backtracked = 0;
    for i in 0..d {
        let mut x: Vec<f64> = (0..l).map(|a| st.u[a * d + i]).collect();
        let baseline = row_objective::<F>(p, st, s, i, &x, &mut means);
        let (h, g) = row_system::<F>(p, st, s, i, &x, &means);
        let delta = newton_direction(&h, l, &g).unwrap_or_else(|| vec![0.0; l]);
        let x_old = x.clone();
        let (value, halvings) = backtrack(&mut x, &x_old, &delta, 0, baseline, |x| {
            row_objective::<F>(p, st, s, i, x, &mut means)
        });
        if halvings != Some(0) {
            backtracked += 1;
        }
        total += value;
        for (a, &v) in x.iter().enumerate() {
            st.u[a * d + i] = v;
        }
    }
    (total, backtracked)
}

/// The exact offset step of the normalised link, one column at a time.
/// Returns the objective change.
pub(crate) fn offset_step<F: Family>(p: &Problem, st: &mut State, s: Sweep) -> f64 {
    let mut means = vec![0.0; p.d];
    let mut change = 0.0;
    for j in 0..p.n {
        let mut x: Vec<f64> = st.bt[j * s.l..(j + 1) * s.l].to_vec();
        x.push(st.offsets[j]);
        let before = column_objective::<F>(p, &st.u, s, j, &x, &mut means);
        let delta = F::offset_shift(p.col_mass[j], means.iter().sum(), p.d);
        if delta.is_finite() {
            x[s.l] += delta;
            change += column_objective::<F>(p, &st.u, s, j, &x, &mut means) - before;
            st.offsets[j] = x[s.l];
        }
    }
    change
}

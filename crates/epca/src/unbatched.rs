//! The straightforward sweep: one column of B̃, then one row of U, at a
//! time, each with its own pass over the dense data, scalar exponentials
//! and no parallelism. It computes the same guarded Newton steps as the
//! batched sweep and serves as its reference (tests) and baseline (bench).

use crate::batched::Sweep;
use crate::family::Family;
use crate::linalg::newton_direction;
use crate::problem::{Problem, State, backtrack, dot, half_ridge};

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
    let b = p.data.column(j);
    let mut value = 0.0;
    for i in 0..d {
        let mut theta = x[l];
        for a in 0..l {
            theta += u[a * d + i] * x[a];
        }
        means[i] = F::mean(theta);
        value += F::potential(means[i]) - b[i] * theta;
    }
    value + half_ridge(&x[..l], s.ridge)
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
    let values = p.data.values();
    let mut value = 0.0;
    for (j, mean) in means.iter_mut().enumerate().take(p.n) {
        let theta = st.offsets[j] + dot(x, &st.bt[j * l..(j + 1) * l]);
        *mean = F::mean(theta);
        value += F::potential(*mean) - values[j * d + i] * theta;
    }
    value + half_ridge(x, s.ridge)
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
    let b = p.data.column(j);
    let mut h = vec![0.0; k * k];
    let mut g = vec![0.0; k];
    for i in 0..d {
        let w = F::variance(means[i]);
        let r = means[i] - b[i];
        for a in 0..k {
            let ua = if a < l { u[a * d + i] } else { 1.0 };
            g[a] += r * ua;
            for c in 0..k {
                let uc = if c < l { u[c * d + i] } else { 1.0 };
                h[a * k + c] += w * ua * uc;
            }
        }
    }
    for a in 0..l {
        h[a * k + a] += s.ridge;
        g[a] += s.ridge * x[a];
    }
    (h, g)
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
    let values = p.data.values();
    let mut h = vec![0.0; l * l];
    let mut g = vec![0.0; l];
    for j in 0..p.n {
        let w = F::variance(means[j]);
        let r = means[j] - values[j * d + i];
        let bj = &st.bt[j * l..(j + 1) * l];
        for a in 0..l {
            g[a] += r * bj[a];
            for c in 0..l {
                h[a * l + c] += w * bj[a] * bj[c];
            }
        }
    }
    for a in 0..l {
        h[a * l + a] += s.ridge;
        g[a] += s.ridge * x[a];
    }
    (h, g)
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

//! The batched sweep: every half-step of Table 1 is a few GEMMs (faer) over
//! fixed blocks of columns or rows plus tiny l × l solves, in parallel with
//! rayon. Block boundaries do not depend on the thread count and every
//! block's GEMM is sequential, so results are bit-identical whatever the
//! number of threads.
//!
//! Hessians: for column j, Uᵀ D_j U = Σ_i d_ij u_i u_iᵀ (eq. 20) packs into
//! Kᵀ D_{·j}, with K the |S| × l(l+1)/2 row-wise Kronecker product of U with
//! itself; all columns at once are Kᵀ D. The U step (eq. 27) is the same with
//! B̃ᵀ in place of U.

use faer::linalg::matmul::matmul;
use faer::prelude::{Reborrow, ReborrowMut};
use faer::{Accum, MatMut, MatRef, Par};
use rayon::prelude::*;

use crate::family::Family;
use crate::linalg::{newton_direction, packed_kron_columns, packed_len, unpack_into};
use crate::problem::{Problem, State, backtrack, dot, half_ridge};

/// Columns per block in the B̃ step.
const COL_BLOCK: usize = 32;
/// Rows per block in the U step.
const ROW_BLOCK: usize = 128;

/// Settings shared by both half-steps.
#[derive(Clone, Copy)]
pub(crate) struct Sweep {
    pub l: usize,
    pub ridge: f64,
    pub normalized: bool,
}

/// C = Aᵀ B for column-major A (rows × ac) and B (rows × bc), sequentially.
fn at_b(a: &[f64], rows: usize, ac: usize, b: &[f64], bc: usize) -> Vec<f64> {
    let mut out = vec![0.0; ac * bc];
    matmul(
        MatMut::from_column_major_slice_mut(&mut out, ac, bc),
        Accum::Replace,
        MatRef::from_column_major_slice(a, rows, ac).transpose(),
        MatRef::from_column_major_slice(b, rows, bc),
        1.0,
        Par::Seq,
    );
    out
}

/// f(U x[..l] + x[l]) for one column into `out`; returns Σ F(θ).
fn column_means<F: Family>(u: &[f64], l: usize, x: &[f64], out: &mut [f64]) -> f64 {
    F::affine_means(u, &x[..=l], out, None)
}

/// Evaluates the whole state: means = f(U B̃ + 1cᵀ) and the penalised
/// objective (without the constant Σ F*). Also returns column sums of the means.
pub(crate) fn evaluate<F: Family>(p: &Problem, st: &mut State, s: Sweep) -> (f64, Vec<f64>) {
    let (d, l) = (p.d, s.l);
    let utb = p.ut_b(&st.u, l);
    let State {
        u,
        bt,
        offsets,
        means,
    } = st;
    let per_col: Vec<(f64, f64)> = means
        .par_chunks_mut(d)
        .enumerate()
        .map(|(j, col)| {
            let mut x = bt[j * l..(j + 1) * l].to_vec();
            x.push(offsets[j]);
            let pot = column_means::<F>(u, l, &x, col);
            let sum = if F::POTENTIAL_IS_MEAN {
                pot
            } else {
                col.iter().sum()
            };
            let obj = pot - dot(&utb[j * l..(j + 1) * l], &x[..l]) - p.col_mass[j] * x[l];
            (obj, sum)
        })
        .collect();
    let total = per_col.iter().map(|v| v.0).sum::<f64>()
        + half_ridge(&st.u, s.ridge)
        + half_ridge(&st.bt, s.ridge);
    (total, per_col.iter().map(|v| v.1).collect())
}

/// The B̃ half-step: one guarded Newton step (eq. 26) for every column.
/// Returns how many columns backtracked and Σ_j of the columns' penalised
/// objectives (without the ridge on U and Σ F*).
pub(crate) fn b_step<F: Family>(p: &Problem, st: &mut State, s: Sweep) -> (usize, f64) {
    let (d, l) = (p.d, s.l);
    let ps = packed_len(l);
    let q = ps + l + 1;
    // K = [kron(U) | U | 1], d × q; its last l + 1 columns are [U | 1].
    let mut kmat = vec![0.0; d * q];
    packed_kron_columns(&st.u, d, l, &mut kmat[..d * ps]);
    kmat[d * ps..d * (ps + l)].copy_from_slice(&st.u);
    kmat[d * (ps + l)..].fill(1.0);
    let utb = p.ut_b(&st.u, l);
    let State {
        u,
        bt,
        offsets,
        means,
    } = st;
    let u: &[f64] = u;
    bt.par_chunks_mut(l * COL_BLOCK)
        .zip(offsets.par_chunks_mut(COL_BLOCK))
        .zip(means.par_chunks_mut(d * COL_BLOCK))
        .enumerate()
        .map(|(blk, ((bt_c, off_c), m_c))| {
            b_block::<F>(p, s, blk * COL_BLOCK, u, &kmat, &utb, bt_c, off_c, m_c)
        })
        .collect::<Vec<_>>()
        .into_iter()
        .fold((0, 0.0), |(b, v), (bb, vv)| (b + bb, v + vv))
}

#[allow(clippy::too_many_arguments)]
fn b_block<F: Family>(
    p: &Problem,
    s: Sweep,
    j0: usize,
    u: &[f64],
    kmat: &[f64],
    utb: &[f64],
    bt_c: &mut [f64],
    off_c: &mut [f64],
    m_c: &mut [f64],
) -> (usize, f64) {
    let (d, l) = (p.d, s.l);
    let ps = packed_len(l);
    let q = ps + l + 1;
    let cc = off_c.len();
    let k = l + usize::from(s.normalized);
    let uaug = &kmat[d * ps..];
    // Hessian parts from weights D, linear parts from means.
    let (gh, gm) = if F::VARIANCE_IS_MEAN {
        (at_b(kmat, d, q, m_c, cc), None)
    } else {
        let v: Vec<f64> = m_c.iter().map(|&m| F::variance(m)).collect();
        (
            at_b(kmat, d, q, &v, cc),
            Some(at_b(uaug, d, l + 1, m_c, cc)),
        )
    };
    let mut olds = vec![0.0; (l + 1) * cc];
    let mut deltas = vec![0.0; (l + 1) * cc];
    let mut baselines = vec![0.0; cc];
    let mut h = vec![0.0; k * k];
    for jj in 0..cc {
        let j = j0 + jj;
        let ghj = &gh[jj * q..(jj + 1) * q];
        let gmj = match &gm {
            None => &ghj[ps..],
            Some(g) => &g[jj * (l + 1)..(jj + 1) * (l + 1)],
        };
        let x_old = &mut olds[jj * (l + 1)..(jj + 1) * (l + 1)];
        x_old[..l].copy_from_slice(&bt_c[jj * l..(jj + 1) * l]);
        x_old[l] = off_c[jj];
        let utb_j = &utb[j * l..(j + 1) * l];
        let mass = p.col_mass[j];
        let pot = F::potential_sum(&m_c[jj * d..(jj + 1) * d], gmj[l]);
        baselines[jj] =
            pot - dot(utb_j, &x_old[..l]) - mass * x_old[l] + half_ridge(&x_old[..l], s.ridge);
        // Newton system of eq. 26 (plus the offset row for footnote 5).
        unpack_into(&ghj[..ps], l, &mut h, k);
        let mut g = vec![0.0; k];
        for a in 0..l {
            h[a * k + a] += s.ridge;
            g[a] = gmj[a] - utb_j[a] + s.ridge * x_old[a];
        }
        if s.normalized {
            for a in 0..l {
                h[a * k + l] = ghj[ps + a];
                h[l * k + a] = ghj[ps + a];
            }
            h[l * k + l] = ghj[ps + l];
            g[l] = gmj[l] - mass;
        }
        if let Some(step) = newton_direction(&h, k, &g) {
            deltas[jj * (l + 1)..jj * (l + 1) + k].copy_from_slice(&step);
        }
        for a in 0..l {
            bt_c[jj * l + a] = x_old[a] + deltas[jj * (l + 1) + a];
        }
        off_c[jj] = x_old[l] + deltas[jj * (l + 1) + l];
    }
    // Full steps for the whole block (one fused pass per column).
    let mut xaug = vec![0.0; (l + 1) * cc];
    for jj in 0..cc {
        xaug[jj * (l + 1)..jj * (l + 1) + l].copy_from_slice(&bt_c[jj * l..(jj + 1) * l]);
        xaug[jj * (l + 1) + l] = off_c[jj];
    }
    let mut backtracked = 0;
    let mut total = 0.0;
    for jj in 0..cc {
        let j = j0 + jj;
        let utb_j = &utb[j * l..(j + 1) * l];
        let mass = p.col_mass[j];
        let col = &mut m_c[jj * d..(jj + 1) * d];
        let objective = |x: &[f64], pot: f64| {
            pot - dot(utb_j, &x[..l]) - mass * x[l] + half_ridge(&x[..l], s.ridge)
        };
        let x = &mut xaug[jj * (l + 1)..(jj + 1) * (l + 1)];
        let value = objective(x, column_means::<F>(u, l, x, col));
        if value <= baselines[jj] {
            total += value;
            continue;
        }
        backtracked += 1;
        let x_old = &olds[jj * (l + 1)..(jj + 1) * (l + 1)];
        let delta = &deltas[jj * (l + 1)..(jj + 1) * (l + 1)];
        let (value, _) = backtrack(x, x_old, delta, 1, baselines[jj], |x| {
            objective(x, column_means::<F>(u, l, x, col))
        });
        total += value;
        bt_c[jj * l..(jj + 1) * l].copy_from_slice(&x[..l]);
        off_c[jj] = x[l];
    }
    (backtracked, total)
}

/// What the U half-step reports.
pub(crate) struct UStep {
    /// Σ_i of each row's penalised objective (without Σ F*).
    pub row_total: f64,
    /// Column sums of the new means (for the offset step).
    pub col_sums: Vec<f64>,
    /// Rows whose full step was cut back.
    pub backtracked: usize,
}

struct RowBlock {
    new_rows: Vec<f64>,
    objectives: Vec<f64>,
    col_sums: Vec<f64>,
    backtracked: usize,
}

/// The U half-step: one guarded Newton step (eq. 27) for every row of U.
pub(crate) fn u_step<F: Family>(p: &Problem, st: &mut State, s: Sweep) -> UStep {
    let (d, n, l) = (p.d, p.n, s.l);
    let ps = packed_len(l);
    let q = ps + l + 1;
    // Kb = [kron(B̃ᵀ) | B̃ᵀ | 1], n × q.
    let mut kb = vec![0.0; n * q];
    for j in 0..n {
        for a in 0..l {
            kb[(ps + a) * n + j] = st.bt[j * l + a];
        }
    }
    {
        let (kron, rest) = kb.split_at_mut(n * ps);
        packed_kron_columns(&rest[..n * l], n, l, kron);
    }
    kb[n * (ps + l)..].fill(1.0);
    // [B̃; cᵀ], (l+1) × n.
    let mut xaug = vec![0.0; (l + 1) * n];
    for j in 0..n {
        xaug[j * (l + 1)..j * (l + 1) + l].copy_from_slice(&st.bt[j * l..(j + 1) * l]);
        xaug[j * (l + 1) + l] = st.offsets[j];
    }
    let bbt = p.b_bt_aug(&st.bt, &st.offsets, l);
    let u_old = &st.u;
    let view = MatMut::from_column_major_slice_mut(&mut st.means, d, n);
    let blocks: Vec<RowBlock> = view
        .par_row_chunks_mut(ROW_BLOCK)
        .enumerate()
        .map(|(blk, m)| u_block::<F>(p, s, blk * ROW_BLOCK, u_old, &kb, &xaug, &bbt, m))
        .collect();
    let mut out = UStep {
        row_total: 0.0,
        col_sums: vec![0.0; if s.normalized { n } else { 0 }],
        backtracked: 0,
    };
    for (blk, b) in blocks.iter().enumerate() {
        let i0 = blk * ROW_BLOCK;
        for (ii, row) in b.new_rows.chunks_exact(l).enumerate() {
            for (a, &v) in row.iter().enumerate() {
                st.u[a * d + i0 + ii] = v;
            }
        }
        out.row_total += b.objectives.iter().sum::<f64>();
        for (c, v) in out.col_sums.iter_mut().zip(&b.col_sums) {
            *c += v;
        }
        out.backtracked += b.backtracked;
    }
    out
}

fn col_segment<'m>(
    m: &'m mut MatMut<'_, f64, usize, usize, isize, isize>,
    j: usize,
) -> &'m mut [f64] {
    m.rb_mut()
        .col_mut(j)
        .try_as_col_major_mut()
        .expect("column-major storage has unit row stride")
        .as_slice_mut()
}

#[allow(clippy::too_many_arguments)]
fn u_block<F: Family>(
    p: &Problem,
    s: Sweep,
    i0: usize,
    u: &[f64],
    kb: &[f64],
    xaug: &[f64],
    bbt: &[f64],
    mut m: MatMut<'_, f64, usize, usize, isize, isize>,
) -> RowBlock {
    let (d, n, l) = (p.d, p.n, s.l);
    let ps = packed_len(l);
    let q = ps + l + 1;
    let rc = m.nrows();
    let kbr = MatRef::from_column_major_slice(kb, n, q);
    // g = M Kb (rc × q); with non-mean weights, the Hessian part uses V.
    let mut g = vec![0.0; rc * q];
    matmul(
        MatMut::from_column_major_slice_mut(&mut g, rc, q),
        Accum::Replace,
        m.rb(),
        kbr,
        1.0,
        Par::Seq,
    );
    let mut pots = vec![0.0; rc];
    if !F::VARIANCE_IS_MEAN || !F::POTENTIAL_IS_MEAN {
        let mut v = vec![0.0; rc * n];
        for j in 0..n {
            let seg = col_segment(&mut m, j);
            for (ii, &mu) in seg.iter().enumerate() {
                v[j * rc + ii] = F::variance(mu);
                pots[ii] += F::potential(mu);
            }
        }
        if !F::VARIANCE_IS_MEAN {
            matmul(
                MatMut::from_column_major_slice_mut(&mut g[..rc * ps], rc, ps),
                Accum::Replace,
                MatRef::from_column_major_slice(&v, rc, n),
                kbr.subcols(0, ps),
                1.0,
                Par::Seq,
            );
        }
    }
    if F::POTENTIAL_IS_MEAN {
        pots.copy_from_slice(&g[(ps + l) * rc..]);
    }
    let mut olds = vec![0.0; rc * l];
    let mut deltas = vec![0.0; rc * l];
    let mut baselines = vec![0.0; rc];
    let mut h = vec![0.0; l * l];
    let mut packed = vec![0.0; ps];
    let mut grad = vec![0.0; l];
    for ii in 0..rc {
        let i = i0 + ii;
        let x_old = &mut olds[ii * l..(ii + 1) * l];
        for (a, xa) in x_old.iter_mut().enumerate() {
            *xa = u[a * d + i];
        }
        let bb = &bbt[i * (l + 1)..(i + 1) * (l + 1)];
        baselines[ii] = pots[ii] - dot(x_old, &bb[..l]) - bb[l] + half_ridge(x_old, s.ridge);
        for (c, pc) in packed.iter_mut().enumerate() {
            *pc = g[c * rc + ii];
        }
        unpack_into(&packed, l, &mut h, l);
        for a in 0..l {
            h[a * l + a] += s.ridge;
            grad[a] = g[(ps + a) * rc + ii] - bb[a] + s.ridge * x_old[a];
        }
        if let Some(step) = newton_direction(&h, l, &grad) {
            deltas[ii * l..(ii + 1) * l].copy_from_slice(&step);
        }
    }
    // Full steps for the whole block, one fused pass per column segment.
    let mut ublock = vec![0.0; rc * l];
    let mut new_rows = vec![0.0; rc * l];
    for ii in 0..rc {
        for a in 0..l {
            let v = olds[ii * l + a] + deltas[ii * l + a];
            new_rows[ii * l + a] = v;
            ublock[a * rc + ii] = v;
        }
    }
    let mut trial = vec![0.0; rc];
    for j in 0..n {
        let x = &xaug[j * (l + 1)..(j + 1) * (l + 1)];
        F::affine_means(&ublock, x, col_segment(&mut m, j), Some(&mut trial));
    }
    let mut objectives = vec![0.0; rc];
    let mut backtracked = 0;
    let mut theta = vec![0.0; n];
    for ii in 0..rc {
        let bb = &bbt[(i0 + ii) * (l + 1)..(i0 + ii + 1) * (l + 1)];
        let objective =
            |x: &[f64], pot: f64| pot - dot(x, &bb[..l]) - bb[l] + half_ridge(x, s.ridge);
        let x = &mut new_rows[ii * l..(ii + 1) * l];
        let value = objective(x, trial[ii]);
        if value <= baselines[ii] {
            objectives[ii] = value;
            continue;
        }
        backtracked += 1;
        let (value, _) = backtrack(
            x,
            &olds[ii * l..(ii + 1) * l],
            &deltas[ii * l..(ii + 1) * l],
            1,
            baselines[ii],
            |x| {
                for (j, t) in theta.iter_mut().enumerate() {
                    let col = &xaug[j * (l + 1)..(j + 1) * (l + 1)];
                    *t = dot(x, &col[..l]) + col[l];
                }
                let pot = F::means_in_place(&mut theta);
                for (j, &t) in theta.iter().enumerate() {
                    m[(ii, j)] = t;
                }
                objective(x, pot)
            },
        );
        objectives[ii] = value;
    }
    let col_sums = if s.normalized {
        (0..n)
            .map(|j| col_segment(&mut m, j).iter().sum())
            .collect()
    } else {
        Vec::new()
    };
    RowBlock {
        new_rows,
        objectives,
        col_sums,
        backtracked,
    }
}

/// The offset step of the normalised link: c_j ← c_j + δ_j with δ_j the exact
/// minimiser (the reconstruction's mass then equals m_j). Returns the
/// change of the objective (≤ 0).
pub(crate) fn offset_step<F: Family>(p: &Problem, st: &mut State, col_sums: &[f64]) -> f64 {
    let d = p.d;
    let changes: Vec<f64> = st
        .means
        .par_chunks_mut(d)
        .zip(st.offsets.par_iter_mut())
        .enumerate()
        .map(|(j, (col, c))| {
            let mass = p.col_mass[j];
            let old_pot = F::potential_sum(col, col_sums[j]);
            let delta = F::offset_shift(mass, col_sums[j], d);
            if !delta.is_finite() {
                return 0.0;
            }
            let mut sum = 0.0;
            for v in col.iter_mut() {
                *v = F::shift_mean(*v, delta);
                sum += *v;
            }
            *c += delta;
            F::potential_sum(col, sum) - old_pot - mass * delta
        })
        .collect();
    changes.iter().sum()
}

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
//!
//! Each half-step runs on the blocks this rank owns ([`Problem::cols`],
//! [`Problem::rows`]: all of them in one process) and then shares what it
//! updated through the [`Collective`]; block sums are added in block order
//! across ranks, so any number of ranks gives the same bits.

use std::ops::Range;

use faer::linalg::matmul::matmul;
use faer::prelude::{Reborrow, ReborrowMut};
use faer::{Accum, MatMut, MatRef, Par};
use rayon::prelude::*;

use crate::comm::Collective;
use crate::family::Family;
use crate::linalg::{newton_direction_into, packed_kron_columns, packed_len, unpack_into};
use crate::problem::{Problem, State, backtrack, dot, half_ridge};
use crate::vexp::Affine;

/// Columns per block in the B̃ step.
pub(crate) const COL_BLOCK: usize = 32;
/// Rows per block in the U step.
pub(crate) const ROW_BLOCK: usize = 128;
/// Rows per chunk of a column block's passes over U and the means: a chunk
/// of K (ROW_CHUNK × q) and of the block's means (ROW_CHUNK × COL_BLOCK)
/// together take about half of a 1 MiB L2.
const ROW_CHUNK: usize = 1024;

/// Settings shared by both half-steps.
#[derive(Clone, Copy)]
pub(crate) struct Sweep {
    pub l: usize,
    pub ridge: f64,
    pub normalized: bool,
}

/// The row chunks of a column of `d` entries: (first row, rows).
fn row_chunks(d: usize) -> impl Iterator<Item = (usize, usize)> {
    (0..d)
        .step_by(ROW_CHUNK)
        .map(move |r0| (r0, ROW_CHUNK.min(d - r0)))
}

/// Σ F(θ) of one column, θ = U x[..l] + x[l], computed chunk by chunk in
/// the order of [`row_chunks`]. The means go to `out`: the whole column
/// (`d` entries, stored means) or a scratch of `ROW_CHUNK.min(d)` entries
/// reused for every chunk (streamed means); the result is the same bits.
fn column_potential<F: Family>(u: &[f64], d: usize, x: &[f64], out: &mut [f64]) -> f64 {
    let whole = out.len() == d;
    row_chunks(d)
        .map(|(r0, rows)| {
            let dst = if whole {
                &mut out[r0..r0 + rows]
            } else {
                &mut out[..rows]
            };
            F::affine_means(Affine::new(&u[r0..], d, x), dst, None)
        })
        .sum()
}

/// Σ f(θ) of a column whose means [`column_potential`] just wrote to `col`
/// (recomputed chunk by chunk when `col` is a scratch).
fn column_sum<F: Family>(u: &[f64], d: usize, x: &[f64], col: &mut [f64]) -> f64 {
    if col.len() == d {
        return col.iter().sum();
    }
    row_chunks(d)
        .map(|(r0, rows)| {
            F::affine_means(Affine::new(&u[r0..], d, x), &mut col[..rows], None);
            col[..rows].iter().sum::<f64>()
        })
        .sum()
}

/// [b̃_j; c_j] for column j.
fn augmented(bt: &[f64], offsets: &[f64], l: usize, j: usize) -> Vec<f64> {
    let mut x = bt[j * l..(j + 1) * l].to_vec();
    x.push(offsets[j]);
    x
}

/// Runs `f(j, out)` for every owned column j in parallel and collects the
/// results in column order; `out` is column j of the stored means (stored
/// only in one process, where every column is owned), or a scratch of
/// `ROW_CHUNK.min(d)` entries when the means are streamed (`means` empty).
fn for_columns<R: Send>(
    means: &mut [f64],
    d: usize,
    cols: Range<usize>,
    f: impl Fn(usize, &mut [f64]) -> R + Sync + Send,
) -> Vec<R> {
    if means.is_empty() {
        cols.into_par_iter()
            .map_init(|| vec![0.0; ROW_CHUNK.min(d)], |scratch, j| f(j, scratch))
            .collect()
    } else {
        means
            .par_chunks_mut(d)
            .enumerate()
            .map(|(j, col)| f(j, col))
            .collect()
    }
}

/// Evaluates the whole state: means = f(U B̃ + 1cᵀ) (when stored) and the
/// penalised objective (without the constant Σ F*). Also returns column sums
/// of the means of the owned columns.
pub(crate) fn evaluate<F: Family>(
    p: &Problem,
    st: &mut State,
    s: Sweep,
    comm: &dyn Collective,
) -> (f64, Vec<f64>) {
    let (d, l, c0) = (p.d, s.l, p.cols.start);
    let utb = p.ut_b(&st.u, l);
    let (u, bt, offsets, means) = st.split();
    let per_col: Vec<(f64, f64)> = for_columns(means, d, p.cols.clone(), |j, col| {
        let x = augmented(bt, offsets, l, j);
        let jj = j - c0;
        let pot = column_potential::<F>(u, d, &x, col);
        let sum = if F::POTENTIAL_IS_MEAN {
            pot
        } else {
            column_sum::<F>(u, d, &x, col)
        };
        let obj = pot - dot(&utb[jj * l..(jj + 1) * l], &x[..l]) - p.col_mass[jj] * x[l];
        (obj, sum)
    });
    let local: Vec<f64> = per_col.iter().map(|v| v.0).collect();
    let total = comm.gather(&local, &p.col_counts(1)).iter().sum::<f64>()
        + half_ridge(&st.u, s.ridge)
        + half_ridge(&st.bt, s.ridge);
    (total, per_col.iter().map(|v| v.1).collect())
}

/// The B̃ half-step: one guarded Newton step (eq. 26) for every owned
/// column, then B̃ and the offsets gathered from every rank. Returns how
/// many columns backtracked and Σ_j of the columns' penalised objectives
/// (without the ridge on U and Σ F*).
pub(crate) fn b_step<F: Family>(
    p: &Problem,
    st: &mut State,
    s: Sweep,
    comm: &dyn Collective,
) -> (usize, f64) {
    let (d, l) = (p.d, s.l);
    let ps = packed_len(l);
    let q = ps + l + 1;
    // K = [kron(U) | U | 1], d × q; its last l + 1 columns are [U | 1].
    let mut kmat = vec![0.0; d * q];
    packed_kron_columns(&st.u, d, l, &mut kmat[..d * ps]);
    kmat[d * ps..d * (ps + l)].copy_from_slice(&st.u);
    kmat[d * (ps + l)..].fill(1.0);
    let utb = p.ut_b(&st.u, l);
    let own = p.cols.clone();
    let (u, bt, offsets, means) = st.split();
    let mut blocks: Vec<Option<&mut [f64]>> = if means.is_empty() {
        (0..own.len().div_ceil(COL_BLOCK)).map(|_| None).collect()
    } else {
        means.chunks_mut(d * COL_BLOCK).map(Some).collect()
    };
    let results: Vec<(usize, f64)> = bt[own.start * l..own.end * l]
        .par_chunks_mut(l * COL_BLOCK)
        .zip(offsets[own.clone()].par_chunks_mut(COL_BLOCK))
        .zip(blocks.par_iter_mut())
        .enumerate()
        .map(|(blk, ((bt_c, off_c), m_c))| {
            let cols = ColumnBlock {
                j0: own.start + blk * COL_BLOCK,
                bt: bt_c,
                offsets: off_c,
                means: m_c.as_deref_mut(),
            };
            b_block::<F>(p, s, u, &kmat, &utb, cols)
        })
        .collect();
    let mut total = [0.0];
    comm.chain(&mut total, &mut |t| {
        for r in &results {
            t[0] += r.1;
        }
    });
    let backtracked = comm.sum(results.iter().map(|r| r.0 as u64).sum());
    let all_bt = comm.gather(&bt[own.start * l..own.end * l], &p.col_counts(l));
    bt.copy_from_slice(&all_bt);
    let all_offsets = comm.gather(&offsets[own], &p.col_counts(1));
    offsets.copy_from_slice(&all_offsets);
    (backtracked as usize, total[0])
}

/// One block of columns of the B̃ step: its coordinates, offsets and, when
/// stored, its means (d × cc, column-major).
struct ColumnBlock<'a> {
    j0: usize,
    bt: &'a mut [f64],
    offsets: &'a mut [f64],
    means: Option<&'a mut [f64]>,
}

/// Gradient and Hessian parts of one column block, accumulated over the row
/// chunks: `gh` = Kᵀ D (q × cc), `gm` = [U | 1]ᵀ M when D ≠ M, and the
/// potentials Σ_i F(θ_ij).
struct BlockProducts {
    gh: Vec<f64>,
    gm: Option<Vec<f64>>,
    pots: Vec<f64>,
}

/// Kᵀ D and friends for a column block, one row chunk at a time; streamed
/// means are computed per chunk into `scratch` and consumed while in cache.
fn block_products<F: Family>(
    d: usize,
    l: usize,
    u: &[f64],
    kmat: &[f64],
    cols: &ColumnBlock<'_>,
    scratch: &mut [f64],
) -> BlockProducts {
    let ps = packed_len(l);
    let q = ps + l + 1;
    let cc = cols.offsets.len();
    let mut out = BlockProducts {
        gh: vec![0.0; q * cc],
        gm: (!F::VARIANCE_IS_MEAN).then(|| vec![0.0; (l + 1) * cc]),
        pots: vec![0.0; cc],
    };
    let mut weights = if F::VARIANCE_IS_MEAN {
        Vec::new()
    } else {
        vec![0.0; ROW_CHUNK.min(d) * cc]
    };
    let mut x = vec![0.0; l + 1];
    for (r0, rows) in row_chunks(d) {
        let m = match &cols.means {
            Some(m) => MatRef::from_column_major_slice_with_stride(&m[r0..], rows, cc, d),
            None => {
                for jj in 0..cc {
                    x[..l].copy_from_slice(&cols.bt[jj * l..(jj + 1) * l]);
                    x[l] = cols.offsets[jj];
                    let dst = &mut scratch[jj * rows..(jj + 1) * rows];
                    F::affine_means(Affine::new(&u[r0..], d, &x), dst, None);
                }
                MatRef::from_column_major_slice(&scratch[..rows * cc], rows, cc)
            }
        };
        let k = MatRef::from_column_major_slice_with_stride(&kmat[r0..], rows, q, d);
        let gh = MatMut::from_column_major_slice_mut(&mut out.gh, q, cc);
        if let Some(gm) = out.gm.as_mut() {
            for jj in 0..cc {
                for ii in 0..rows {
                    let mu = m[(ii, jj)];
                    weights[jj * rows + ii] = F::variance(mu);
                    out.pots[jj] += F::potential(mu);
                }
            }
            let v = MatRef::from_column_major_slice(&weights[..rows * cc], rows, cc);
            matmul(gh, Accum::Add, k.transpose(), v, 1.0, Par::Seq);
            let gm = MatMut::from_column_major_slice_mut(gm, l + 1, cc);
            let uaug = k.subcols(ps, l + 1);
            matmul(gm, Accum::Add, uaug.transpose(), m, 1.0, Par::Seq);
        } else {
            matmul(gh, Accum::Add, k.transpose(), m, 1.0, Par::Seq);
        }
    }
    if F::POTENTIAL_IS_MEAN {
        // F = f: the potential is the sum of the means, the last row of
        // [U | 1]ᵀ M.
        for jj in 0..cc {
            out.pots[jj] = match &out.gm {
                Some(gm) => gm[jj * (l + 1) + l],
                None => out.gh[jj * q + q - 1],
            };
        }
    }
    out
}

fn b_block<F: Family>(
    p: &Problem,
    s: Sweep,
    u: &[f64],
    kmat: &[f64],
    utb: &[f64],
    mut cols: ColumnBlock<'_>,
) -> (usize, f64) {
    let (d, l) = (p.d, s.l);
    let ps = packed_len(l);
    let q = ps + l + 1;
    let cc = cols.offsets.len();
    // The block's first column within the owned ones (utb, masses).
    let j0 = cols.j0 - p.cols.start;
    let k = l + usize::from(s.normalized);
    let mut scratch = if cols.means.is_none() {
        vec![0.0; ROW_CHUNK.min(d) * cc]
    } else {
        Vec::new()
    };
    let products = block_products::<F>(d, l, u, kmat, &cols, &mut scratch);
    let gh = &products.gh;
    let mut olds = vec![0.0; (l + 1) * cc];
    let mut deltas = vec![0.0; (l + 1) * cc];
    let mut baselines = vec![0.0; cc];
    let mut h = vec![0.0; k * k];
    let mut g = vec![0.0; k];
    let (mut work, mut step) = (vec![0.0; k * k], vec![0.0; k]);
    for jj in 0..cc {
        let j = j0 + jj;
        let ghj = &gh[jj * q..(jj + 1) * q];
        let gmj = match &products.gm {
            None => &ghj[ps..],
            Some(g) => &g[jj * (l + 1)..(jj + 1) * (l + 1)],
        };
        let x_old = &mut olds[jj * (l + 1)..(jj + 1) * (l + 1)];
        x_old[..l].copy_from_slice(&cols.bt[jj * l..(jj + 1) * l]);
        x_old[l] = cols.offsets[jj];
        let utb_j = &utb[j * l..(j + 1) * l];
        let mass = p.col_mass[j];
        baselines[jj] = products.pots[jj] - dot(utb_j, &x_old[..l]) - mass * x_old[l]
            + half_ridge(&x_old[..l], s.ridge);
        // Newton system of eq. 26 (plus the offset row for footnote 5).
        unpack_into(&ghj[..ps], l, &mut h, k);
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
        if newton_direction_into(&h, k, &g, &mut work, &mut step) {
            deltas[jj * (l + 1)..jj * (l + 1) + k].copy_from_slice(&step);
        }
    }
    // Full steps, then the guard, column by column.
    let mut backtracked = 0;
    let mut total = 0.0;
    let mut x = vec![0.0; l + 1];
    for jj in 0..cc {
        let j = j0 + jj;
        let utb_j = &utb[j * l..(j + 1) * l];
        let mass = p.col_mass[j];
        let col: &mut [f64] = match cols.means.as_deref_mut() {
            Some(m) => &mut m[jj * d..(jj + 1) * d],
            None => &mut scratch[..ROW_CHUNK.min(d)],
        };
        let objective = |x: &[f64], pot: f64| {
            pot - dot(utb_j, &x[..l]) - mass * x[l] + half_ridge(&x[..l], s.ridge)
        };
        let x_old = &olds[jj * (l + 1)..(jj + 1) * (l + 1)];
        let delta = &deltas[jj * (l + 1)..(jj + 1) * (l + 1)];
        for ((xa, &o), &da) in x.iter_mut().zip(x_old).zip(delta) {
            *xa = o + da;
        }
        let mut value = objective(&x, column_potential::<F>(u, d, &x, col));
        if value > baselines[jj] {
            backtracked += 1;
            value = backtrack(&mut x, x_old, delta, 1, baselines[jj], |x| {
                objective(x, column_potential::<F>(u, d, x, col))
            })
            .0;
        }
        total += value;
        cols.bt[jj * l..(jj + 1) * l].copy_from_slice(&x[..l]);
        cols.offsets[jj] = x[l];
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

/// The U half-step: one guarded Newton step (eq. 27) for every owned row of
/// U, then U gathered from every rank.
pub(crate) fn u_step<F: Family>(
    p: &Problem,
    st: &mut State,
    s: Sweep,
    comm: &dyn Collective,
) -> UStep {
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
    let inputs = RowInputs {
        u: &st.u,
        kb: &kb,
        xaug: &xaug,
        bbt: &bbt,
    };
    let own = p.rows.clone();
    let blocks: Vec<RowBlock> = if st.means.is_empty() {
        // Streamed: the block's means (rc × n, in L2) from U and B̃.
        (own.start / ROW_BLOCK..own.end.div_ceil(ROW_BLOCK))
            .into_par_iter()
            .map_init(
                || vec![0.0; ROW_BLOCK.min(d) * n],
                |buf, blk| {
                    let i0 = blk * ROW_BLOCK;
                    let rc = ROW_BLOCK.min(own.end - i0);
                    let mut m = MatMut::from_column_major_slice_mut(&mut buf[..rc * n], rc, n);
                    for j in 0..n {
                        let x = &xaug[j * (l + 1)..(j + 1) * (l + 1)];
                        F::affine_means(
                            Affine::new(&st.u[i0..], d, x),
                            col_segment(&mut m, j),
                            None,
                        );
                    }
                    u_block::<F>(p, s, i0, &inputs, m)
                },
            )
            .collect()
    } else {
        MatMut::from_column_major_slice_mut(&mut st.means, d, n)
            .par_row_chunks_mut(ROW_BLOCK)
            .enumerate()
            .map(|(blk, m)| u_block::<F>(p, s, blk * ROW_BLOCK, &inputs, m))
            .collect()
    };
    for (blk, b) in blocks.iter().enumerate() {
        let i0 = own.start + blk * ROW_BLOCK;
        for (ii, row) in b.new_rows.chunks_exact(l).enumerate() {
            for (a, &v) in row.iter().enumerate() {
                st.u[a * d + i0 + ii] = v;
            }
        }
    }
    // [Σ objectives, column sums…], added block by block in block order.
    let mut sums = vec![0.0; 1 + if s.normalized { n } else { 0 }];
    comm.chain(&mut sums, &mut |t| {
        for b in &blocks {
            t[0] += b.objectives.iter().sum::<f64>();
            for (c, v) in t[1..].iter_mut().zip(&b.col_sums) {
                *c += v;
            }
        }
    });
    gather_rows(p, &mut st.u, l, comm);
    let backtracked = comm.sum(blocks.iter().map(|b| b.backtracked as u64).sum());
    UStep {
        row_total: sums[0],
        col_sums: sums.split_off(1),
        backtracked: backtracked as usize,
    }
}

/// U (d × l, column-major) with every rank's rows: each rank sends its rows
/// basis by basis.
fn gather_rows(p: &Problem, u: &mut [f64], l: usize, comm: &dyn Collective) {
    let d = p.d;
    let local: Vec<f64> = (0..l)
        .flat_map(|a| u[a * d + p.rows.start..a * d + p.rows.end].iter().copied())
        .collect();
    let all = comm.gather(&local, &p.row_counts(l));
    let mut rest = &all[..];
    for rows in p.row_ranges() {
        let (part, tail) = rest.split_at(l * rows.len());
        for (a, seg) in part.chunks_exact(rows.len().max(1)).enumerate() {
            u[a * d + rows.start..a * d + rows.end].copy_from_slice(seg);
        }
        rest = tail;
    }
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

/// What every row block of the U step reads: the old U (d × l), Kb =
/// [kron(B̃ᵀ) | B̃ᵀ | 1] (n × q), [B̃; cᵀ] ((l+1) × n) and B [B̃ᵀ | c] (d × (l+1), row-major).
struct RowInputs<'a> {
    u: &'a [f64],
    kb: &'a [f64],
    xaug: &'a [f64],
    bbt: &'a [f64],
}

/// One row block of the U step, `m` its means (rc × n) at the old U.
fn u_block<F: Family>(
    p: &Problem,
    s: Sweep,
    i0: usize,
    inputs: &RowInputs<'_>,
    mut m: MatMut<'_, f64, usize, usize, isize, isize>,
) -> RowBlock {
    let (d, n, l) = (p.d, p.n, s.l);
    let RowInputs { u, kb, xaug, bbt } = *inputs;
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
    let (mut work, mut step) = (vec![0.0; l * l], vec![0.0; l]);
    for ii in 0..rc {
        let i = i0 + ii;
        let x_old = &mut olds[ii * l..(ii + 1) * l];
        for (a, xa) in x_old.iter_mut().enumerate() {
            *xa = u[a * d + i];
        }
        let bb = &bbt[(i - p.rows.start) * (l + 1)..(i - p.rows.start + 1) * (l + 1)];
        baselines[ii] = pots[ii] - dot(x_old, &bb[..l]) - bb[l] + half_ridge(x_old, s.ridge);
        for (c, pc) in packed.iter_mut().enumerate() {
            *pc = g[c * rc + ii];
        }
        unpack_into(&packed, l, &mut h, l);
        for a in 0..l {
            h[a * l + a] += s.ridge;
            grad[a] = g[(ps + a) * rc + ii] - bb[a] + s.ridge * x_old[a];
        }
        if newton_direction_into(&h, l, &grad, &mut work, &mut step) {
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
        let theta = Affine::new(&ublock, rc, x);
        F::affine_means(theta, col_segment(&mut m, j), Some(&mut trial));
    }
    let mut objectives = vec![0.0; rc];
    let mut backtracked = 0;
    let mut theta = vec![0.0; n];
    for ii in 0..rc {
        let i = i0 + ii - p.rows.start;
        let bb = &bbt[i * (l + 1)..(i + 1) * (l + 1)];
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
                // θ_j = c_j + Σ_a x_a b̃_aj, fused in the order of
                // `affine_means`, so a row's means are the same bits as
                // when they are computed column by column.
                for (j, t) in theta.iter_mut().enumerate() {
                    let col = &xaug[j * (l + 1)..(j + 1) * (l + 1)];
                    *t = (0..l).fold(col[l], |acc, a| x[a].mul_add(col[a], acc));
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
/// minimiser (the reconstruction's mass then equals m_j), for the owned
/// columns (`col_sums` theirs), then gathered from every rank. Returns the
/// change of the objective (≤ 0).
pub(crate) fn offset_step<F: Family>(
    p: &Problem,
    st: &mut State,
    col_sums: &[f64],
    comm: &dyn Collective,
) -> f64 {
    let (d, c0) = (p.d, p.cols.start);
    let l = st.u.len() / d;
    let stored = !st.means.is_empty();
    let (u, bt, offsets, means) = st.split();
    let results: Vec<(f64, f64)> = for_columns(means, d, p.cols.clone(), |j, col| {
        let mass = p.col_mass[j - c0];
        let col_sum = col_sums[j - c0];
        let delta = F::offset_shift(mass, col_sum, d);
        if !delta.is_finite() {
            return (0.0, 0.0);
        }
        let potential_change = if stored {
            let old_pot = F::potential_sum(col, col_sum);
            let mut sum = 0.0;
            for v in col.iter_mut() {
                *v = F::shift_mean(*v, delta);
                sum += *v;
            }
            F::potential_sum(col, sum) - old_pot
        } else {
            let mut x = augmented(bt, offsets, l, j);
            let old_pot = if F::POTENTIAL_IS_MEAN {
                col_sum
            } else {
                column_potential::<F>(u, d, &x, col)
            };
            x[l] += delta;
            column_potential::<F>(u, d, &x, col) - old_pot
        };
        (potential_change - mass * delta, delta)
    });
    // (change, δ) of every column, in column order.
    let local: Vec<f64> = results.iter().flat_map(|r| [r.0, r.1]).collect();
    let all = comm.gather(&local, &p.col_counts(2));
    for (c, r) in offsets.iter_mut().zip(all.chunks_exact(2)) {
        *c += r[1];
    }
    all.chunks_exact(2).map(|r| r[0]).sum()
}

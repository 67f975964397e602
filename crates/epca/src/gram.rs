//! The projection's products without the |S| × q table K: for weights w on a
//! block of rows of U (column a at `a * stride`), Σ_i w_i [u_i ⊗ u_i (packed,
//! a ≤ b) | u_i | 1] — what Kᵀ w gives (`linalg::packed_kron_columns`) —
//! computed from U itself, one basis at a time with the l − a + 1 sums of
//! that basis in registers (the number of bases is a const parameter for
//! l ≤ 8, so the loops unroll). U (|S| × l) is read instead of K
//! (|S| × (l(l+1)/2 + l + 1)): at 20,230 states and 6 bases 0.97 MB, which
//! stays in a 1 MiB L2, instead of 4.5 MB from L3 or memory.
//!
//! The callers run it on tiles of [`TILE`] rows right after computing the
//! tile's means, so the tile's rows of U are still in L1.

use pulp::{Arch, Simd, WithSimd};

/// Rows per tile of the projection's passes (l + 2 tiles of 256 f64 take
/// 20 KiB at l = 8: within a 32 KiB L1).
pub(crate) const TILE: usize = 256;

struct Gram<'a> {
    basis: &'a [f64],
    stride: usize,
    l: usize,
    w: &'a [f64],
    hessian: bool,
    acc: &'a mut [f64],
}

impl WithSimd for Gram<'_> {
    type Output = ();

    #[inline(always)]
    fn with_simd<S: Simd>(self, simd: S) {
        let Gram {
            basis,
            stride,
            l,
            w,
            hessian,
            acc,
        } = self;
        macro_rules! fixed {
            ($($n:literal)*) => {
                match l {
                    $($n => gram_fixed::<S, $n>(simd, basis, stride, w, hessian, acc),)*
                    _ => gram_scalar(basis, stride, l, w, hessian, acc),
                }
            };
        }
        fixed!(1 2 3 4 5 6 7 8);
    }
}

#[inline(always)]
fn gram_fixed<S: Simd, const L: usize>(
    simd: S,
    basis: &[f64],
    stride: usize,
    w: &[f64],
    hessian: bool,
    acc: &mut [f64],
) {
    let rows = w.len();
    let (wh, wt) = S::as_simd_f64s(w);
    let n = wh.len();
    let empty: &[S::f64s] = &[];
    let mut cols = [empty; L];
    let mut tails: [&[f64]; L] = [&[]; L];
    for a in 0..L {
        let (h, t) = S::as_simd_f64s(&basis[a * stride..a * stride + rows]);
        cols[a] = &h[..n];
        tails[a] = t;
    }
    let ps = L * (L + 1) / 2;
    if hessian {
        // Row a of the packed Hessian (columns a..L) is paired with row
        // L − 1 − a (columns L − 1 − a..L): L + 1 accumulators a pass, enough
        // independent FMA chains to hide the FMA latency.
        macro_rules! passes {
            ($(($n1:literal, $n2:literal, $a1:literal, $a2:literal)),*) => {{
                $(pair_pass::<S, $n1, $n2>(simd, wh, &cols, $a1, $a2, L, acc);)*
            }};
        }
        match L {
            1 => passes!((1, 0, 0, 0)),
            2 => passes!((2, 1, 0, 1)),
            3 => passes!((3, 1, 0, 2), (2, 0, 1, 1)),
            4 => passes!((4, 1, 0, 3), (3, 2, 1, 2)),
            5 => passes!((5, 1, 0, 4), (4, 2, 1, 3), (3, 0, 2, 2)),
            6 => passes!((6, 1, 0, 5), (5, 2, 1, 4), (4, 3, 2, 3)),
            7 => passes!((7, 1, 0, 6), (6, 2, 1, 5), (5, 3, 2, 4), (4, 0, 3, 3)),
            _ => passes!((8, 1, 0, 7), (7, 2, 1, 6), (6, 3, 2, 5), (5, 4, 3, 4)),
        }
    } else {
        linear_pass::<S, L>(simd, wh, &cols, acc);
    }
    let mut total = simd.splat_f64s(0.0);
    for &v in wh {
        total = simd.add_f64s(total, v);
    }
    acc[lin_index(ps, hessian) + L] += simd.reduce_sum_f64s(total);
    // The rows after the last whole vector, one by one.
    for (i, &wi) in wt.iter().enumerate() {
        let mut idx = 0;
        for a in 0..L {
            let wu = wi * tails[a][i];
            if hessian {
                for tb in &tails[a..] {
                    acc[idx] += wu * tb[i];
                    idx += 1;
                }
            }
            acc[lin_index(ps, hessian) + a] += wu;
        }
        acc[lin_index(ps, hessian) + L] += wi;
    }
}

/// Where row a of the packed (a ≤ b) l × l Hessian starts.
#[inline(always)]
fn row_start(a: usize, l: usize) -> usize {
    a * l - a * a.saturating_sub(1) / 2
}

/// One pass over the tile for rows `a1` (N1 = l − a1 columns) and `a2`
/// (N2 = l − a2 columns; none when N2 = 0) of the packed Hessian and their
/// linear sums: with wu = w ∘ u_a, Σ wu ∘ u_b for b ≥ a and Σ wu.
#[inline(always)]
fn pair_pass<S: Simd, const N1: usize, const N2: usize>(
    simd: S,
    w: &[S::f64s],
    cols: &[&[S::f64s]],
    a1: usize,
    a2: usize,
    l: usize,
    acc: &mut [f64],
) {
    let n = w.len();
    let zero = simd.splat_f64s(0.0);
    let c1: [&[S::f64s]; N1] = std::array::from_fn(|b| &cols[a1 + b][..n]);
    let c2: [&[S::f64s]; N2] = std::array::from_fn(|b| &cols[a2 + b][..n]);
    let mut h1 = [zero; N1];
    let mut h2 = [zero; N2];
    let (mut lin1, mut lin2) = (zero, zero);
    for k in 0..n {
        let wk = w[k];
        let wu1 = simd.mul_f64s(wk, c1[0][k]);
        lin1 = simd.add_f64s(lin1, wu1);
        for b in 0..N1 {
            h1[b] = simd.mul_add_f64s(wu1, c1[b][k], h1[b]);
        }
        if N2 > 0 {
            let wu2 = simd.mul_f64s(wk, c2[0][k]);
            lin2 = simd.add_f64s(lin2, wu2);
            for b in 0..N2 {
                h2[b] = simd.mul_add_f64s(wu2, c2[b][k], h2[b]);
            }
        }
    }
    let ps = l * (l + 1) / 2;
    let r1 = row_start(a1, l);
    for b in 0..N1 {
        acc[r1 + b] += simd.reduce_sum_f64s(h1[b]);
    }
    acc[ps + a1] += simd.reduce_sum_f64s(lin1);
    if N2 > 0 {
        let r2 = row_start(a2, l);
        for b in 0..N2 {
            acc[r2 + b] += simd.reduce_sum_f64s(h2[b]);
        }
        acc[ps + a2] += simd.reduce_sum_f64s(lin2);
    }
}

/// Σ w ∘ u_a for every a, in one pass.
#[inline(always)]
fn linear_pass<S: Simd, const L: usize>(
    simd: S,
    w: &[S::f64s],
    cols: &[&[S::f64s]; L],
    acc: &mut [f64],
) {
    let n = w.len();
    let zero = simd.splat_f64s(0.0);
    let c: [&[S::f64s]; L] = std::array::from_fn(|a| &cols[a][..n]);
    let mut lin = [zero; L];
    for k in 0..n {
        let wk = w[k];
        for a in 0..L {
            lin[a] = simd.mul_add_f64s(wk, c[a][k], lin[a]);
        }
    }
    for a in 0..L {
        acc[a] += simd.reduce_sum_f64s(lin[a]);
    }
}

/// Where the linear part starts in the output: after the packed Hessian
/// when there is one.
#[inline(always)]
fn lin_index(ps: usize, hessian: bool) -> usize {
    if hessian { ps } else { 0 }
}

/// The same sums for any number of bases, scalar.
fn gram_scalar(basis: &[f64], stride: usize, l: usize, w: &[f64], hessian: bool, acc: &mut [f64]) {
    let ps = if hessian { l * (l + 1) / 2 } else { 0 };
    let mut idx = 0;
    for a in 0..l {
        let ua = &basis[a * stride..a * stride + w.len()];
        if hessian {
            for b in a..l {
                let ub = &basis[b * stride..b * stride + w.len()];
                acc[idx] += w
                    .iter()
                    .zip(ua)
                    .zip(ub)
                    .map(|((x, y), z)| x * y * z)
                    .sum::<f64>();
                idx += 1;
            }
        }
        acc[ps + a] += w.iter().zip(ua).map(|(x, y)| x * y).sum::<f64>();
    }
    acc[ps + l] += w.iter().sum::<f64>();
}

/// Adds Σ_i w_i [u_i ⊗ u_i (packed) | u_i | 1] over the `w.len()` rows of
/// `basis` (column a at `a * stride`) to `acc` (l(l+1)/2 + l + 1 entries),
/// or without `hessian` only Σ_i w_i [u_i | 1] (l + 1 entries).
pub(crate) fn weighted_gram(
    basis: &[f64],
    stride: usize,
    l: usize,
    w: &[f64],
    hessian: bool,
    acc: &mut [f64],
) {
    debug_assert_eq!(acc.len(), l + 1 + if hessian { l * (l + 1) / 2 } else { 0 });
    debug_assert!(l == 0 || basis.len() >= (l - 1) * stride + w.len());
    Arch::new().dispatch(Gram {
        basis,
        stride,
        l,
        w,
        hessian,
        acc,
    });
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::linalg::{packed_kron_columns, packed_len};

    #[test]
    fn matches_k_transpose_w_for_every_basis_count_and_tail() {
        for l in 1..=10 {
            for rows in [1, 3, 4, 7, 37, 256] {
                let stride = rows + 5;
                let basis: Vec<f64> = (0..stride * l)
                    .map(|k| ((k * 7919) % 101) as f64 * 0.02 - 1.0)
                    .collect();
                let w: Vec<f64> = (0..rows).map(|i| 0.1 + (i % 13) as f64 * 0.3).collect();
                // K from the contiguous rows.
                let mut u = vec![0.0; rows * l];
                for a in 0..l {
                    u[a * rows..(a + 1) * rows]
                        .copy_from_slice(&basis[a * stride..a * stride + rows]);
                }
                let ps = packed_len(l);
                let mut k = vec![0.0; rows * ps];
                packed_kron_columns(&u, rows, l, &mut k);
                let mut want = vec![0.0; ps + l + 1];
                for c in 0..ps {
                    want[c] = (0..rows).map(|i| k[c * rows + i] * w[i]).sum();
                }
                for a in 0..l {
                    want[ps + a] = (0..rows).map(|i| u[a * rows + i] * w[i]).sum();
                }
                want[ps + l] = w.iter().sum();
                let mut got = vec![0.5; ps + l + 1];
                weighted_gram(&basis, stride, l, &w, true, &mut got);
                let mut lin = vec![0.5; l + 1];
                weighted_gram(&basis, stride, l, &w, false, &mut lin);
                for (c, (&g, &v)) in got.iter().zip(&want).enumerate() {
                    assert!(
                        (g - 0.5 - v).abs() <= 1e-12 * (1.0 + v.abs()),
                        "l {l} rows {rows} entry {c}: {g} vs {v}"
                    );
                }
                for (a, &g) in lin.iter().enumerate() {
                    let v = want[ps + a];
                    assert!(
                        (g - 0.5 - v).abs() <= 1e-12 * (1.0 + v.abs()),
                        "l {l} rows {rows} linear {a}"
                    );
                }
            }
        }
    }

    #[test]
    fn affine_max_is_the_largest_entry() {
        for rows in [1, 5, 255, 256, 257, 600] {
            let l = 3;
            let basis: Vec<f64> = (0..rows * l)
                .map(|k| ((k * 31) % 17) as f64 - 8.0)
                .collect();
            let x = [0.5, -0.25, 1.5, 0.75];
            let want = (0..rows)
                .map(|i| x[3] + (0..l).map(|a| basis[a * rows + i] * x[a]).sum::<f64>())
                .fold(f64::NEG_INFINITY, f64::max);
            assert_eq!(
                crate::vexp::affine_max(crate::vexp::Affine::new(&basis, rows, &x), rows),
                want
            );
        }
    }
}

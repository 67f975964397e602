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
    let zero = simd.splat_f64s(0.0);
    let empty: &[S::f64s] = &[];
    let mut cols = [empty; L];
    let mut tails: [&[f64]; L] = [&[]; L];
    for a in 0..L {
        let (h, t) = S::as_simd_f64s(&basis[a * stride..a * stride + rows]);
        cols[a] = &h[..n];
        tails[a] = t;
    }
    let ps = L * (L + 1) / 2;
    let mut total = zero;
    for &v in wh {
        total = simd.add_f64s(total, v);
    }
    let mut idx = 0;
    for a in 0..L {
        let ua = cols[a];
        let mut lin = zero;
        if hessian {
            let mut h = [zero; L];
            for k in 0..n {
                let wu = simd.mul_f64s(wh[k], ua[k]);
                lin = simd.add_f64s(lin, wu);
                for b in a..L {
                    h[b] = simd.mul_add_f64s(wu, cols[b][k], h[b]);
                }
            }
            for hb in &h[a..] {
                acc[idx] += simd.reduce_sum_f64s(*hb);
                idx += 1;
            }
        } else {
            for k in 0..n {
                lin = simd.mul_add_f64s(wh[k], ua[k], lin);
            }
        }
        acc[lin_index(ps, hessian) + a] += simd.reduce_sum_f64s(lin);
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

struct AffineMax<'a> {
    basis: &'a [f64],
    rows: usize,
    x: &'a [f64],
}

impl WithSimd for AffineMax<'_> {
    type Output = f64;

    #[inline(always)]
    fn with_simd<S: Simd>(self, simd: S) -> f64 {
        let AffineMax { basis, rows, x } = self;
        let l = x.len() - 1;
        let mut best = f64::NEG_INFINITY;
        let mut buf = [0.0; TILE];
        for r0 in (0..rows).step_by(TILE) {
            let n = TILE.min(rows - r0);
            let t = &mut buf[..n];
            t.fill(x[l]);
            for (a, &c) in x[..l].iter().enumerate() {
                let (th, tt) = S::as_mut_simd_f64s(t);
                let (uh, ut) = S::as_simd_f64s(&basis[a * rows + r0..a * rows + r0 + n]);
                let cv = simd.splat_f64s(c);
                for (o, &u) in th.iter_mut().zip(uh) {
                    *o = simd.mul_add_f64s(u, cv, *o);
                }
                for (o, &u) in tt.iter_mut().zip(ut) {
                    *o = u.mul_add(c, *o);
                }
            }
            let (th, tt) = S::as_simd_f64s(t);
            let mut m = simd.splat_f64s(f64::NEG_INFINITY);
            for &v in th {
                m = simd.max_f64s(m, v);
            }
            best = best.max(simd.reduce_max_f64s(m));
            for &v in tt {
                best = best.max(v);
            }
        }
        best
    }
}

/// max_i (U x[..l])_i + x[l] over the `rows` rows of the column-major U.
pub(crate) fn affine_max(basis: &[f64], rows: usize, x: &[f64]) -> f64 {
    Arch::new().dispatch(AffineMax { basis, rows, x })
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
            assert_eq!(affine_max(&basis, rows, &x), want);
        }
    }
}

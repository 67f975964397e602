//! Small dense helpers: packed symmetric products (the row-wise Kronecker
//! product of the issue, keeping only a ≤ b) and a guarded l × l Cholesky
//! solve.

/// Number of packed entries of a symmetric k × k matrix.
pub(crate) fn packed_len(k: usize) -> usize {
    k * (k + 1) / 2
}

/// Writes the packed row-wise Kronecker product of the `k` columns `cols`
/// (each of length `rows`, column-major in `src` with stride `rows`) into
/// `out` (`rows × packed_len(k)`, column-major): column (a, b), a ≤ b, is
/// `src[:, a] ⊙ src[:, b]`. Then Kᵀ w packs Σ_i w_i x_i x_iᵀ.
pub(crate) fn packed_kron_columns(src: &[f64], rows: usize, k: usize, out: &mut [f64]) {
    let mut idx = 0;
    for a in 0..k {
        for b in a..k {
            let (ca, cb) = (
                &src[a * rows..(a + 1) * rows],
                &src[b * rows..(b + 1) * rows],
            );
            let dst = &mut out[idx * rows..(idx + 1) * rows];
            for ((d, x), y) in dst.iter_mut().zip(ca).zip(cb) {
                *d = x * y;
            }
            idx += 1;
        }
    }
}

/// Unpacks `packed` (order of [`packed_kron_columns`]) into the top-left
/// k × k block of the row-major `dim × dim` matrix `h`.
pub(crate) fn unpack_into(packed: &[f64], k: usize, h: &mut [f64], dim: usize) {
    let mut idx = 0;
    for a in 0..k {
        for b in a..k {
            h[a * dim + b] = packed[idx];
            h[b * dim + a] = packed[idx];
            idx += 1;
        }
    }
}

/// In-place Cholesky factorisation of the row-major n × n matrix `h`
/// (lower triangle). Returns false if it is not numerically positive definite.
fn cholesky(h: &mut [f64], n: usize) -> bool {
    for j in 0..n {
        let mut d = h[j * n + j];
        for k in 0..j {
            d -= h[j * n + k] * h[j * n + k];
        }
        if d.is_nan() || d <= 0.0 {
            return false;
        }
        let d = d.sqrt();
        h[j * n + j] = d;
        for i in j + 1..n {
            let mut s = h[i * n + j];
            for k in 0..j {
                s -= h[i * n + k] * h[j * n + k];
            }
            h[i * n + j] = s / d;
        }
    }
    true
}

fn cholesky_solve(l: &[f64], n: usize, x: &mut [f64]) {
    for i in 0..n {
        let mut s = x[i];
        for k in 0..i {
            s -= l[i * n + k] * x[k];
        }
        x[i] = s / l[i * n + i];
    }
    for i in (0..n).rev() {
        let mut s = x[i];
        for k in i + 1..n {
            s -= l[k * n + i] * x[k];
        }
        x[i] = s / l[i * n + i];
    }
}

/// The Newton direction δ = −H⁻¹ g for a symmetric positive semi-definite
/// row-major H. When H is numerically singular (the DESIGN note: huge D makes
/// the 1e-5 ridge invisible) a growing multiple of its largest diagonal entry
/// is added until the factorisation succeeds; any positive definite matrix
/// gives a descent direction, and the caller's line search does the rest.
/// Returns None when no finite direction is found.
pub(crate) fn newton_direction(h: &[f64], n: usize, g: &[f64]) -> Option<Vec<f64>> {
    let mut work = vec![0.0; n * n];
    let mut x = vec![0.0; n];
    newton_direction_into(h, n, g, &mut work, &mut x).then_some(x)
}

/// [`newton_direction`] into `x` (n entries) with `work` (n × n entries)
/// as scratch, allocating nothing; returns whether a direction was found
/// (`x` is then −H⁻¹ g, the same bits as [`newton_direction`]'s).
pub(crate) fn newton_direction_into(
    h: &[f64],
    n: usize,
    g: &[f64],
    work: &mut [f64],
    x: &mut [f64],
) -> bool {
    // The sizes of a projection (l + 1 ≤ 9) as constants, so the loops
    // unroll and lose their bounds checks: the same operations in the same
    // order, so the same bits.
    macro_rules! fixed {
        ($($n:literal)*) => {
            match n {
                $($n => return newton_direction_fixed::<$n>(h, g, work, x),)*
                _ => {}
            }
        };
    }
    fixed!(1 2 3 4 5 6 7 8 9);
    newton_direction_general(h, n, g, work, x)
}

/// [`newton_direction_into`] for any n.
fn newton_direction_general(
    h: &[f64],
    n: usize,
    g: &[f64],
    work: &mut [f64],
    x: &mut [f64],
) -> bool {
    let max_diag = (0..n).map(|i| h[i * n + i].abs()).fold(0.0, f64::max);
    if !max_diag.is_finite() || g.iter().any(|v| !v.is_finite()) {
        return false;
    }
    let work = &mut work[..n * n];
    let x = &mut x[..n];
    for jitter in [0.0, 1e-14, 1e-12, 1e-10, 1e-8, 1e-6, 1e-4, 1e-2, 1.0] {
        work.copy_from_slice(&h[..n * n]);
        let shift = jitter * max_diag.max(f64::MIN_POSITIVE);
        for i in 0..n {
            work[i * n + i] += shift;
        }
        if cholesky(work, n) {
            for (xi, &gi) in x.iter_mut().zip(g) {
                *xi = -gi;
            }
            cholesky_solve(work, n, x);
            if x.iter().all(|v| v.is_finite()) {
                return true;
            }
        }
    }
    false
}

/// [`newton_direction_into`] for n = `N`: the same steps as the general
/// path ([`cholesky`], [`cholesky_solve`], the same jitters), so the same
/// bits.
fn newton_direction_fixed<const N: usize>(
    h: &[f64],
    g: &[f64],
    work: &mut [f64],
    x: &mut [f64],
) -> bool {
    let (h, g) = (&h[..N * N], &g[..N]);
    let (work, x) = (&mut work[..N * N], &mut x[..N]);
    let max_diag = (0..N).map(|i| h[i * N + i].abs()).fold(0.0, f64::max);
    if !max_diag.is_finite() || g.iter().any(|v| !v.is_finite()) {
        return false;
    }
    for jitter in [0.0, 1e-14, 1e-12, 1e-10, 1e-8, 1e-6, 1e-4, 1e-2, 1.0] {
        work.copy_from_slice(h);
        let shift = jitter * max_diag.max(f64::MIN_POSITIVE);
        for i in 0..N {
            work[i * N + i] += shift;
        }
        if cholesky_fixed::<N>(work) {
            for (xi, &gi) in x.iter_mut().zip(g) {
                *xi = -gi;
            }
            cholesky_solve_fixed::<N>(work, x);
            if x.iter().all(|v| v.is_finite()) {
                return true;
            }
        }
    }
    false
}

/// [`cholesky`] for n = `N`.
fn cholesky_fixed<const N: usize>(h: &mut [f64]) -> bool {
    let h = &mut h[..N * N];
    for j in 0..N {
        let mut d = h[j * N + j];
        for k in 0..j {
            d -= h[j * N + k] * h[j * N + k];
        }
        if d.is_nan() || d <= 0.0 {
            return false;
        }
        let d = d.sqrt();
        h[j * N + j] = d;
        for i in j + 1..N {
            let mut s = h[i * N + j];
            for k in 0..j {
                s -= h[i * N + k] * h[j * N + k];
            }
            h[i * N + j] = s / d;
        }
    }
    true
}

/// [`cholesky_solve`] for n = `N`.
fn cholesky_solve_fixed<const N: usize>(l: &[f64], x: &mut [f64]) {
    let (l, x) = (&l[..N * N], &mut x[..N]);
    for i in 0..N {
        let mut s = x[i];
        for k in 0..i {
            s -= l[i * N + k] * x[k];
        }
        x[i] = s / l[i * N + i];
    }
    for i in (0..N).rev() {
        let mut s = x[i];
        for k in i + 1..N {
            s -= l[k * N + i] * x[k];
        }
        x[i] = s / l[i * N + i];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solves_spd_and_regularises_singular_systems() {
        let h = [4.0, 1.0, 1.0, 3.0];
        let g = [1.0, 2.0];
        let x = newton_direction(&h, 2, &g).unwrap();
        // H x = -g
        assert!((4.0 * x[0] + x[1] + 1.0).abs() < 1e-12);
        assert!((x[0] + 3.0 * x[1] + 2.0).abs() < 1e-12);
        // singular: still a descent direction
        let s = [1.0, 1.0, 1.0, 1.0];
        let y = newton_direction(&s, 2, &g).unwrap();
        assert!(y[0] * g[0] + y[1] * g[1] < 0.0);
        assert!(newton_direction(&[f64::NAN, 0.0, 0.0, 1.0], 2, &g).is_none());
    }

    #[test]
    fn fixed_sizes_give_the_general_paths_bits() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        for n in 1..=9usize {
            for trial in 0..50 {
                // A random Gram matrix (positive semi-definite; rank-deficient
                // every fifth trial, so the jitters are exercised too).
                let rank = if trial % 5 == 0 { n.div_ceil(2) } else { n + 2 };
                let a: Vec<f64> = (0..rank * n).map(|_| rng.random_range(-1.0..1.0)).collect();
                let h: Vec<f64> = (0..n * n)
                    .map(|ij| {
                        (0..rank)
                            .map(|r| a[r * n + ij / n] * a[r * n + ij % n])
                            .sum()
                    })
                    .collect();
                let g: Vec<f64> = (0..n).map(|_| rng.random_range(-1.0..1.0)).collect();
                let (mut w1, mut w2) = (vec![0.0; n * n], vec![0.0; n * n]);
                let (mut x1, mut x2) = (vec![0.0; n], vec![0.0; n]);
                let fixed = newton_direction_into(&h, n, &g, &mut w1, &mut x1);
                let general = newton_direction_general(&h, n, &g, &mut w2, &mut x2);
                assert_eq!(fixed, general, "n = {n}");
                assert!(fixed, "n = {n}: a PSD system has a direction");
                let bits = |x: &[f64]| x.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&x1), bits(&x2), "n = {n}, trial {trial}");
            }
        }
    }

    #[test]
    fn packed_kron_matches_outer_products() {
        let rows = 3;
        let src = [1.0, 2.0, 3.0, -1.0, 0.5, 2.0];
        let mut k = vec![0.0; rows * packed_len(2)];
        packed_kron_columns(&src, rows, 2, &mut k);
        let w = [0.5, 1.0, 2.0];
        let packed: Vec<f64> = (0..3)
            .map(|c| (0..rows).map(|i| k[c * rows + i] * w[i]).sum())
            .collect();
        let mut h = vec![0.0; 4];
        unpack_into(&packed, 2, &mut h, 2);
        for a in 0..2 {
            for b in 0..2 {
                let want: f64 = (0..rows)
                    .map(|i| w[i] * src[a * rows + i] * src[b * rows + i])
                    .sum();
                assert!((h[a * 2 + b] - want).abs() < 1e-12);
            }
        }
    }
}

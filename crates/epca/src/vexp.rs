//! A vectorised, clamped exponential (range reduction plus a degree-12
//! polynomial) over pulp's safe SIMD layer. E-PCA evaluates about 20 M
//! exponentials per sweep on the people problem, so this is where much of
//! the fit's speed is won (DESIGN numerics notes).
//!
//! `exp(x)` is computed as `exp(clamp(x, EXP_MIN_ARG, EXP_MAX_ARG))`: the
//! clamp keeps every result a normal, finite number, so a wild Newton step
//! gives a huge but finite loss (which the line search rejects) instead of
//! `inf`, and near-zero cells never underflow to exactly 0.

use pulp::{Arch, Simd, WithSimd};

/// Smallest argument used; smaller ones are clamped to it.
pub(crate) const EXP_MIN_ARG: f64 = -708.0;
/// Largest argument used; larger ones are clamped to it.
pub(crate) const EXP_MAX_ARG: f64 = 708.0;

const LOG2E: f64 = std::f64::consts::LOG2_E;
/// 1.5 · 2^52: adding it rounds to an integer held in the low mantissa bits.
const MAGIC: f64 = 6_755_399_441_055_744.0;
/// ln 2 split in a high part with trailing zero bits and a low part (fdlibm).
const LN2_HI: f64 = f64::from_bits(0x3FE6_2E42_FEE0_0000);
const LN2_LO: f64 = f64::from_bits(0x3DEA_39EF_3579_3C76);
/// Taylor coefficients 1/k!, k = 12 down to 0 (|r| ≤ ln2/2: truncation
/// error < 2e-16 relative; within 2 ulp of `f64::exp` in total, tested).
const COEFFS: [f64; 13] = [
    1.0 / 479_001_600.0,
    1.0 / 39_916_800.0,
    1.0 / 3_628_800.0,
    1.0 / 362_880.0,
    1.0 / 40_320.0,
    1.0 / 5_040.0,
    1.0 / 720.0,
    1.0 / 120.0,
    1.0 / 24.0,
    1.0 / 6.0,
    0.5,
    1.0,
    1.0,
];

#[inline(always)]
fn exp_lanes<S: Simd>(simd: S, x: S::f64s) -> S::f64s {
    let x = simd.min_f64s(
        simd.max_f64s(x, simd.splat_f64s(EXP_MIN_ARG)),
        simd.splat_f64s(EXP_MAX_ARG),
    );
    let t = simd.mul_add_f64s(x, simd.splat_f64s(LOG2E), simd.splat_f64s(MAGIC));
    let k = simd.sub_f64s(t, simd.splat_f64s(MAGIC));
    let r = simd.negate_mul_add_f64s(k, simd.splat_f64s(LN2_HI), x);
    let r = simd.negate_mul_add_f64s(k, simd.splat_f64s(LN2_LO), r);
    let mut p = simd.splat_f64s(COEFFS[0]);
    for &c in &COEFFS[1..] {
        p = simd.mul_add_f64s(p, r, simd.splat_f64s(c));
    }
    // 2^k built from the integer in t's low bits: (k + 1023) << 52.
    let k_bits = simd.sub_u64s(
        simd.transmute_u64s_f64s(t),
        simd.splat_u64s(MAGIC.to_bits()),
    );
    let scale = simd.mul_u64s(
        simd.add_u64s(k_bits, simd.splat_u64s(1023)),
        simd.splat_u64s(1 << 52),
    );
    simd.mul_f64s(p, simd.transmute_f64s_u64s(scale))
}

/// [`exp_lanes`] on four independent vectors, interleaved. Plain loops
/// only: closures (e.g. `array::map`) would not inherit the SIMD target
/// features and turn every intrinsic into a call.
#[inline(always)]
fn exp_lanes4<S: Simd>(simd: S, x: [S::f64s; 4]) -> [S::f64s; 4] {
    let lo = simd.splat_f64s(EXP_MIN_ARG);
    let hi = simd.splat_f64s(EXP_MAX_ARG);
    let log2e = simd.splat_f64s(LOG2E);
    let magic = simd.splat_f64s(MAGIC);
    let mut xc = x;
    let mut t = x;
    let mut r = x;
    for i in 0..4 {
        xc[i] = simd.min_f64s(simd.max_f64s(x[i], lo), hi);
        t[i] = simd.mul_add_f64s(xc[i], log2e, magic);
        let k = simd.sub_f64s(t[i], magic);
        let ri = simd.negate_mul_add_f64s(k, simd.splat_f64s(LN2_HI), xc[i]);
        r[i] = simd.negate_mul_add_f64s(k, simd.splat_f64s(LN2_LO), ri);
    }
    let mut p = [simd.splat_f64s(COEFFS[0]); 4];
    for &c in &COEFFS[1..] {
        let cv = simd.splat_f64s(c);
        for i in 0..4 {
            p[i] = simd.mul_add_f64s(p[i], r[i], cv);
        }
    }
    let mut out = p;
    for i in 0..4 {
        let k_bits = simd.sub_u64s(
            simd.transmute_u64s_f64s(t[i]),
            simd.splat_u64s(MAGIC.to_bits()),
        );
        let scale = simd.mul_u64s(
            simd.add_u64s(k_bits, simd.splat_u64s(1023)),
            simd.splat_u64s(1 << 52),
        );
        out[i] = simd.mul_f64s(p[i], simd.transmute_f64s_u64s(scale));
    }
    out
}

struct ExpInPlace<'a> {
    values: &'a mut [f64],
}

impl WithSimd for ExpInPlace<'_> {
    type Output = f64;

    #[inline(always)]
    fn with_simd<S: Simd>(self, simd: S) -> f64 {
        let (head, tail) = S::as_mut_simd_f64s(self.values);
        let mut sum = simd.splat_f64s(0.0);
        for x in head.iter_mut() {
            *x = exp_lanes(simd, *x);
            sum = simd.add_f64s(sum, *x);
        }
        let mut total = simd.reduce_sum_f64s(sum);
        if !tail.is_empty() {
            // Same lanes code for the remainder, so an element's result does
            // not depend on where it sits in the slice.
            let e = exp_lanes(simd, simd.partial_load_f64s(tail));
            simd.partial_store_f64s(tail, e);
            total += tail.iter().sum::<f64>();
        }
        total
    }
}

/// `values[i] ← exp(clamp(values[i], −708, 708))` in place, by the fit's
/// vectorised kernel (within 2 ulp of `f64::exp`); returns the sum of the
/// results (lane-wise, so the order is fixed for a given length). Public for
/// the sweep-floor bench, which times it beside the fit.
pub fn exp_in_place(values: &mut [f64]) -> f64 {
    Arch::new().dispatch(ExpInPlace { values })
}

/// One basis column split into SIMD vectors and a scalar tail.
type Column<'a, S> = (&'a [<S as Simd>::f64s], &'a [f64]);

/// Bases handled without a heap allocation in [`affine_exp`].
const INLINE_BASES: usize = 12;

struct AffineExp<'a> {
    out: &'a mut [f64],
    acc: Option<&'a mut [f64]>,
}

/// θ = offset + Σ_a coeffs[a] · column a, one SIMD vector at a time
/// (`at`) and for the scalar tail (`tail`), in the order a = 0, 1, …, so
/// every implementation gives the same bits.
trait Thetas<S: Simd> {
    fn at(&self, simd: S, k: usize) -> S::f64s;
    fn tail(&self, simd: S) -> S::f64s;
}

/// Any number of bases, the columns in a slice.
struct SliceThetas<'c, 'a, S: Simd> {
    cols: &'c [Column<'a, S>],
    coeffs: &'c [S::f64s],
    offset: S::f64s,
}

impl<S: Simd> Thetas<S> for SliceThetas<'_, '_, S> {
    #[inline(always)]
    fn at(&self, simd: S, k: usize) -> S::f64s {
        affine_lanes(simd, self.cols, self.coeffs, self.offset, k)
    }

    #[inline(always)]
    fn tail(&self, simd: S) -> S::f64s {
        let mut t = self.offset;
        for ((_, tail), &c) in self.cols.iter().zip(self.coeffs) {
            t = simd.mul_add_f64s(simd.partial_load_f64s(tail), c, t);
        }
        t
    }
}

/// L bases known at compile time: the loop over them unrolls and the
/// coefficients stay in registers.
struct FixedThetas<'a, S: Simd, const L: usize> {
    cols: [&'a [S::f64s]; L],
    tails: [&'a [f64]; L],
    coeffs: [S::f64s; L],
    offset: S::f64s,
}

impl<S: Simd, const L: usize> Thetas<S> for FixedThetas<'_, S, L> {
    #[inline(always)]
    fn at(&self, simd: S, k: usize) -> S::f64s {
        let mut t = self.offset;
        for a in 0..L {
            t = simd.mul_add_f64s(self.cols[a][k], self.coeffs[a], t);
        }
        t
    }

    #[inline(always)]
    fn tail(&self, simd: S) -> S::f64s {
        let mut t = self.offset;
        for a in 0..L {
            t = simd.mul_add_f64s(simd.partial_load_f64s(self.tails[a]), self.coeffs[a], t);
        }
        t
    }
}

/// What runs over the θ of one block of rows (built by [`ByThetas`]).
trait ThetaUser {
    type Output;
    fn run<S: Simd, T: Thetas<S>>(self, simd: S, thetas: &T) -> Self::Output;
}

/// Builds the [`Thetas`] of `rows` rows of `basis` (column a at
/// `a * stride`) with `coeffs` and `offset` — fixed-size for up to 8 bases —
/// and hands them to `user`.
struct ByThetas<'a, U> {
    basis: &'a [f64],
    stride: usize,
    rows: usize,
    coeffs: &'a [f64],
    offset: f64,
    user: U,
}

impl<U: ThetaUser> WithSimd for ByThetas<'_, U> {
    type Output = U::Output;

    #[inline(always)]
    fn with_simd<S: Simd>(self, simd: S) -> U::Output {
        let ByThetas {
            basis,
            stride,
            rows,
            coeffs,
            offset,
            user,
        } = self;
        let l = coeffs.len();
        let offset = simd.splat_f64s(offset);
        let n = rows / S::F64_LANES;
        macro_rules! fixed {
            ($($n:literal)*) => {
                match l {
                    $($n => {
                        let empty: &[S::f64s] = &[];
                        let mut thetas = FixedThetas::<S, $n> {
                            cols: [empty; $n],
                            tails: [&[]; $n],
                            coeffs: [offset; $n],
                            offset,
                        };
                        for a in 0..$n {
                            let (h, t) = S::as_simd_f64s(&basis[a * stride..a * stride + rows]);
                            thetas.cols[a] = &h[..n];
                            thetas.tails[a] = t;
                            thetas.coeffs[a] = simd.splat_f64s(coeffs[a]);
                        }
                        return user.run(simd, &thetas);
                    })*
                    _ => {}
                }
            };
        }
        fixed!(1 2 3 4 5 6 7 8);
        // Up to INLINE_BASES columns live on the stack (this runs once per
        // column segment, tens of thousands of times per sweep).
        let empty: Column<'_, S> = (&[], &[]);
        let mut cols_inline = [empty; INLINE_BASES];
        let mut coeffs_inline = [simd.splat_f64s(0.0); INLINE_BASES];
        let cols_heap: Vec<Column<'_, S>>;
        let coeffs_heap: Vec<S::f64s>;
        let (cols, coeffs): (&[Column<'_, S>], &[S::f64s]) = if l <= INLINE_BASES {
            for a in 0..l {
                cols_inline[a] = S::as_simd_f64s(&basis[a * stride..a * stride + rows]);
                coeffs_inline[a] = simd.splat_f64s(coeffs[a]);
            }
            (&cols_inline[..l], &coeffs_inline[..l])
        } else {
            cols_heap = (0..l)
                .map(|a| S::as_simd_f64s(&basis[a * stride..a * stride + rows]))
                .collect();
            coeffs_heap = coeffs.iter().map(|&c| simd.splat_f64s(c)).collect();
            (&cols_heap, &coeffs_heap)
        };
        let thetas = SliceThetas {
            cols,
            coeffs,
            offset,
        };
        user.run(simd, &thetas)
    }
}

impl ThetaUser for AffineExp<'_> {
    type Output = f64;

    #[inline(always)]
    fn run<S: Simd, T: Thetas<S>>(self, simd: S, thetas: &T) -> f64 {
        affine_exp_with(simd, thetas, self.out, self.acc)
    }
}

/// max_i θ_i over `rows` rows.
struct AffineMax {
    rows: usize,
}

impl ThetaUser for AffineMax {
    type Output = f64;

    #[inline(always)]
    fn run<S: Simd, T: Thetas<S>>(self, simd: S, thetas: &T) -> f64 {
        let n = self.rows / S::F64_LANES;
        let mut m = simd.splat_f64s(f64::NEG_INFINITY);
        for k in 0..n {
            m = simd.max_f64s(m, thetas.at(simd, k));
        }
        let mut best = simd.reduce_max_f64s(m);
        let tail = self.rows - n * S::F64_LANES;
        if tail > 0 {
            let mut t = [0.0; 16];
            simd.partial_store_f64s(&mut t[..tail], thetas.tail(simd));
            best = t[..tail].iter().fold(best, |b, &v| b.max(v));
        }
        best
    }
}

/// `out ← exp(θ)` (and `acc += exp(θ)`) for the θ of `thetas`; returns the
/// sum of the results.
#[inline(always)]
fn affine_exp_with<S: Simd, T: Thetas<S>>(
    simd: S,
    thetas: &T,
    out: &mut [f64],
    acc: Option<&mut [f64]>,
) -> f64 {
    let (out_head, out_tail) = S::as_mut_simd_f64s(out);
    let (mut acc_head, acc_tail) = match acc {
        Some(acc) => {
            let (h, t) = S::as_mut_simd_f64s(acc);
            (Some(h), Some(t))
        }
        None => (None, None),
    };
    let mut sum = simd.splat_f64s(0.0);
    // Four independent vectors per step, for instruction-level parallelism.
    let whole = out_head.len() / 4 * 4;
    let mut k = 0;
    while k < whole {
        let t = [
            thetas.at(simd, k),
            thetas.at(simd, k + 1),
            thetas.at(simd, k + 2),
            thetas.at(simd, k + 3),
        ];
        let e = exp_lanes4(simd, t);
        for i in 0..4 {
            out_head[k + i] = e[i];
            sum = simd.add_f64s(sum, e[i]);
        }
        if let Some(a) = acc_head.as_deref_mut() {
            for i in 0..4 {
                a[k + i] = simd.add_f64s(a[k + i], e[i]);
            }
        }
        k += 4;
    }
    while k < out_head.len() {
        let e = exp_lanes(simd, thetas.at(simd, k));
        out_head[k] = e;
        sum = simd.add_f64s(sum, e);
        if let Some(a) = acc_head.as_deref_mut() {
            a[k] = simd.add_f64s(a[k], e);
        }
        k += 1;
    }
    let mut total = simd.reduce_sum_f64s(sum);
    if !out_tail.is_empty() {
        let e = exp_lanes(simd, thetas.tail(simd));
        simd.partial_store_f64s(out_tail, e);
        if let Some(a) = acc_tail {
            let prev = simd.partial_load_f64s(a);
            simd.partial_store_f64s(a, simd.add_f64s(prev, e));
        }
        total += out_tail.iter().sum::<f64>();
    }
    total
}

/// offset + Σ_a coeffs[a] · cols[a][k], one SIMD vector.
#[inline(always)]
fn affine_lanes<S: Simd>(
    simd: S,
    cols: &[Column<'_, S>],
    coeffs: &[S::f64s],
    offset: S::f64s,
    k: usize,
) -> S::f64s {
    let mut t = offset;
    for a in 0..cols.len() {
        t = simd.mul_add_f64s(cols[a].0[k], coeffs[a], t);
    }
    t
}

/// The natural parameters θ = basis · x[..l] + x[l] of one column, for
/// augmented coordinates `x` (l coefficients, then the offset) and `basis`
/// a column-major matrix whose column a starts at `a * stride` (a block of
/// rows of a taller matrix; as many rows as the output it is written to).
#[derive(Debug, Clone, Copy)]
pub struct Affine<'a> {
    /// The basis block, column-major.
    pub(crate) basis: &'a [f64],
    /// Where column a starts: `a * stride`.
    pub(crate) stride: usize,
    /// l coefficients, then the offset.
    pub(crate) x: &'a [f64],
}

impl<'a> Affine<'a> {
    /// θ of `basis` (column a at `a * stride`) and augmented coordinates `x`.
    pub(crate) fn new(basis: &'a [f64], stride: usize, x: &'a [f64]) -> Self {
        Self { basis, stride, x }
    }

    /// The coefficients and the offset.
    pub(crate) fn split(&self) -> (&'a [f64], f64) {
        let (coeffs, offset) = self.x.split_at(self.x.len() - 1);
        (coeffs, offset[0])
    }
}

/// `out ← exp(clamp(θ))` for the affine θ fused in one pass; returns the
/// sum of the results and, when given, adds them to `acc`.
pub(crate) fn affine_exp(theta: Affine<'_>, out: &mut [f64], acc: Option<&mut [f64]>) -> f64 {
    let (coeffs, offset) = theta.split();
    let Affine { basis, stride, .. } = theta;
    debug_assert!(coeffs.is_empty() || basis.len() >= (coeffs.len() - 1) * stride + out.len());
    Arch::new().dispatch(ByThetas {
        basis,
        stride,
        rows: out.len(),
        coeffs,
        offset,
        user: AffineExp { out, acc },
    })
}

/// max_i θ_i over the first `rows` rows of the affine θ (the same bits as
/// the θ that [`affine_exp`] exponentiates).
pub(crate) fn affine_max(theta: Affine<'_>, rows: usize) -> f64 {
    let (coeffs, offset) = theta.split();
    let Affine { basis, stride, .. } = theta;
    debug_assert!(coeffs.is_empty() || basis.len() >= (coeffs.len() - 1) * stride + rows);
    Arch::new().dispatch(ByThetas {
        basis,
        stride,
        rows,
        coeffs,
        offset,
        user: AffineMax { rows },
    })
}

/// The clamped exponential of one number, by the same SIMD code.
#[cfg(test)]
fn exp_clamped(x: f64) -> f64 {
    let mut v = [x];
    exp_in_place(&mut v);
    v[0]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ulps(a: f64, b: f64) -> u64 {
        (a.to_bits() as i64 - b.to_bits() as i64).unsigned_abs()
    }

    #[test]
    fn matches_std_exp_within_two_ulp_over_the_whole_range() {
        // Every argument from -750 to 750 in steps of ~1e-3, plus the ends.
        let n = 1_500_001;
        let mut xs: Vec<f64> = (0..n)
            .map(|k| -750.0 + 1500.0 * k as f64 / (n - 1) as f64)
            .collect();
        xs.extend([
            EXP_MIN_ARG,
            EXP_MAX_ARG,
            0.0,
            -0.0,
            1e-300,
            -1e-300,
            0.5,
            -0.34657359,
        ]);
        let mut ys = xs.clone();
        exp_in_place(&mut ys);
        let mut worst = 0;
        for (&x, &y) in xs.iter().zip(&ys) {
            let want = x.clamp(EXP_MIN_ARG, EXP_MAX_ARG).exp();
            let e = ulps(y, want);
            assert!(e <= 2, "exp({x}) = {y}, std gives {want} ({e} ulp)");
            worst = worst.max(e);
        }
        assert!(y_is_normal(&ys));
        assert!(worst <= 2);
    }

    fn y_is_normal(ys: &[f64]) -> bool {
        ys.iter().all(|y| y.is_normal() && *y > 0.0)
    }

    #[test]
    fn clamps_the_ends_and_sums() {
        assert!(ulps(exp_clamped(-1e6), EXP_MIN_ARG.exp()) <= 2);
        assert!(ulps(exp_clamped(1e6), EXP_MAX_ARG.exp()) <= 2);
        assert!(ulps(exp_clamped(f64::INFINITY), EXP_MAX_ARG.exp()) <= 2);
        assert_eq!(exp_clamped(-1e6), exp_clamped(EXP_MIN_ARG));
        let mut v: Vec<f64> = (0..37).map(|k| k as f64 * 0.1 - 2.0).collect();
        let want: f64 = v.iter().map(|x| x.exp()).sum();
        let got = exp_in_place(&mut v);
        assert!((got - want).abs() <= 1e-13 * want);
        // The fused affine form agrees with the plain one.
        let basis: Vec<f64> = (0..74).map(|k| (k as f64 * 0.37).sin()).collect();
        let coeffs = [0.5, -1.5];
        let mut out = vec![0.0; 37];
        let mut acc = vec![1.0; 37];
        let x = [coeffs[0], coeffs[1], 0.25];
        let s = affine_exp(Affine::new(&basis, 37, &x), &mut out, Some(&mut acc));
        let mut plain: Vec<f64> = (0..37)
            .map(|i| 0.25 + 0.5 * basis[i] + -1.5 * basis[37 + i])
            .collect();
        let s2 = exp_in_place(&mut plain);
        assert!((s - s2).abs() <= 1e-13 * s2);
        for i in 0..37 {
            assert!(ulps(out[i], plain[i]) <= 2);
            assert_eq!(acc[i], 1.0 + out[i]);
        }
        // More bases than fit on the stack take the heap path, same results.
        let many = INLINE_BASES + 1;
        let wide: Vec<f64> = (0..37 * many)
            .map(|k| (k as f64 * 0.11).cos() * 0.1)
            .collect();
        let cs: Vec<f64> = (0..many).map(|a| a as f64 * 0.3 - 1.0).collect();
        let mut o2 = vec![0.0; 37];
        let augmented: Vec<f64> = cs.iter().copied().chain([-0.5]).collect();
        affine_exp(Affine::new(&wide, 37, &augmented), &mut o2, None);
        for (i, &v) in o2.iter().enumerate() {
            let t: f64 = -0.5 + (0..many).map(|a| wide[a * 37 + i] * cs[a]).sum::<f64>();
            assert!(ulps(v, t.exp()) <= 4, "{v} vs {}", t.exp());
        }
    }

    #[test]
    fn result_does_not_depend_on_position_in_the_slice() {
        let xs: Vec<f64> = (0..19).map(|k| k as f64 * 0.37 - 3.0).collect();
        let mut whole = xs.clone();
        exp_in_place(&mut whole);
        for (i, &x) in xs.iter().enumerate() {
            assert_eq!(exp_clamped(x).to_bits(), whole[i].to_bits());
        }
    }
}

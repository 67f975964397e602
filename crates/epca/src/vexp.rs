//! A vectorised, clamped exponential (range reduction plus a degree-13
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
const LN2_HI: f64 = 6.931_471_803_691_238_164_90e-1;
const LN2_LO: f64 = 1.908_214_929_270_587_700_02e-10;
/// Taylor coefficients 1/k!, k = 13 down to 0 (|r| ≤ ln2/2, error < 1e-17).
const COEFFS: [f64; 14] = [
    1.0 / 6_227_020_800.0,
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

struct ExpInPlace<'a> {
    values: &'a mut [f64],
    /// When present, `acc[i] += exp(values[i])`.
    acc: Option<&'a mut [f64]>,
}

impl WithSimd for ExpInPlace<'_> {
    type Output = f64;

    #[inline(always)]
    fn with_simd<S: Simd>(self, simd: S) -> f64 {
        let (head, tail) = S::as_mut_simd_f64s(self.values);
        let mut sum = simd.splat_f64s(0.0);
        match self.acc {
            None => {
                for x in head.iter_mut() {
                    *x = exp_lanes(simd, *x);
                    sum = simd.add_f64s(sum, *x);
                }
            }
            Some(acc) => {
                let (acc_head, acc_tail) = S::as_mut_simd_f64s(acc);
                for (x, a) in head.iter_mut().zip(acc_head.iter_mut()) {
                    *x = exp_lanes(simd, *x);
                    *a = simd.add_f64s(*a, *x);
                    sum = simd.add_f64s(sum, *x);
                }
                if !tail.is_empty() {
                    let a = simd.partial_load_f64s(acc_tail);
                    let e = exp_lanes(simd, simd.partial_load_f64s(tail));
                    simd.partial_store_f64s(acc_tail, simd.add_f64s(a, e));
                }
            }
        }
        let mut total = simd.reduce_sum_f64s(sum);
        if !tail.is_empty() {
            // Same lanes code for the remainder, so an element's result does
            // not depend on where it sits in the slice. Padding lanes are 0,
            // whose exp (1) is not stored; sum only the real ones.
            let e = exp_lanes(simd, simd.partial_load_f64s(tail));
            simd.partial_store_f64s(tail, e);
            total += tail.iter().sum::<f64>();
        }
        total
    }
}

/// `values[i] ← exp(clamp(values[i]))` in place; returns the sum of the
/// results (lane-wise, so the order is fixed for a given length).
pub(crate) fn exp_in_place(values: &mut [f64]) -> f64 {
    Arch::new().dispatch(ExpInPlace { values, acc: None })
}

/// Like [`exp_in_place`], and also `acc[i] += exp(values[i])`.
pub(crate) fn exp_in_place_accumulate(values: &mut [f64], acc: &mut [f64]) {
    debug_assert_eq!(values.len(), acc.len());
    Arch::new().dispatch(ExpInPlace {
        values,
        acc: Some(acc),
    });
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
        xs.extend([EXP_MIN_ARG, EXP_MAX_ARG, 0.0, -0.0, 1e-300, -1e-300, 0.5, -0.34657359]);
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
        let mut w: Vec<f64> = (0..37).map(|k| k as f64 * 0.1 - 2.0).collect();
        let mut acc = vec![1.0; 37];
        exp_in_place_accumulate(&mut w, &mut acc);
        for (a, x) in acc.iter().zip(&v) {
            assert_eq!(*a, 1.0 + x);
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

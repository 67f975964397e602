//! Discretised von Mises distributions on a circle of N positions.

use std::f64::consts::TAU;

/// The discretised von Mises distribution on positions `0..n`:
/// `p(k) ∝ exp(κ cos(2π (k − mean) / n))`, normalised to sum to one.
///
/// `mean` may be fractional. κ = 0 is uniform. The computation uses
/// `exp(κ (cos − 1))`, so large κ does not overflow.
pub fn von_mises_pmf(n: usize, mean: f64, kappa: f64) -> Vec<f64> {
    let mut p: Vec<f64> = (0..n)
        .map(|k| (kappa * ((TAU * (k as f64 - mean) / n as f64).cos() - 1.0)).exp())
        .collect();
    let total: f64 = p.iter().sum();
    p.iter_mut().for_each(|v| *v /= total);
    p
}

/// The first trigonometric moment of a distribution on `0..n`:
/// `(circular mean in positions, mean resultant length R ∈ [0, 1])`.
pub fn circular_moment(p: &[f64]) -> (f64, f64) {
    let n = p.len() as f64;
    let (mut c, mut s) = (0.0, 0.0);
    for (k, &v) in p.iter().enumerate() {
        let theta = TAU * k as f64 / n;
        c += v * theta.cos();
        s += v * theta.sin();
    }
    let total: f64 = p.iter().sum();
    let (c, s) = (c / total, s / total);
    ((s.atan2(c) / TAU * n).rem_euclid(n), c.hypot(s))
}

/// The discretised von Mises distribution with the same first trigonometric
/// moment as `p` (moment matching: same circular mean, and κ found by
/// bisection so that the discretised distribution has the same resultant
/// length). Returns `(mean, κ)`.
pub fn fit_von_mises(p: &[f64]) -> (f64, f64) {
    let n = p.len();
    let (mean, r) = circular_moment(p);
    let resultant = |kappa: f64| circular_moment(&von_mises_pmf(n, 0.0, kappa)).1;
    let (mut lo, mut hi) = (0.0, 1.0);
    while resultant(hi) < r && hi < 1e6 {
        hi *= 2.0;
    }
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if resultant(mid) < r {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    (mean, 0.5 * (lo + hi))
}

/// KL(p ‖ q) = Σ p ln(p/q) (eq. 3), over the entries where p > 0.
pub fn kl_divergence(p: &[f64], q: &[f64]) -> f64 {
    p.iter()
        .zip(q)
        .filter(|&(&a, _)| a > 0.0)
        .map(|(&a, &b)| a * (a / b).ln())
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pmf_sums_to_one_and_peaks_at_the_mean() {
        let p = von_mises_pmf(100, 30.0, 4.0);
        assert!((p.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        let argmax = (0..100).max_by(|&a, &b| p[a].total_cmp(&p[b])).unwrap();
        assert_eq!(argmax, 30);
        // Symmetric about the mean.
        assert!((p[25] - p[35]).abs() < 1e-15);
    }

    #[test]
    fn concentration_one_falls_to_one_over_e_a_quarter_turn_away() {
        // The paper's reading of κ = 1.0 (section 3).
        let p = von_mises_pmf(100, 0.0, 1.0);
        assert!((p[25] / p[0] - (-1.0f64).exp()).abs() < 1e-12);
    }

    #[test]
    fn moment_fit_recovers_mean_and_concentration() {
        let p = von_mises_pmf(40, 12.5, 3.0);
        let (mean, kappa) = fit_von_mises(&p);
        assert!((mean - 12.5).abs() < 1e-9, "mean {mean}");
        assert!((kappa - 3.0).abs() < 1e-6, "kappa {kappa}");
        assert!(kl_divergence(&p, &von_mises_pmf(40, mean, kappa)) < 1e-12);
    }
}

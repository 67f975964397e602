//! Turning natural parameters or PCA reconstructions into distributions,
//! in log space where it matters (DESIGN numerics notes).

/// The floor applied after the footnote-4 shift, so that KL(b ‖ r) stays
/// finite where the shifted reconstruction is exactly 0.
pub const RECONSTRUCTION_FLOOR: f64 = 1e-12;

/// log Σ exp(x_i), computed stably.
pub(crate) fn log_sum_exp(x: &[f64]) -> f64 {
    let max = x.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if !max.is_finite() {
        return max;
    }
    max + x.iter().map(|v| (v - max).exp()).sum::<f64>().ln()
}

/// Footnote 4 for a linear (PCA-style) reconstruction `x`, in place: shift it
/// to be non-negative (subtract its minimum when that is negative), floor at
/// [`RECONSTRUCTION_FLOOR`], and return the natural log of each entry. The
/// result is the log of the *unnormalised* reconstruction; subtract its
/// log-sum-exp to get the log of the normalised one.
pub(crate) fn footnote4_log(x: &mut [f64]) {
    let min = x.iter().copied().fold(f64::INFINITY, f64::min);
    let shift = if min < 0.0 { -min } else { 0.0 };
    for v in x.iter_mut() {
        *v = (*v + shift).max(RECONSTRUCTION_FLOOR).ln();
    }
}

/// exp(log_x − log Σ exp(log_x)): the normalised distribution whose
/// unnormalised log is `log_x`.
pub(crate) fn normalised_from_log(log_x: &[f64]) -> Vec<f64> {
    let lse = log_sum_exp(log_x);
    log_x.iter().map(|v| (v - lse).exp()).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_sum_exp_is_stable() {
        let x = [1000.0, 1000.0];
        assert!((log_sum_exp(&x) - (1000.0 + 2f64.ln())).abs() < 1e-12);
        let y = [-1000.0, -1000.0 + 3f64.ln()];
        assert!((log_sum_exp(&y) - (-1000.0 + 4f64.ln())).abs() < 1e-12);
    }

    #[test]
    fn footnote4_shifts_floors_and_normalises() {
        let mut x = vec![-1.0, 0.0, 1.0];
        footnote4_log(&mut x);
        let r = normalised_from_log(&x);
        // shifted to [0, 1, 2], floored, normalised by 3
        assert!((r[0] - RECONSTRUCTION_FLOOR / (3.0 + RECONSTRUCTION_FLOOR)).abs() < 1e-20);
        assert!((r[1] - 1.0 / 3.0).abs() < 1e-12);
        assert!((r[2] - 2.0 / 3.0).abs() < 1e-12);
        // already non-negative: no shift
        let mut y = vec![1.0, 3.0];
        footnote4_log(&mut y);
        let s = normalised_from_log(&y);
        assert!((s[0] - 0.25).abs() < 1e-12);
    }
}

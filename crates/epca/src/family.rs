//! The loss and link as a trait: an exponential family given by its convex
//! potential F, whose derivative f is the link (eq. 4), and the Bregman
//! divergence B_{F*}(b ‖ θ) = F(θ) − b·θ + F*(b) (eq. 5) as the loss.

use crate::vexp::Affine;
use crate::{recon, vexp};

/// An exponential family for E-PCA: reconstruction b ≈ f(U b̃) (eq. 4) with
/// loss Σ B_{F*}(b ‖ U b̃) (eq. 5), applied entry by entry.
///
/// This is the mathematical core only. The fit's fast paths (a vectorised
/// exponential, closed-form offsets, log-space reconstruction) live in a
/// crate-private supertrait, so the trait is sealed: [`Exponential`] (the
/// paper's link) and [`Gaussian`] (PCA) are the families there are.
pub trait Family:
    kernels::Kernels + Copy + Default + Send + Sync + std::fmt::Debug + 'static
{
    /// The link, the mean μ = f(θ) of natural parameter θ (eq. 4).
    fn mean(theta: f64) -> f64;

    /// The natural parameter of a mean, θ = f⁻¹(μ) for μ > 0.
    fn natural_of_mean(mean: f64) -> f64;

    /// The variance f'(θ) expressed through μ = f(θ): the Newton weight of eq. 21.
    fn variance(mean: f64) -> f64;

    /// The loss of one entry, the Bregman divergence
    /// B_{F*}(b ‖ θ) = F(θ) − bθ + F*(b) (eq. 5), ≥ 0 and zero at b = f(θ).
    fn divergence(b: f64, theta: f64) -> f64 {
        Self::potential(Self::mean(theta)) - b * theta + Self::dual(b)
    }
}

/// What the fit needs beyond [`Family`]: the potential, its dual, and the
/// hooks a family may override with a faster (SIMD) version. Public inside
/// a private module, so it bounds [`Family`] (sealing it) without being
/// nameable outside the crate.
pub(crate) mod kernels {
    use super::Family;
    use crate::vexp::Affine;

    /// The fit's view of a family (see the module documentation).
    pub trait Kernels {
        /// Name stored in model files (a file of one family does not load as another).
        const NAME: &'static str;
        /// Whether f'(θ) = f(θ), so the Newton weights D (eq. 21) are the means.
        const VARIANCE_IS_MEAN: bool;
        /// Whether F(θ) = f(θ), so a loss total is the sum of the means.
        const POTENTIAL_IS_MEAN: bool;

        /// F(θ) expressed through μ = f(θ).
        fn potential(mean: f64) -> f64;

        /// The convex dual F*(b); constant in the fit, added so the reported
        /// loss is the divergence itself (≥ 0).
        fn dual(b: f64) -> f64;

        /// Maps θ ↦ f(θ) in place and returns Σ F(θ).
        fn means_in_place(values: &mut [f64]) -> f64
        where
            Self: Family,
        {
            let mut total = 0.0;
            for v in values.iter_mut() {
                *v = Self::mean(*v);
                total += Self::potential(*v);
            }
            total
        }

        /// `out ← f(θ)` for the affine θ (as many rows as `out`); returns
        /// Σ F(θ) and, when given, adds F(θ_i) to `acc[i]`.
        fn affine_means(theta: Affine<'_>, out: &mut [f64], acc: Option<&mut [f64]>) -> f64
        where
            Self: Family,
        {
            let (coeffs, offset) = theta.split();
            let Affine { basis, stride, .. } = theta;
            let rows = out.len();
            out.fill(offset);
            for (a, &c) in coeffs.iter().enumerate() {
                for (o, &u) in out.iter_mut().zip(&basis[a * stride..a * stride + rows]) {
                    *o = u.mul_add(c, *o);
                }
            }
            let total = Self::means_in_place(out);
            if let Some(acc) = acc {
                for (p, &m) in acc.iter_mut().zip(out.iter()) {
                    *p += Self::potential(m);
                }
            }
            total
        }

        /// Σ F(θ_i) for a column of means whose plain sum is `mean_sum`.
        fn potential_sum(means: &[f64], mean_sum: f64) -> f64 {
            if Self::POTENTIAL_IS_MEAN {
                mean_sum
            } else {
                means.iter().map(|&m| Self::potential(m)).sum()
            }
        }

        /// The exact minimiser δ of Σ_i F(θ_i + δ) − Σ_i b_i (θ_i + δ) over a
        /// common offset δ, given Σ b (`data_sum`), Σ f(θ) (`mean_sum`) and the
        /// number of entries: it makes the reconstruction's mass equal the data's.
        fn offset_shift(data_sum: f64, mean_sum: f64, n_rows: usize) -> f64;

        /// f(θ + δ) expressed through μ = f(θ).
        fn shift_mean(mean: f64, shift: f64) -> f64;

        /// Maps natural parameters θ to the log of the unnormalised
        /// reconstruction, in place (subtract the log-sum-exp to normalise).
        fn log_reconstruction_in_place(theta: &mut [f64]);
    }
}

pub(crate) use kernels::Kernels;

/// The exponential link f(θ) = e^θ (eq. 6): Poisson errors, loss = the
/// unnormalised KL divergence UKL(b ‖ e^{U b̃}) (eq. 7, eq. 8).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Exponential;

impl Family for Exponential {
    fn mean(theta: f64) -> f64 {
        theta.clamp(vexp::EXP_MIN_ARG, vexp::EXP_MAX_ARG).exp()
    }

    fn natural_of_mean(mean: f64) -> f64 {
        mean.ln()
    }

    fn variance(mean: f64) -> f64 {
        mean
    }
}

impl Kernels for Exponential {
    const NAME: &'static str = "exponential";
    const VARIANCE_IS_MEAN: bool = true;
    const POTENTIAL_IS_MEAN: bool = true;

    fn potential(mean: f64) -> f64 {
        mean
    }

    /// F*(b) = b ln b − b, with 0 ln 0 = 0.
    fn dual(b: f64) -> f64 {
        if b > 0.0 { b * b.ln() - b } else { 0.0 }
    }

    /// The vectorised exponential.
    fn means_in_place(values: &mut [f64]) -> f64 {
        vexp::exp_in_place(values)
    }

    /// The vectorised affine exponential.
    fn affine_means(theta: Affine<'_>, out: &mut [f64], acc: Option<&mut [f64]>) -> f64 {
        vexp::affine_exp(theta, out, acc)
    }

    /// δ = ln(Σ b / Σ e^θ).
    fn offset_shift(data_sum: f64, mean_sum: f64, _n_rows: usize) -> f64 {
        (data_sum / mean_sum).ln()
    }

    fn shift_mean(mean: f64, shift: f64) -> f64 {
        mean * shift.exp()
    }

    /// ln e^θ = θ (eq. 28 in log space).
    fn log_reconstruction_in_place(_theta: &mut [f64]) {}
}

/// The identity link f(θ) = θ: Gaussian errors, loss = ½‖b − U b̃‖²; E-PCA
/// with this family is PCA without centring (eq. 2).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Gaussian;

impl Family for Gaussian {
    fn mean(theta: f64) -> f64 {
        theta
    }

    fn natural_of_mean(mean: f64) -> f64 {
        mean
    }

    fn variance(_mean: f64) -> f64 {
        1.0
    }
}

impl Kernels for Gaussian {
    const NAME: &'static str = "gaussian";
    const VARIANCE_IS_MEAN: bool = false;
    const POTENTIAL_IS_MEAN: bool = false;

    /// F(θ) = θ²/2.
    fn potential(mean: f64) -> f64 {
        0.5 * mean * mean
    }

    /// F*(b) = b²/2.
    fn dual(b: f64) -> f64 {
        0.5 * b * b
    }

    /// δ = (Σ b − Σ θ) / |S|.
    fn offset_shift(data_sum: f64, mean_sum: f64, n_rows: usize) -> f64 {
        (data_sum - mean_sum) / n_rows as f64
    }

    fn shift_mean(mean: f64, shift: f64) -> f64 {
        mean + shift
    }

    /// Footnote 4: shift non-negative, floor at 1e-12, take the log.
    fn log_reconstruction_in_place(theta: &mut [f64]) {
        recon::footnote4_log(theta);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check_family<F: Family>(thetas: &[f64], bs: &[f64]) {
        for &t in thetas {
            let mu = F::mean(t);
            // f = F' and f' = variance, by central differences.
            let h = 1e-5;
            let dpot = (F::potential(F::mean(t + h)) - F::potential(F::mean(t - h))) / (2.0 * h);
            assert!((dpot - mu).abs() <= 1e-6 * mu.abs().max(1.0));
            let dmean = (F::mean(t + h) - F::mean(t - h)) / (2.0 * h);
            assert!((dmean - F::variance(mu)).abs() <= 1e-6 * dmean.abs().max(1.0));
            for &b in bs {
                // A Bregman divergence is ≥ 0 and 0 at the matching mean.
                assert!(F::divergence(b, t) >= -1e-12);
            }
            let mut v = [t, t];
            let pot = F::means_in_place(&mut v);
            assert!((pot - 2.0 * F::potential(mu)).abs() <= 1e-12 * pot.abs().max(1.0));
            assert!((F::shift_mean(mu, 0.3) - F::mean(t + 0.3)).abs() <= 1e-12 * mu.abs().max(1.0));
        }
    }

    #[test]
    fn exponential_and_gaussian_are_consistent() {
        let thetas = [-5.0, -1.0, 0.0, 0.7, 2.0];
        let bs = [0.0, 0.1, 1.0, 3.0];
        check_family::<Exponential>(&thetas, &bs);
        check_family::<Gaussian>(&thetas, &bs);
        // divergence vanishes at b = f(θ)
        assert!(Exponential::divergence(0.5f64.exp(), 0.5).abs() < 1e-12);
        assert!(Gaussian::divergence(0.5, 0.5).abs() < 1e-15);
    }

    #[test]
    fn offset_shift_matches_masses() {
        let theta = [0.1f64, -0.4, 1.2];
        let sum_b = 2.5;
        for (fam_sum, shift, shifted_sum) in [
            {
                let s: f64 = theta.iter().map(|t| t.exp()).sum();
                let d = Exponential::offset_shift(sum_b, s, 3);
                (s, d, theta.iter().map(|t| (t + d).exp()).sum::<f64>())
            },
            {
                let s: f64 = theta.iter().sum();
                let d = Gaussian::offset_shift(sum_b, s, 3);
                (s, d, theta.iter().map(|t| t + d).sum::<f64>())
            },
        ] {
            assert!(fam_sum.is_finite() && shift.is_finite());
            assert!((shifted_sum - sum_b).abs() < 1e-12);
        }
    }
}

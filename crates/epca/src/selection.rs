//! Model selection by reconstruction quality (section 8, "Model Selection";
//! Figures 9 and 11): mean and standard deviation over the distributions of
//! KL(b ‖ r) (eq. 3), the unnormalised KL and the squared L2 error.

use rayon::prelude::*;

use crate::fitted::FittedModel;
use crate::recon::log_sum_exp;
use crate::{Distributions, EpcaError};

/// Mean and population standard deviation of one error over the distributions.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Summary {
    /// Mean.
    pub mean: f64,
    /// Population standard deviation (divides by n), as the paper's error bars.
    pub std: f64,
}

impl Summary {
    fn of(values: &[f64]) -> Self {
        let n = values.len().max(1) as f64;
        let mean = values.iter().sum::<f64>() / n;
        let var = values.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / n;
        Self {
            mean,
            std: var.sqrt(),
        }
    }
}

/// Reconstruction errors of one model on one set of distributions.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReconstructionErrors {
    /// KL(p ‖ r) with p = b/Σb and r the normalised reconstruction (eq. 3),
    /// computed in log space.
    pub kl: Summary,
    /// UKL(b ‖ x) = Σ b ln(b/x) − Σ b + Σ x with x the unnormalised
    /// reconstruction (see [`FittedModel::log_reconstruction`]): the loss of eq. 7.
    pub unnormalized_kl: Summary,
    /// ‖p − r‖², the squared L2 error of Figure 9a, on the reconstruction
    /// the model minimises it for: for PCA the raw linear reconstruction
    /// r = (μ + U b̃)/Σb ([`FittedModel::linear_reconstruction`]; footnote 4's
    /// shift-and-renormalise is applied for the KL only), for E-PCA the
    /// normalised eq. 28 reconstruction.
    pub l2: Summary,
}

/// The three errors for one distribution `b`, the log of its unnormalised
/// reconstruction and, for a linear model, its raw linear reconstruction
/// (used for the L2 error instead of the normalised one).
fn errors_of(b: &[f64], log_x: &[f64], linear: Option<&[f64]>) -> (f64, f64, f64) {
    let mass: f64 = b.iter().sum();
    let lse = log_sum_exp(log_x);
    let (mut kl, mut ukl, mut l2) = (0.0, 0.0, 0.0);
    for (&bi, &lx) in b.iter().zip(log_x) {
        let p = bi / mass;
        let log_r = lx - lse;
        if bi > 0.0 {
            kl += p * (p.ln() - log_r);
            ukl += bi * (bi.ln() - lx);
        }
        ukl += lx.exp();
        if linear.is_none() {
            let r = log_r.exp();
            l2 += (p - r) * (p - r);
        }
    }
    if let Some(x) = linear {
        l2 = b
            .iter()
            .zip(x)
            .map(|(&bi, &xi)| (bi - xi) * (bi - xi))
            .sum::<f64>()
            / (mass * mass);
    }
    (kl.max(0.0), (ukl - mass).max(0.0), l2)
}

/// Errors of `model` on `data`. With `coordinates` (l × n, column-major),
/// those are reconstructed (e.g. the training coordinates); without, every
/// column is first projected.
///
/// # Errors
/// [`EpcaError::SizeMismatch`] when the data's rows are not the model's dimension or
/// `coordinates` is not l × n; the model's projection errors.
pub fn reconstruction_errors<M: FittedModel + ?Sized>(
    model: &M,
    data: Distributions<'_>,
    coordinates: Option<&[f64]>,
) -> Result<ReconstructionErrors, EpcaError> {
    let l = model.n_bases();
    if data.n_rows() != model.dim() {
        return Err(EpcaError::SizeMismatch {
            what: "data rows vs the model's dimension",
            expected: model.dim(),
            found: data.n_rows(),
        });
    }
    if let Some(c) = coordinates
        && c.len() != l * data.n_cols()
    {
        return Err(EpcaError::SizeMismatch {
            what: "coordinates vs distributions x bases",
            expected: l * data.n_cols(),
            found: c.len(),
        });
    }
    let per: Vec<(f64, f64, f64)> = (0..data.n_cols())
        .into_par_iter()
        .map(|j| {
            let b = data.column(j);
            let coords = match coordinates {
                Some(c) => c[j * l..(j + 1) * l].to_vec(),
                None => model.project(b, None)?,
            };
            let log_x = model.log_reconstruction(&coords, b.iter().sum())?;
            let linear = model.linear_reconstruction(&coords)?;
            Ok(errors_of(b, &log_x, linear.as_deref()))
        })
        .collect::<Result<_, EpcaError>>()?;
    let pick = |f: fn(&(f64, f64, f64)) -> f64| per.iter().map(f).collect::<Vec<_>>();
    Ok(ReconstructionErrors {
        kl: Summary::of(&pick(|e| e.0)),
        unnormalized_kl: Summary::of(&pick(|e| e.1)),
        l2: Summary::of(&pick(|e| e.2)),
    })
}

/// One line of the model-selection table.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SelectionEntry {
    /// Number of bases l.
    pub bases: usize,
    /// Errors on the training data (fitted coordinates).
    pub training: ReconstructionErrors,
    /// Errors on held-out data (projected), when given.
    pub held_out: Option<ReconstructionErrors>,
}

/// Fits one model per l = 1..=`max_bases` with `fit` and reports the
/// reconstruction errors on the training data and, if given, on held-out data.
///
/// # Errors
/// The first error of `fit` or of [`reconstruction_errors`].
pub fn error_table<M: FittedModel>(
    training: Distributions<'_>,
    held_out: Option<Distributions<'_>>,
    max_bases: usize,
    mut fit: impl FnMut(usize) -> Result<M, EpcaError>,
) -> Result<Vec<SelectionEntry>, EpcaError> {
    (1..=max_bases)
        .map(|bases| {
            let model = fit(bases)?;
            let train =
                reconstruction_errors(&model, training, Some(model.training_coordinates()))?;
            let held_out = held_out
                .map(|h| reconstruction_errors(&model, h, None))
                .transpose()?;
            Ok(SelectionEntry {
                bases,
                training: train,
                held_out,
            })
        })
        .collect()
}

/// A row of the `errors.csv` schema shared with the reproduction scripts:
/// `method,bases,mean_kl,std_kl,mean_l2,std_l2`.
#[derive(Debug, Clone, PartialEq)]
pub struct ErrorRow {
    /// Method name (`pca`, `epca`, `epca-normalized`, …).
    pub method: String,
    /// Number of bases.
    pub bases: usize,
    /// Mean KL(b ‖ r).
    pub mean_kl: f64,
    /// Standard deviation of KL(b ‖ r).
    pub std_kl: f64,
    /// Mean squared L2 error.
    pub mean_l2: f64,
    /// Standard deviation of the squared L2 error.
    pub std_l2: f64,
}

impl ErrorRow {
    /// The CSV header line (without newline).
    pub const CSV_HEADER: &'static str = "method,bases,mean_kl,std_kl,mean_l2,std_l2";

    /// The row for `errors` of a `method` with `bases` bases.
    pub fn new(method: &str, bases: usize, errors: &ReconstructionErrors) -> Self {
        Self {
            method: method.to_string(),
            bases,
            mean_kl: errors.kl.mean,
            std_kl: errors.kl.std,
            mean_l2: errors.l2.mean,
            std_l2: errors.l2.std,
        }
    }

    /// The row as one CSV line (without newline), full precision.
    pub fn to_csv_line(&self) -> String {
        format!(
            "{},{},{:e},{:e},{:e},{:e}",
            self.method, self.bases, self.mean_kl, self.std_kl, self.mean_l2, self.std_l2
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn errors_vanish_for_a_perfect_reconstruction_and_kl_is_finite_with_underflow() {
        let b = [0.0, 0.25, 0.75];
        let log_x: Vec<f64> = b.iter().map(|v: &f64| v.max(1e-300).ln()).collect();
        let (kl, ukl, l2) = errors_of(&b, &log_x, None);
        assert!(kl.abs() < 1e-12 && ukl.abs() < 1e-12 && l2 < 1e-24);
        // A log reconstruction of -2000 underflows exp, but KL stays finite.
        let (kl, _, _) = errors_of(&[1.0, 0.0], &[-2000.0, 0.0], None);
        assert!((kl - 2000.0).abs() < 1e-9);
    }

    #[test]
    fn csv_row_has_the_schema_columns() {
        let s = Summary {
            mean: 0.5,
            std: 0.25,
        };
        let e = ReconstructionErrors {
            kl: s,
            unnormalized_kl: s,
            l2: Summary {
                mean: 1e-3,
                std: 0.0,
            },
        };
        let row = ErrorRow::new("epca", 3, &e);
        let line = row.to_csv_line();
        assert_eq!(
            line.split(',').count(),
            ErrorRow::CSV_HEADER.split(',').count()
        );
        assert!(line.starts_with("epca,3,5e-1,2.5e-1,1e-3,0e0"));
    }
}

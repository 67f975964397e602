//! The input: a validated, column-major matrix whose columns are
//! distributions (or counts).

use crate::EpcaError;

/// A borrowed |S| × n matrix B = [b_1 | … | b_n] (eq. 1), stored column-major:
/// entry (i, j) is `values[j * n_rows + i]`.
///
/// Construction checks that every entry is finite and non-negative and that
/// no column sums to zero; columns need not sum to one (counts are fine).
#[derive(Debug, Clone, Copy)]
pub struct Distributions<'a> {
    values: &'a [f64],
    n_rows: usize,
    n_cols: usize,
}

impl<'a> Distributions<'a> {
    /// Wraps `values` (column-major, `n_rows` entries per column) after
    /// validating it.
    ///
    /// # Errors
    /// [`EpcaError::Empty`], [`EpcaError::SizeMismatch`] when `values` is not whole columns,
    /// [`EpcaError::NonFinite`], [`EpcaError::Negative`] and [`EpcaError::ZeroColumn`] naming
    /// the entry or column.
    pub fn new(values: &'a [f64], n_rows: usize) -> Result<Self, EpcaError> {
        if n_rows == 0 || values.is_empty() {
            return Err(EpcaError::Empty);
        }
        if !values.len().is_multiple_of(n_rows) {
            return Err(EpcaError::SizeMismatch {
                what: "values vs a whole number of columns of n_rows rows",
                expected: values.len().div_ceil(n_rows) * n_rows,
                found: values.len(),
            });
        }
        let n_cols = values.len() / n_rows;
        for (column, col) in values.chunks_exact(n_rows).enumerate() {
            validate_column(col, column)?;
        }
        Ok(Self {
            values,
            n_rows,
            n_cols,
        })
    }

    /// Number of rows |S| (the dimension of each distribution).
    pub fn n_rows(&self) -> usize {
        self.n_rows
    }

    /// Number of columns n (distributions).
    pub fn n_cols(&self) -> usize {
        self.n_cols
    }

    /// Column `j` (panics if `j >= n_cols()`, like slice indexing).
    pub fn column(&self, j: usize) -> &'a [f64] {
        &self.values[j * self.n_rows..(j + 1) * self.n_rows]
    }

    /// All entries, column-major.
    pub fn values(&self) -> &'a [f64] {
        self.values
    }
}

/// Checks one distribution: finite, non-negative, positive total mass.
/// Returns its sum.
pub(crate) fn validate_column(col: &[f64], column: usize) -> Result<f64, EpcaError> {
    let mut sum = 0.0;
    for (row, &value) in col.iter().enumerate() {
        if !value.is_finite() {
            return Err(EpcaError::NonFinite { row, column, value });
        }
        if value < 0.0 {
            return Err(EpcaError::Negative { row, column, value });
        }
        sum += value;
    }
    if sum <= 0.0 || !sum.is_finite() {
        return Err(EpcaError::ZeroColumn { column });
    }
    Ok(sum)
}

/// Checks a single distribution given to `project`: right length and valid;
/// returns its sum (added lane-wise, so it may differ from
/// [`validate_column`]'s in the last bits).
pub(crate) fn validate_distribution(b: &[f64], dim: usize) -> Result<f64, EpcaError> {
    if b.len() != dim {
        return Err(EpcaError::SizeMismatch {
            what: "distribution entries vs the model's dimension",
            expected: dim,
            found: b.len(),
        });
    }
    // One vectorised pass: a NaN or infinite entry makes the sum non-finite,
    // a negative one the minimum negative; only then is the column walked
    // entry by entry, for the error that names the entry.
    let (sum, min) = pulp::Arch::new().dispatch(SumMin { values: b });
    if sum.is_finite() && sum > 0.0 && min >= 0.0 {
        return Ok(sum);
    }
    validate_column(b, 0)
}

/// Lane-wise sum and minimum of a slice (the sum in a fixed lane order).
struct SumMin<'a> {
    values: &'a [f64],
}

impl pulp::WithSimd for SumMin<'_> {
    type Output = (f64, f64);

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, simd: S) -> (f64, f64) {
        let (head, tail) = S::as_simd_f64s(self.values);
        let zero = simd.splat_f64s(0.0);
        let (mut s0, mut s1) = (zero, zero);
        let (mut m0, mut m1) = (zero, zero);
        let pairs = head.len() / 2;
        for k in 0..pairs {
            let (a, b) = (head[2 * k], head[2 * k + 1]);
            s0 = simd.add_f64s(s0, a);
            s1 = simd.add_f64s(s1, b);
            m0 = simd.min_f64s(m0, a);
            m1 = simd.min_f64s(m1, b);
        }
        if head.len() % 2 == 1 {
            let a = head[head.len() - 1];
            s0 = simd.add_f64s(s0, a);
            m0 = simd.min_f64s(m0, a);
        }
        let mut sum = simd.reduce_sum_f64s(simd.add_f64s(s0, s1));
        let mut min = simd.reduce_min_f64s(simd.min_f64s(m0, m1));
        for &v in tail {
            sum += v;
            min = min.min(v);
        }
        (sum, min)
    }
}

/// Checks the length and finiteness of a coordinate vector.
pub(crate) fn validate_coordinates(c: &[f64], n_bases: usize) -> Result<(), EpcaError> {
    if c.len() != n_bases {
        return Err(EpcaError::SizeMismatch {
            what: "coordinates vs the model's bases",
            expected: n_bases,
            found: c.len(),
        });
    }
    if let Some((index, &value)) = c.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(EpcaError::NonFiniteCoordinate { index, value });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn accepts_counts_and_reports_shape() {
        let v = [1.0, 2.0, 0.0, 0.0, 0.5, 0.5];
        let d = Distributions::new(&v, 3).unwrap();
        assert_eq!((d.n_rows(), d.n_cols()), (3, 2));
        assert_eq!(d.column(1), &[0.0, 0.5, 0.5]);
    }

    #[test]
    fn rejects_each_error_class() {
        assert!(matches!(Distributions::new(&[], 3), Err(EpcaError::Empty)));
        assert!(matches!(
            Distributions::new(&[1.0, 2.0], 3),
            Err(EpcaError::SizeMismatch { .. })
        ));
        assert!(matches!(
            Distributions::new(&[1.0, f64::NAN], 2),
            Err(EpcaError::NonFinite {
                row: 1,
                column: 0,
                ..
            })
        ));
        assert!(matches!(
            Distributions::new(&[1.0, 0.0, -0.1, 1.0], 2),
            Err(EpcaError::Negative {
                row: 0,
                column: 1,
                ..
            })
        ));
        assert!(matches!(
            Distributions::new(&[1.0, 0.0, 0.0, 0.0], 2),
            Err(EpcaError::ZeroColumn { column: 1 })
        ));
    }
}

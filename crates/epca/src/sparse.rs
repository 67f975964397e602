//! Distributions stored by their non-zero entries (compressed sparse
//! columns): beliefs over large grids are mostly zeros, and a million-state
//! problem cannot hold its data matrix densely.

use crate::{Distributions, EpcaError};

/// A |S| × n matrix B = [b_1 | … | b_n] (eq. 1) of distributions or counts,
/// keeping only the non-zero entries of each column, rows increasing.
///
/// Construction checks what [`Distributions::new`] checks (finite, ≥ 0, no
/// column summing to zero) plus that row indices are in range and strictly
/// increasing within a column. Explicit zeros are dropped.
#[derive(Debug, Clone, PartialEq)]
pub struct SparseDistributions {
    n_rows: usize,
    col_ptr: Vec<usize>,
    rows: Vec<usize>,
    values: Vec<f64>,
}

impl SparseDistributions {
    /// Builds the matrix from its columns, each an iterator of (row, value).
    ///
    /// # Errors
    /// [`EpcaError::Empty`] for no rows or no columns, [`EpcaError::RowIndex`]
    /// for a row out of range or out of order, and the entry errors of
    /// [`Distributions::new`].
    pub fn from_columns<C>(
        n_rows: usize,
        columns: impl IntoIterator<Item = C>,
    ) -> Result<Self, EpcaError>
    where
        C: IntoIterator<Item = (usize, f64)>,
    {
        let mut out = Self {
            n_rows,
            col_ptr: vec![0],
            rows: Vec::new(),
            values: Vec::new(),
        };
        for (column, entries) in columns.into_iter().enumerate() {
            let start = out.rows.len();
            let mut sum = 0.0;
            for (row, value) in entries {
                let in_order = out.rows.len() == start || out.rows[out.rows.len() - 1] < row;
                if row >= n_rows || !in_order {
                    return Err(EpcaError::RowIndex {
                        row,
                        column,
                        n_rows,
                    });
                }
                if !value.is_finite() {
                    return Err(EpcaError::NonFinite { row, column, value });
                }
                if value < 0.0 {
                    return Err(EpcaError::Negative { row, column, value });
                }
                if value != 0.0 {
                    out.rows.push(row);
                    out.values.push(value);
                    sum += value;
                }
            }
            if !(sum > 0.0 && sum.is_finite()) {
                return Err(EpcaError::ZeroColumn { column });
            }
            out.col_ptr.push(out.rows.len());
        }
        if n_rows == 0 || out.n_cols() == 0 {
            return Err(EpcaError::Empty);
        }
        Ok(out)
    }

    /// The non-zero entries of validated dense data.
    pub fn from_dense(data: Distributions<'_>) -> Self {
        let mut out = Self {
            n_rows: data.n_rows(),
            col_ptr: Vec::with_capacity(data.n_cols() + 1),
            rows: Vec::new(),
            values: Vec::new(),
        };
        out.col_ptr.push(0);
        for j in 0..data.n_cols() {
            for (i, &v) in data.column(j).iter().enumerate() {
                if v != 0.0 {
                    out.rows.push(i);
                    out.values.push(v);
                }
            }
            out.col_ptr.push(out.rows.len());
        }
        out
    }

    /// Number of rows |S|.
    pub fn n_rows(&self) -> usize {
        self.n_rows
    }

    /// Number of columns n.
    pub fn n_cols(&self) -> usize {
        self.col_ptr.len() - 1
    }

    /// Number of stored (non-zero) entries.
    pub fn nnz(&self) -> usize {
        self.rows.len()
    }

    /// Column `j` as (rows, values), rows increasing (panics if `j >= n_cols()`,
    /// like slice indexing).
    pub fn column(&self, j: usize) -> (&[usize], &[f64]) {
        let range = self.col_ptr[j]..self.col_ptr[j + 1];
        (&self.rows[range.clone()], &self.values[range])
    }

    /// The dense column-major matrix (|S| · n entries).
    pub fn to_dense(&self) -> Vec<f64> {
        let mut out = vec![0.0; self.n_rows * self.n_cols()];
        for j in 0..self.n_cols() {
            let (rows, values) = self.column(j);
            for (&i, &v) in rows.iter().zip(values) {
                out[j * self.n_rows + i] = v;
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trips_dense_data_and_rejects_bad_entries() {
        let dense = [0.0, 2.0, 0.0, 1.0, 0.0, 0.5];
        let d = Distributions::new(&dense, 3).unwrap();
        let s = SparseDistributions::from_dense(d);
        assert_eq!((s.n_rows(), s.n_cols(), s.nnz()), (3, 2, 3));
        assert_eq!(s.column(1), (&[0, 2][..], &[1.0, 0.5][..]));
        assert_eq!(s.to_dense(), dense);
        let built = SparseDistributions::from_columns(
            3,
            [vec![(1, 2.0)], vec![(0, 1.0), (1, 0.0), (2, 0.5)]],
        )
        .unwrap();
        assert_eq!(built, s);
        let err =
            |cols: Vec<Vec<(usize, f64)>>| SparseDistributions::from_columns(3, cols).unwrap_err();
        assert!(matches!(
            err(vec![vec![(3, 1.0)]]),
            EpcaError::RowIndex {
                row: 3,
                column: 0,
                ..
            }
        ));
        assert!(matches!(
            err(vec![vec![(1, 1.0)], vec![(2, 1.0), (1, 1.0)]]),
            EpcaError::RowIndex {
                row: 1,
                column: 1,
                ..
            }
        ));
        assert!(matches!(
            err(vec![vec![(0, -1.0)]]),
            EpcaError::Negative { row: 0, .. }
        ));
        assert!(matches!(
            err(vec![vec![(0, f64::NAN)]]),
            EpcaError::NonFinite { row: 0, .. }
        ));
        assert!(matches!(
            err(vec![vec![(0, 0.0)]]),
            EpcaError::ZeroColumn { column: 0 }
        ));
        assert!(matches!(err(vec![]), EpcaError::Empty));
    }
}

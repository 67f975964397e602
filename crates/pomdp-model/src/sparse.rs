//! Compressed sparse row matrices of probabilities.

use serde::{Deserialize, Serialize};

use crate::ModelError;

/// A compressed-sparse-row matrix of `f64`.
///
/// Row `i` holds the column indices `indices[indptr[i]..indptr[i + 1]]`
/// (strictly increasing) and their values. Explicit zeros are not stored.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CsrMatrix {
    n_rows: usize,
    n_cols: usize,
    indptr: Vec<usize>,
    indices: Vec<u32>,
    values: Vec<f64>,
}

impl CsrMatrix {
    /// Builds a matrix from `(row, column, value)` triplets in any order.
    ///
    /// A later triplet for the same cell overrides an earlier one (the `.pomdp`
    /// format's rule); zeros are dropped after overriding.
    ///
    /// # Errors
    /// [`ModelError::TooLarge`] for more columns than a `u32` indexes,
    /// [`ModelError::EntryOutOfRange`] for a triplet outside the matrix.
    pub fn from_triplets(
        n_rows: usize,
        n_cols: usize,
        triplets: impl IntoIterator<Item = (usize, usize, f64)>,
    ) -> Result<Self, ModelError> {
        if n_cols > u32::MAX as usize {
            return Err(ModelError::TooLarge {
                what: "matrix columns",
                size: n_cols,
                limit: u32::MAX as usize,
            });
        }
        // Keep the insertion order so that the last write wins after a stable sort.
        let mut entries: Vec<(usize, usize, f64)> = Vec::new();
        for (r, c, v) in triplets {
            if r >= n_rows || c >= n_cols {
                return Err(ModelError::EntryOutOfRange {
                    row: r,
                    column: c,
                    n_rows,
                    n_cols,
                });
            }
            entries.push((r, c, v));
        }
        entries.sort_by_key(|&(r, c, _)| (r, c));
        let mut indptr = vec![0usize; n_rows + 1];
        let mut indices = Vec::with_capacity(entries.len());
        let mut values = Vec::with_capacity(entries.len());
        let mut i = 0;
        while i < entries.len() {
            let (r, c, _) = entries[i];
            let mut j = i;
            while j + 1 < entries.len() && entries[j + 1].0 == r && entries[j + 1].1 == c {
                j += 1;
            }
            let v = entries[j].2;
            if v != 0.0 {
                indices.push(c as u32);
                values.push(v);
                indptr[r + 1] += 1;
            }
            i = j + 1;
        }
        for r in 0..n_rows {
            indptr[r + 1] += indptr[r];
        }
        Ok(Self {
            n_rows,
            n_cols,
            indptr,
            indices,
            values,
        })
    }

    /// Builds a matrix from its rows, each a list of `(column, value)` pairs.
    ///
    /// # Errors
    /// As [`CsrMatrix::from_triplets`].
    pub fn from_rows(
        n_cols: usize,
        rows: impl IntoIterator<Item = Vec<(usize, f64)>>,
    ) -> Result<Self, ModelError> {
        let mut n_rows = 0;
        let triplets: Vec<(usize, usize, f64)> = rows
            .into_iter()
            .enumerate()
            .flat_map(|(r, row)| {
                n_rows = r + 1;
                row.into_iter().map(move |(c, v)| (r, c, v))
            })
            .collect();
        Self::from_triplets(n_rows, n_cols, triplets)
    }

    /// A matrix from CSR arrays that the caller guarantees are well formed
    /// (increasing columns per row, no explicit zeros).
    pub(crate) fn from_parts(
        n_rows: usize,
        n_cols: usize,
        indptr: Vec<usize>,
        indices: Vec<u32>,
        values: Vec<f64>,
    ) -> Self {
        let m = Self {
            n_rows,
            n_cols,
            indptr,
            indices,
            values,
        };
        debug_assert!(m.check_structure().is_ok());
        m
    }

    /// The `n × n` identity matrix.
    pub fn identity(n: usize) -> Self {
        Self {
            n_rows: n,
            n_cols: n,
            indptr: (0..=n).collect(),
            indices: (0..n as u32).collect(),
            values: vec![1.0; n],
        }
    }

    /// Number of rows.
    pub fn n_rows(&self) -> usize {
        self.n_rows
    }

    /// Number of columns.
    pub fn n_cols(&self) -> usize {
        self.n_cols
    }

    /// Number of stored (non-zero) entries.
    pub fn nnz(&self) -> usize {
        self.values.len()
    }

    /// Row `i` as parallel slices of column indices and values.
    pub fn row(&self, i: usize) -> (&[u32], &[f64]) {
        let span = self.indptr[i]..self.indptr[i + 1];
        (&self.indices[span.clone()], &self.values[span])
    }

    /// The value at `(i, j)`, zero when not stored.
    pub fn get(&self, i: usize, j: usize) -> f64 {
        let (cols, vals) = self.row(i);
        match cols.binary_search(&(j as u32)) {
            Ok(k) => vals[k],
            Err(_) => 0.0,
        }
    }

    /// Iterates over rows as `(row, columns, values)`.
    pub fn rows(&self) -> impl Iterator<Item = (usize, &[u32], &[f64])> {
        (0..self.n_rows).map(move |i| {
            let (c, v) = self.row(i);
            (i, c, v)
        })
    }

    /// `out = xᵀ M`, i.e. `out[j] = Σ_i x[i] M[i, j]` (a row vector times the matrix).
    ///
    /// This is the belief prediction of eq. 34 when `M` is a transition matrix.
    ///
    /// # Panics
    /// If `x` is not of length `n_rows` or `out` not of length `n_cols`.
    pub fn left_mul_into(&self, x: &[f64], out: &mut [f64]) {
        assert_eq!(
            x.len(),
            self.n_rows,
            "left_mul_into: x has the wrong length"
        );
        assert_eq!(
            out.len(),
            self.n_cols,
            "left_mul_into: out has the wrong length"
        );
        out.fill(0.0);
        for (i, &xi) in x.iter().enumerate() {
            if xi == 0.0 {
                continue;
            }
            let (cols, vals) = self.row(i);
            for (&c, &v) in cols.iter().zip(vals) {
                out[c as usize] += xi * v;
            }
        }
    }

    /// The transpose, as a new CSR matrix (the columns of `self` become rows).
    pub fn transpose(&self) -> Self {
        let mut counts = vec![0usize; self.n_cols + 1];
        for &c in &self.indices {
            counts[c as usize + 1] += 1;
        }
        for j in 0..self.n_cols {
            counts[j + 1] += counts[j];
        }
        let mut next = counts.clone();
        let mut indices = vec![0u32; self.nnz()];
        let mut values = vec![0.0; self.nnz()];
        for (i, cols, vals) in self.rows() {
            for (&c, &v) in cols.iter().zip(vals) {
                let k = next[c as usize];
                indices[k] = i as u32;
                values[k] = v;
                next[c as usize] += 1;
            }
        }
        Self {
            n_rows: self.n_cols,
            n_cols: self.n_rows,
            indptr: counts,
            indices,
            values,
        }
    }

    /// Checks the CSR invariants (used when loading untrusted saved models).
    pub(crate) fn check_structure(&self) -> Result<(), String> {
        if Some(self.indptr.len()) != self.n_rows.checked_add(1)
            || self.indptr[0] != 0
            || *self.indptr.last().unwrap_or(&0) != self.values.len()
            || self.indices.len() != self.values.len()
        {
            return Err("row pointers do not match the stored entries".into());
        }
        // Monotone pointers from 0 to nnz: every row's span is then in bounds.
        if let Some(i) = self.indptr.windows(2).position(|w| w[0] > w[1]) {
            return Err(format!("row pointers decrease at row {i}"));
        }
        for i in 0..self.n_rows {
            let cols = &self.indices[self.indptr[i]..self.indptr[i + 1]];
            if cols.windows(2).any(|w| w[0] >= w[1]) {
                return Err(format!("column indices of row {i} are not increasing"));
            }
            if cols.iter().any(|&c| c as usize >= self.n_cols) {
                return Err(format!("row {i} has a column index out of range"));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn later_triplets_override_and_zeros_are_dropped() {
        let m =
            CsrMatrix::from_triplets(2, 3, [(0, 1, 0.5), (1, 2, 1.0), (0, 1, 0.25), (1, 0, 0.0)])
                .unwrap();
        assert_eq!(m.get(0, 1), 0.25);
        assert_eq!(m.get(1, 0), 0.0);
        assert_eq!(m.nnz(), 2);
    }

    #[test]
    fn left_mul_and_transpose_agree() {
        let m = CsrMatrix::from_triplets(2, 2, [(0, 0, 0.3), (0, 1, 0.7), (1, 1, 1.0)]).unwrap();
        let mut out = vec![0.0; 2];
        m.left_mul_into(&[0.5, 0.5], &mut out);
        assert!((out[0] - 0.15).abs() < 1e-15 && (out[1] - 0.85).abs() < 1e-15);
        let t = m.transpose();
        assert_eq!(t.get(1, 0), 0.7);
        assert_eq!(t.transpose(), m);
    }

    #[test]
    fn out_of_range_entries_are_errors() {
        assert!(CsrMatrix::from_triplets(2, 2, [(2, 0, 1.0)]).is_err());
    }
}

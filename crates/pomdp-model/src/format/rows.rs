//! Sparse accumulation of T or O statements with the format's override rule
//! (a later statement overwrites what an earlier one wrote).
//!
//! Every row keeps a *base* (what the last whole-row statement wrote: zero,
//! a constant, or a shared sparse vector) and the single entries written
//! since. Wildcards therefore cost one small record per row touched, never a
//! dense |S| × |S| table.

use std::rc::Rc;

use crate::CsrMatrix;

/// What the last whole-row write left in a row.
#[derive(Debug, Clone)]
enum Base {
    Zero,
    /// Every column holds this (non-zero) value (`uniform`, or `*` in the last position).
    Constant(f64),
    /// Non-zero `(column, value)` pairs in increasing column order, shared
    /// between the rows a wildcard statement wrote.
    Sparse(Rc<[(u32, f64)]>),
}

/// One row being accumulated.
#[derive(Debug, Clone)]
struct RowAcc {
    base: Base,
    /// Single entries written after the base, in file order.
    entries: Vec<(u32, f64)>,
    /// Where the row was last written (0 when never).
    line: u32,
    column: u32,
}

/// Where a row was last written, for error messages.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Origin {
    /// 1-based line, 0 when no statement wrote the row.
    pub(crate) line: usize,
    /// 1-based column.
    pub(crate) column: usize,
}

impl RowAcc {
    /// At most this many non-zeros in the final row (the base's plus the entries).
    fn bound(&self, n_cols: usize) -> u64 {
        let base = match &self.base {
            Base::Zero => 0,
            Base::Constant(_) => n_cols,
            Base::Sparse(pairs) => pairs.len(),
        };
        (base + self.entries.len()) as u64
    }
}

/// Bytes of one row record while a file is read.
pub(crate) const RECORD_BYTES: u64 = std::mem::size_of::<RowAcc>() as u64;

/// Bytes of one single entry kept in a row record.
pub(crate) const ENTRY_BYTES: u64 = std::mem::size_of::<(u32, f64)>() as u64;

/// The rows of one matrix per action (`n_actions` matrices of `n_rows` × `n_cols`).
///
/// It keeps two running totals so the reader can bound its memory after
/// every statement in O(1): the non-zeros the final matrices can have at
/// most, and the single entries held now.
#[derive(Debug)]
pub(crate) struct RowTable {
    n_rows: usize,
    n_cols: usize,
    rows: Vec<RowAcc>,
    nonzero_bound: u64,
    entries: u64,
}

impl RowTable {
    /// All rows zero and never written; `None` when memory for the rows
    /// cannot be had (an absurd declared size), so the caller can say so.
    pub(crate) fn new(n_actions: usize, n_rows: usize, n_cols: usize) -> Option<Self> {
        let empty = RowAcc {
            base: Base::Zero,
            entries: Vec::new(),
            line: 0,
            column: 0,
        };
        let n = n_actions.checked_mul(n_rows)?;
        let mut rows = Vec::new();
        rows.try_reserve_exact(n).ok()?;
        rows.resize(n, empty);
        Some(Self {
            n_rows,
            n_cols,
            rows,
            nonzero_bound: 0,
            entries: 0,
        })
    }

    /// At most this many non-zeros in the final matrices, all actions together.
    pub(crate) fn nonzero_bound(&self) -> u64 {
        self.nonzero_bound
    }

    /// Room for single entries held now (each [`ENTRY_BYTES`]): the
    /// capacity of the rows' entry vectors, which is the memory they take.
    pub(crate) fn entries(&self) -> u64 {
        self.entries
    }

    /// Applies `write` to one row, keeping the running totals.
    fn update(
        &mut self,
        action: usize,
        row: usize,
        origin: Origin,
        write: impl FnOnce(&mut RowAcc),
    ) {
        let n_cols = self.n_cols;
        let acc = &mut self.rows[action * self.n_rows + row];
        let (bound, entries) = (acc.bound(n_cols), acc.entries.capacity() as u64);
        acc.line = origin.line as u32;
        acc.column = origin.column as u32;
        write(acc);
        self.nonzero_bound = self.nonzero_bound - bound + acc.bound(n_cols);
        self.entries = self.entries - entries + acc.entries.capacity() as u64;
    }

    /// Overwrites one entry.
    pub(crate) fn set_entry(
        &mut self,
        action: usize,
        row: usize,
        col: usize,
        value: f64,
        origin: Origin,
    ) {
        self.update(action, row, origin, |acc| {
            if value != 0.0 || !matches!(acc.base, Base::Zero) || !acc.entries.is_empty() {
                acc.entries.push((col as u32, value));
            }
        });
    }

    /// Overwrites a whole row with a constant.
    pub(crate) fn set_constant(&mut self, action: usize, row: usize, value: f64, origin: Origin) {
        self.update(action, row, origin, |acc| {
            acc.base = if value == 0.0 {
                Base::Zero
            } else {
                Base::Constant(value)
            };
            acc.entries = Vec::new();
        });
    }

    /// Overwrites a whole row with a sparse vector (non-zero pairs in increasing column order).
    pub(crate) fn set_sparse(
        &mut self,
        action: usize,
        row: usize,
        values: &Rc<[(u32, f64)]>,
        origin: Origin,
    ) {
        self.update(action, row, origin, |acc| {
            acc.base = Base::Sparse(Rc::clone(values));
            acc.entries = Vec::new();
        });
    }

    /// Where row `row` of `action` was last written.
    pub(crate) fn origin(&self, action: usize, row: usize) -> Origin {
        let acc = &self.rows[action * self.n_rows + row];
        Origin {
            line: acc.line as usize,
            column: acc.column as usize,
        }
    }

    /// The final matrix of `action`: base merged with the later entries, zeros dropped.
    pub(crate) fn matrix(&self, action: usize) -> CsrMatrix {
        let mut indptr = Vec::with_capacity(self.n_rows + 1);
        indptr.push(0);
        let mut indices = Vec::new();
        let mut values = Vec::new();
        let mut overrides: Vec<(u32, f64)> = Vec::new();
        for acc in &self.rows[action * self.n_rows..(action + 1) * self.n_rows] {
            overrides.clear();
            overrides.extend_from_slice(&acc.entries);
            // Stable sort keeps file order within a column; keep the last write.
            overrides.sort_by_key(|&(c, _)| c);
            overrides.reverse();
            overrides.dedup_by_key(|&mut (c, _)| c);
            overrides.reverse();
            let n_cols = self.n_cols as u32;
            let base: Box<dyn Iterator<Item = (u32, f64)> + '_> = match &acc.base {
                Base::Zero => Box::new(std::iter::empty()),
                Base::Constant(v) => Box::new((0..n_cols).map(move |c| (c, *v))),
                Base::Sparse(pairs) => Box::new(pairs.iter().copied()),
            };
            merge_into(base, &overrides, &mut indices, &mut values);
            indptr.push(indices.len());
        }
        CsrMatrix::from_parts(self.n_rows, self.n_cols, indptr, indices, values)
    }
}

/// Merges a sorted base row with sorted, deduplicated overrides (which win),
/// appending the non-zero results.
fn merge_into(
    base: impl Iterator<Item = (u32, f64)>,
    overrides: &[(u32, f64)],
    indices: &mut Vec<u32>,
    values: &mut Vec<f64>,
) {
    let mut push = |(c, v): (u32, f64)| {
        if v != 0.0 {
            indices.push(c);
            values.push(v);
        }
    };
    let mut over = overrides.iter().copied().peekable();
    for (c, v) in base {
        while let Some(&(oc, _)) = over.peek() {
            if oc >= c {
                break;
            }
            push(over.next().expect("peeked"));
        }
        match over.peek() {
            Some(&(oc, ov)) if oc == c => {
                push((oc, ov));
                over.next();
            }
            _ => push((c, v)),
        }
    }
    over.for_each(push);
}

#[cfg(test)]
mod tests {
    use super::*;

    const AT: Origin = Origin { line: 1, column: 1 };

    #[test]
    fn later_writes_override_bases_and_entries() {
        let mut t = RowTable::new(1, 3, 3).unwrap();
        t.set_constant(0, 0, 0.25, AT);
        t.set_entry(0, 0, 1, 0.5, AT);
        t.set_entry(0, 0, 2, 0.0, AT);
        let shared: Rc<[(u32, f64)]> = vec![(0, 0.4), (2, 0.6)].into();
        t.set_entry(0, 1, 1, 0.9, AT);
        t.set_sparse(0, 1, &shared, AT);
        t.set_entry(0, 1, 1, 0.1, AT);
        t.set_entry(0, 2, 2, 0.3, AT);
        t.set_entry(0, 2, 2, 0.7, AT);
        let m = t.matrix(0);
        assert_eq!(m.row(0), (&[0u32, 1][..], &[0.25, 0.5][..]));
        assert_eq!(m.row(1), (&[0u32, 1, 2][..], &[0.4, 0.1, 0.6][..]));
        assert_eq!(m.row(2), (&[2u32][..], &[0.7][..]));
        // Row 0: 3 (constant) + 2 entries; row 1: 2 (sparse) + 1; row 2: 2 entries.
        assert_eq!(t.nonzero_bound(), 10);
        let held: usize = t.rows.iter().map(|r| r.entries.capacity()).sum();
        assert!(held >= 5);
        assert_eq!(t.entries(), held as u64);
        let nnz: usize = (0..3).map(|r| m.row(r).0.len()).sum();
        assert!(nnz as u64 <= t.nonzero_bound());
    }
}

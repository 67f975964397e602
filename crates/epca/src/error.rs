//! The error type of this crate.

/// What can go wrong fitting, projecting, reconstructing or loading a model.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum EpcaError {
    /// A vector or matrix of the wrong size.
    #[error("size mismatch: {what}: expected {expected}, found {found}")]
    SizeMismatch {
        /// What was measured against what.
        what: &'static str,
        /// The size the model or the other argument dictates.
        expected: usize,
        /// The size found.
        found: usize,
    },

    /// A coordinate (given to `project` as a warm start, or to
    /// `reconstruct`) that is NaN or infinite.
    #[error("coordinate {index} is {value}; coordinates must be finite numbers")]
    NonFiniteCoordinate {
        /// Its position.
        index: usize,
        /// Its value.
        value: f64,
    },

    /// The data matrix has no rows or no columns.
    #[error(
        "the data matrix is empty: it needs at least one row (state) and one column (distribution)"
    )]
    Empty,

    /// An entry of the data is NaN or infinite.
    #[error("entry (row {row}, column {column}) is {value}; every entry must be a finite number")]
    NonFinite {
        /// Row (state) index, from 0.
        row: usize,
        /// Column (distribution) index, from 0.
        column: usize,
        /// The offending value.
        value: f64,
    },

    /// An entry of the data is negative.
    #[error(
        "entry (row {row}, column {column}) is negative ({value}); distributions and counts must be >= 0"
    )]
    Negative {
        /// Row (state) index, from 0.
        row: usize,
        /// Column (distribution) index, from 0.
        column: usize,
        /// The offending value.
        value: f64,
    },

    /// A sparse column names a row out of range, or rows out of increasing order.
    #[error(
        "column {column} has an entry at row {row}, out of range (rows 0..{n_rows}) or not after the previous entry's row"
    )]
    RowIndex {
        /// The row index given.
        row: usize,
        /// Column (distribution) index, from 0.
        column: usize,
        /// Number of rows of the matrix.
        n_rows: usize,
    },
    /// A column of the data sums to zero, so it is no distribution.
    #[error("column {column} sums to zero; every distribution needs some positive mass")]
    ZeroColumn {
        /// Column (distribution) index, from 0.
        column: usize,
    },

    /// A parameter is out of its allowed range (found by `check`).
    #[error("invalid parameter `{name}`: {reason}")]
    InvalidParameter {
        /// The parameter's builder name.
        name: &'static str,
        /// Why the value is rejected and what is allowed.
        reason: String,
    },

    /// More bases were asked for than the data allows.
    #[error("{requested} bases requested, but at most {max} are possible here ({why})")]
    TooManyBases {
        /// Bases requested.
        requested: usize,
        /// Largest number allowed.
        max: usize,
        /// Which size limits it.
        why: &'static str,
    },

    /// A dense decomposition (SVD or QR) did not converge.
    #[error("the {0} did not converge; check the data for extreme values")]
    Decomposition(&'static str),

    /// Reading or writing a model file failed.
    #[error("I/O error: {0}")]
    Io(#[from] std::io::Error),

    /// A model file is truncated, corrupted, of another format or of another kind.
    ///
    /// Prose on purpose: the causes (no magic bytes, another format version,
    /// a model of another kind or family, a body that does not decode, sizes
    /// that disagree or would need more memory than a model file may) are
    /// all answered by refusing the file, and each message tells the person
    /// which of them the bytes showed.
    #[error("not a valid model file: {0}")]
    Format(String),
}

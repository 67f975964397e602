//! The error type of this crate.

/// Everything that can go wrong building, validating, reading or writing a POMDP.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ModelError {
    /// Sizes that disagree (a matrix of the wrong shape, an index out of range).
    #[error("size mismatch: {0}")]
    Size(String),
    /// A transition or observation row that is not a probability distribution.
    #[error(
        "{kind} row for action {action}, {row_kind} {row} sums to {sum} (expected 1 within {tolerance})"
    )]
    RowSum {
        /// `"transition"` or `"observation"`.
        kind: &'static str,
        /// The action's index (and name, when it has one).
        action: String,
        /// `"state"` for T(·|s,a), `"next state"` for O(·|s',a).
        row_kind: &'static str,
        /// The row's state (index and name).
        row: String,
        /// The sum found.
        sum: f64,
        /// The tolerance used.
        tolerance: f64,
    },
    /// A negative or non-finite number where a probability or reward belongs.
    #[error("invalid value {value} in {location}")]
    InvalidValue {
        /// Where it was found, in words.
        location: String,
        /// The offending value.
        value: f64,
    },
    /// The initial belief is not a distribution.
    #[error("initial belief: {0}")]
    InitialBelief(String),
    /// The discount is outside [0, 1].
    #[error("discount {0} is outside [0, 1]")]
    Discount(f64),
    /// A `.pomdp` file that does not follow the grammar.
    #[error("{file}:{line}:{column}: {message}")]
    Parse {
        /// The file name (or `<input>` for in-memory text).
        file: String,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// What was found and what was expected.
        message: String,
    },
    /// A saved model that is truncated, foreign or of another format version.
    #[error("saved model {file}: {message}")]
    SavedModel {
        /// The file name.
        file: String,
        /// What is wrong.
        message: String,
    },
    /// A file whose model would need more memory than the reader's
    /// [`crate::ReadLimits`] allow (a saved model; `.pomdp` text reports it as
    /// a [`ModelError::Parse`] at the statement responsible).
    #[error("{file}: {message}")]
    TooLarge {
        /// The file name.
        file: String,
        /// What would need how much, and the limit.
        message: String,
    },
    /// A parameter out of its allowed range.
    #[error("invalid parameter `{name}`: {reason}")]
    InvalidParameter {
        /// The parameter's name.
        name: &'static str,
        /// Why the value is refused and what is allowed.
        reason: String,
    },
    /// A model that cannot be written in the requested format (e.g. a name
    /// the `.pomdp` grammar cannot express).
    #[error("cannot write the model: {0}")]
    Write(String),
    /// An I/O failure, with the path involved.
    #[error("{path}: {source}")]
    Io {
        /// The file involved.
        path: String,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
}

//! The error type of this crate.

/// Everything that can go wrong building, validating, reading or writing a POMDP.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ModelError {
    /// Sizes that disagree (a matrix of the wrong shape, a reward vector
    /// or a name list of the wrong length).
    #[error("size mismatch: {what}: expected {expected}, found {found}")]
    SizeMismatch {
        /// What was measured, in words (with the action's name where it has one).
        what: String,
        /// The size the model's spaces dictate.
        expected: usize,
        /// The size found.
        found: usize,
    },
    /// A sparse-matrix entry outside the matrix.
    #[error("entry ({row}, {column}) is outside a {n_rows} x {n_cols} matrix")]
    EntryOutOfRange {
        /// The entry's row.
        row: usize,
        /// The entry's column.
        column: usize,
        /// The matrix's rows.
        n_rows: usize,
        /// The matrix's columns.
        n_cols: usize,
    },
    /// A POMDP without states, actions or observations.
    #[error(
        "a POMDP needs at least one state, action and observation \
         (got {states}, {actions}, {observations})"
    )]
    Empty {
        /// Number of states.
        states: usize,
        /// Number of actions.
        actions: usize,
        /// Number of observations.
        observations: usize,
    },
    /// More than the sparse index range (`u32`) can hold.
    #[error("{what}: {size} exceeds the supported {limit}")]
    TooLarge {
        /// What was counted.
        what: &'static str,
        /// The count (saturated at `usize::MAX` where a product overflows).
        size: usize,
        /// The largest supported count.
        limit: usize,
    },
    /// A model with several observations but no observation model for an action.
    #[error("no observation model given for action {action}")]
    MissingObservations {
        /// The action (index and name).
        action: String,
    },
    /// A sparse matrix whose internal arrays are inconsistent (a damaged saved model).
    #[error("{what}: {reason}")]
    Structure {
        /// Which matrix.
        what: String,
        /// What is inconsistent.
        reason: String,
    },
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
    /// The initial belief does not sum to one. (An initial belief of the
    /// wrong length is [`ModelError::SizeMismatch`], a negative or
    /// non-finite entry [`ModelError::InvalidValue`].)
    #[error("initial belief: sums to {sum} (expected 1 within {tolerance})")]
    InitialBeliefSum {
        /// The sum found.
        sum: f64,
        /// The tolerance used.
        tolerance: f64,
    },
    /// The discount is outside [0, 1].
    #[error("discount {0} is outside [0, 1]")]
    Discount(f64),
    /// A `.pomdp` file that does not follow the grammar.
    ///
    /// The place is typed (file, line, column); what is wrong there is
    /// prose on purpose: the parser has dozens of distinct complaints (a
    /// token where another was expected, a name not declared, a count that
    /// disagrees, a statement the grammar lacks), each worded for the person
    /// editing the file, and a program can do nothing with them but show
    /// them and refuse the file, which the variant alone tells it to do.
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
    ///
    /// The message is prose on purpose: the causes (no header, a short
    /// header, another format version, a declared length that disagrees,
    /// corrupt bincode, trailing bytes) are all answered the same way, by
    /// refusing the file, and each message says for a person what the bytes
    /// showed; a size that needs more memory than allowed has its own
    /// variant, [`ModelError::ExceedsReadLimits`].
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
    ExceedsReadLimits {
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
    /// A name the `.pomdp` grammar cannot express, so the model cannot be
    /// written in that format.
    #[error(
        "cannot write the model: the {space} name '{name}' cannot be written in the .pomdp format: names start with a letter, contain only letters, digits, '-' and '_', and are not reserved words"
    )]
    UnwritableName {
        /// Which space the name belongs to: `"state"`, `"action"` or `"observation"`.
        space: &'static str,
        /// The name.
        name: String,
    },
    /// A name given twice in one space, so a `.pomdp` file would be ambiguous.
    #[error(
        "cannot write the model: the {space} name '{name}' appears twice, so the .pomdp file would be ambiguous"
    )]
    DuplicateName {
        /// Which space the name belongs to: `"state"`, `"action"` or `"observation"`.
        space: &'static str,
        /// The name.
        name: String,
    },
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

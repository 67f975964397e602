//! The error type of this crate.

/// Everything that can go wrong building an averager, building the tabular
/// MDP, solving it or acting on it.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum FviError {
    /// An averager was given no support points.
    #[error("the point set is empty: an averager needs at least one support point")]
    EmptyPointSet,
    /// Points of zero coordinates.
    #[error("points have zero coordinates: give at least one coordinate per point")]
    ZeroDimension,
    /// A point whose length differs from the others (or from what was declared).
    #[error("{what} has {found} coordinates, expected {expected}")]
    DimensionMismatch {
        /// What was measured, in words (e.g. "support point 3", "the query point").
        what: String,
        /// The expected number of coordinates.
        expected: usize,
        /// The number found.
        found: usize,
    },
    /// A NaN or infinite coordinate.
    #[error("{what} has a non-finite coordinate {value} at position {coordinate}")]
    NonFiniteCoordinate {
        /// What was checked, in words.
        what: String,
        /// The coordinate's position.
        coordinate: usize,
        /// The offending value.
        value: f64,
    },
    /// k-nearest-neighbour with k = 0.
    #[error("k = 0 neighbours: k-nearest-neighbour needs k >= 1")]
    ZeroNeighbours,
    /// More neighbours asked for than there are support points.
    #[error("k = {k} neighbours exceeds the {n_points} support points: choose k <= {n_points}")]
    TooManyNeighbours {
        /// The requested k.
        k: usize,
        /// The number of support points.
        n_points: usize,
    },
    /// A regular grid whose bounds or counts are unusable.
    #[error("grid dimension {dimension}: {reason}")]
    InvalidGrid {
        /// The offending dimension (0-based).
        dimension: usize,
        /// What is wrong and what to do.
        reason: String,
    },
    /// More support points than this crate can index (or the grid's size overflows).
    #[error("{what}: more than {limit} support points; use fewer points")]
    TooManyPoints {
        /// What was being sized, in words.
        what: String,
        /// The largest number of support points accepted.
        limit: usize,
    },
    /// The MDP and the averager disagree on the number of coordinates.
    #[error(
        "the MDP has points of {mdp} coordinates but the averager's support points have {averager}"
    )]
    MdpDimension {
        /// `ContinuousMdp::dim()`.
        mdp: usize,
        /// `Averager::dim()`.
        averager: usize,
    },
    /// An MDP with no actions.
    #[error("the MDP has no actions: at least one action is needed")]
    NoActions,
    /// The continuous MDP returned an error for support point `point` and `action`.
    #[error("model evaluation failed at support point {point}, action {action}: {source}")]
    Model {
        /// The support point's index.
        point: usize,
        /// The action's index.
        action: usize,
        /// The model's own error.
        source: Box<dyn std::error::Error + Send + Sync>,
    },
    /// The continuous MDP returned an error during a lookahead from a query point.
    #[error("model evaluation failed during lookahead, action {action}: {source}")]
    LookaheadModel {
        /// The action's index.
        action: usize,
        /// The model's own error.
        source: Box<dyn std::error::Error + Send + Sync>,
    },
    /// An `ActionModel` or a tabular row that is not a valid reward plus distribution.
    #[error("{location}: {reason}")]
    InvalidTransition {
        /// Where, in words (support point or state, and action).
        location: String,
        /// What is wrong.
        reason: String,
    },
    /// Sizes of a tabular MDP or of a value vector that disagree.
    #[error("size mismatch: {what}: expected {expected}, found {found}")]
    SizeMismatch {
        /// What was measured against what.
        what: &'static str,
        /// The size the MDP or averager dictates.
        expected: usize,
        /// The size found.
        found: usize,
    },
    /// A value (one per support point or state) that is NaN or infinite.
    #[error("value {index} is {value}, not a finite number")]
    NonFiniteValue {
        /// The state's index.
        index: usize,
        /// The offending value.
        value: f64,
    },
    /// A saved tabular MDP whose arrays do not fit together.
    #[error("saved tabular MDP: array sizes disagree (truncated or damaged data)")]
    DamagedTable,
    /// A discount outside [0, 1].
    #[error("discount {0} is outside [0, 1]")]
    Discount(f64),
    /// An unusable solver parameter (found on entry, as in the workspace's
    /// other crates' `InvalidParameter`).
    #[error("invalid parameter {name} = {value}: {reason}")]
    InvalidParameter {
        /// The parameter's name.
        name: &'static str,
        /// Its value, as text.
        value: String,
        /// The rule it breaks.
        reason: &'static str,
    },
}

//! The error type of the map readers.

use std::path::PathBuf;

/// What can be wrong with a map file. Every case found inside a CARMEN file
/// names the byte `offset` where it was found (counted in the decompressed
/// stream when the file is gzip); the text format names the line.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum MapError {
    /// The file could not be read.
    #[error("cannot read {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// The file starts with the gzip magic bytes but does not decompress.
    #[error("corrupt gzip stream after {decompressed} decompressed bytes: {source}")]
    Gzip {
        /// Bytes decompressed before the failure.
        decompressed: u64,
        /// The decoder's reason.
        source: std::io::Error,
    },
    /// The decompressed stream exceeds the reader's cap
    /// ([`MAX_MAP_BYTES`](crate::maps::MAX_MAP_BYTES) unless given to
    /// [`parse_carmen_with`](crate::maps::parse_carmen_with)).
    #[error("the map is larger than {limit} bytes once decompressed")]
    TooLarge {
        /// The limit.
        limit: u64,
    },
    /// The 17-byte label `CARMENMAPFILEv020` is missing after the comment header.
    #[error("byte {offset}: expected the label CARMENMAPFILEv020, found {found:?}")]
    BadLabel {
        /// Where the label should start.
        offset: u64,
        /// What is there instead (lossy UTF-8, at most 17 bytes).
        found: String,
    },
    /// A field or chunk runs past the end of its chunk or of the file.
    #[error("byte {offset}: {what} needs {needed} bytes but only {available} remain")]
    Truncated {
        /// Where the field starts.
        offset: u64,
        /// Which field.
        what: &'static str,
        /// Bytes it needs.
        needed: u64,
        /// Bytes left in its chunk or the file.
        available: u64,
    },
    /// A chunk size that cannot hold its own 10-byte description.
    #[error("byte {offset}: chunk size {size} is negative or smaller than its 10-byte description")]
    BadChunkSize {
        /// Where the size field is.
        offset: u64,
        /// The size read.
        size: i64,
    },
    /// Grid dimensions that are not positive or whose byte count overflows.
    #[error("byte {offset}: grid size {size_x} x {size_y} is not positive or overflows")]
    SizeOverflow {
        /// Where `size_x` is.
        offset: u64,
        /// Cells along x.
        size_x: i64,
        /// Cells along y.
        size_y: i64,
    },
    /// A GRIDMAP chunk whose data length disagrees with `size_x * size_y`.
    #[error(
        "byte {offset}: a {size_x} x {size_y} grid needs {expected} data bytes but the chunk holds {actual}"
    )]
    GridSizeMismatch {
        /// Where the grid's data starts.
        offset: u64,
        /// Cells along x.
        size_x: usize,
        /// Cells along y.
        size_y: usize,
        /// 12 + 4 · size_x · size_y.
        expected: u64,
        /// The chunk's data length.
        actual: u64,
    },
    /// A non-finite number (NaN or ±∞) where a cell value, resolution or place coordinate belongs.
    #[error("byte {offset}: {what} is {value}, not a finite number")]
    NotFinite {
        /// Where the value is.
        offset: u64,
        /// Which value.
        what: &'static str,
        /// The value read.
        value: f32,
    },
    /// A resolution that is not positive.
    #[error("byte {offset}: resolution {value} m must be positive")]
    BadResolution {
        /// Where the value is.
        offset: u64,
        /// The value read.
        value: f32,
    },
    /// A PLACES entry of unknown type, or a negative place count.
    #[error("byte {offset}: {what}")]
    BadPlace {
        /// Where the entry is.
        offset: u64,
        /// What is wrong.
        what: String,
    },
    /// A second GRIDMAP chunk.
    #[error("byte {offset}: a second GRIDMAP chunk (a map holds one)")]
    DuplicateGrid {
        /// Where the second chunk starts.
        offset: u64,
    },
    /// The file ended without a GRIDMAP chunk.
    #[error("the file has no GRIDMAP chunk")]
    MissingGrid,
    /// A malformed line of the project's text map format.
    #[error("line {line}: {what}")]
    Text {
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        what: String,
    },
    /// A parameter outside its valid range.
    #[error("invalid parameter {name}: {reason}")]
    InvalidParameter {
        /// The parameter's name.
        name: &'static str,
        /// Why it is invalid.
        reason: String,
    },
    /// Arguments that cannot describe a map (zero size, bad resolution, wrong cell count).
    #[error("invalid map: {0}")]
    Invalid(String),
}

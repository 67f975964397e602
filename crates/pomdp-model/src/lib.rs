#![doc = include_str!("../README.md")]
//!
//! ## In this crate
//!
//! A tabular POMDP whose size is limited by its non-zeros, not by |S|².
//!
//! Transitions T(s'|s,a) and observation likelihoods O(z|s',a) are stored per
//! action as compressed sparse rows; rewards R(s,a) are dense |S| × |A|. A
//! [`Pomdp`] can only be obtained through validation (every row a
//! distribution), from a [`PomdpBuilder`], from Cassandra's `.pomdp` text
//! format ([`format`](mod@format)), or from a saved model ([`saved`]); [`load`] reads any
//! of them. The crate README has an example and the measured parse speed.
// `# Errors` and `# Panics` sections on every public function that needs
// one (CI's clippy runs with `-D warnings`).
#![warn(clippy::missing_errors_doc, clippy::missing_panics_doc)]

mod error;
pub mod format;
mod io;
mod limits;
mod model;
pub mod saved;
mod sparse;

pub use error::ModelError;
pub use limits::{
    DEFAULT_MAX_BYTES, DEFAULT_MAX_REWARD_TERMS, NONZERO_BYTES, OBSERVATION_NONZERO_BYTES,
    ReadLimits, declared_bytes,
};
pub use model::{DEFAULT_TOLERANCE, Pomdp, PomdpBuilder, Space, Step};
pub use sparse::CsrMatrix;

use std::io::Read;
use std::path::Path;

/// Loads a model from a `.pomdp` file, a `.pomdp.gz` file or a saved model,
/// recognised by their first bytes (the saved-model header, the gzip magic,
/// or else text), within the default [`ReadLimits`].
///
/// # Errors
/// As [`format::read_pomdp_file`] or [`saved::load`], whichever the file's first bytes select.
pub fn load(path: impl AsRef<Path>) -> Result<Pomdp, ModelError> {
    load_with(path, &ReadLimits::default())
}

/// [`load`] with the caller's memory cap: a file whose model would need more
/// is refused before the memory is allocated.
///
/// # Errors
/// As [`load`], and a model larger than `limits` allow.
pub fn load_with(path: impl AsRef<Path>, limits: &ReadLimits) -> Result<Pomdp, ModelError> {
    let path = path.as_ref();
    let mut head = [0u8; saved::MAGIC.len()];
    let mut file = io::open(path)?;
    let n = read_prefix(&mut file, &mut head).map_err(|e| io::io_error(path, e))?;
    if saved::is_saved_model(&head[..n]) {
        saved::load_with(path, limits)
    } else {
        format::read_pomdp_file_with(path, limits)
    }
}

/// Reads up to `buf.len()` bytes, fewer only at the end of the input.
fn read_prefix(r: &mut impl Read, buf: &mut [u8]) -> std::io::Result<usize> {
    let mut n = 0;
    while n < buf.len() {
        match r.read(&mut buf[n..]) {
            Ok(0) => break,
            Ok(k) => n += k,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(e) => return Err(e),
        }
    }
    Ok(n)
}

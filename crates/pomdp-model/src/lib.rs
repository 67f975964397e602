//! A tabular POMDP whose size is limited by its non-zeros, not by |S|².
//!
//! Transitions T(s'|s,a) and observation likelihoods O(z|s',a) are stored per
//! action as compressed sparse rows; rewards R(s,a) are dense |S| × |A|. A
//! [`Pomdp`] can only be obtained through validation (every row a
//! distribution), from a [`PomdpBuilder`], from Cassandra's `.pomdp` text
//! format, or from a saved model.

mod error;
mod model;
mod sparse;

pub use error::ModelError;
pub use model::{DEFAULT_TOLERANCE, Pomdp, PomdpBuilder, Space, Step};
pub use sparse::CsrMatrix;

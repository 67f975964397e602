//! The error type of this crate.

/// What can go wrong fitting, projecting, reconstructing or loading a model.
#[derive(Debug, thiserror::Error)]
pub enum EpcaError {
    /// A vector or matrix of the wrong size.
    #[error("size mismatch: {0}")]
    Size(String),
}

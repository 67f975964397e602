//! The one trait the rest of the workspace sees: compress a distribution to
//! a few coordinates and reconstruct a distribution from them.

use crate::EpcaError;

/// A fitted low-dimensional model of distributions over `dim()` outcomes.
///
/// PCA and both E-PCA links implement it; the belief-MDP builder works only
/// through it.
pub trait Compressor: Send + Sync {
    /// Number of bases l (the length of a coordinate vector).
    fn n_bases(&self) -> usize;

    /// Length of the distributions (|S|).
    fn dim(&self) -> usize;

    /// Coordinates b̃ of one distribution (for E-PCA: iterate eq. 26 with U
    /// fixed), optionally warm-started from earlier coordinates.
    fn project(
        &self,
        distribution: &[f64],
        warm_start: Option<&[f64]>,
    ) -> Result<Vec<f64>, EpcaError>;

    /// The distribution that coordinates stand for (eq. 28 for E-PCA),
    /// non-negative and summing to one.
    fn reconstruct(&self, coordinates: &[f64]) -> Result<Vec<f64>, EpcaError>;
}

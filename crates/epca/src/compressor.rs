//! The one trait the rest of the workspace sees: compress a distribution to
//! a few coordinates and reconstruct a distribution from them.

/// A fitted low-dimensional model of distributions over `dim()` outcomes.
///
/// PCA and both E-PCA links implement it (with [`crate::EpcaError`]); the
/// belief-MDP builder works only through it, so any other compressor (the
/// identity of `belief-mdp`, say) implements it with its own error type.
pub trait Compressor: Send + Sync {
    /// What [`Compressor::project`] and [`Compressor::reconstruct`] fail with.
    type Error: std::error::Error + Send + Sync + 'static;

    /// Number of bases l (the length of a coordinate vector).
    fn n_bases(&self) -> usize;

    /// Length of the distributions (|S|).
    fn dim(&self) -> usize;

    /// Coordinates b̃ of one distribution (for E-PCA: iterate eq. 26 with U
    /// fixed), optionally warm-started from earlier coordinates.
    ///
    /// # Errors
    /// A distribution of the wrong length or with negative or non-finite
    /// entries, or a warm start of the wrong length.
    fn project(
        &self,
        distribution: &[f64],
        warm_start: Option<&[f64]>,
    ) -> Result<Vec<f64>, Self::Error>;

    /// The distribution that coordinates stand for (eq. 28 for E-PCA),
    /// non-negative and summing to one.
    ///
    /// # Errors
    /// Coordinates of the wrong length or not finite.
    fn reconstruct(&self, coordinates: &[f64]) -> Result<Vec<f64>, Self::Error>;
}

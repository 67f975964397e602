//! What the model-selection helper needs beyond [`Compressor`].

use crate::{Compressor, EpcaError};

/// A model fitted to training data: its training coordinates, and its
/// reconstruction in log space (so KL(b ‖ r) never sees an underflowed 0).
pub trait FittedModel: Compressor<Error = EpcaError> {
    /// ln x for the model's *unnormalised* reconstruction x of coordinates
    /// b̃ for a distribution of total mass `mass`: for the exponential link
    /// x = e^{U b̃} (eq. 28); for the normalised link x = mass · e^{U b̃}/Σ e^{U b̃};
    /// for PCA and the Gaussian family the footnote-4 shift (not rescaled)
    /// floored at [`crate::RECONSTRUCTION_FLOOR`]. Subtracting the log-sum-exp
    /// gives the log of [`Compressor::reconstruct`].
    ///
    /// # Errors
    /// Coordinates of the wrong length or not finite ([`EpcaError::SizeMismatch`],
    /// [`EpcaError::NonFiniteCoordinate`]).
    fn log_reconstruction(&self, coordinates: &[f64], mass: f64) -> Result<Vec<f64>, EpcaError>;

    /// The fitted coordinates of the training data, l × n, column-major.
    fn training_coordinates(&self) -> &[f64];

    /// The linear reconstruction a least-squares model minimises its squared
    /// L2 error on (for PCA μ + U b̃, possibly negative, before footnote 4),
    /// or `None` for a model whose reconstruction is not linear (E-PCA's
    /// eq. 28). [`crate::reconstruction_errors`] measures the squared L2
    /// error on this when it is given, and on [`Compressor::reconstruct`]
    /// otherwise.
    ///
    /// # Errors
    /// As [`FittedModel::log_reconstruction`].
    fn linear_reconstruction(&self, coordinates: &[f64]) -> Result<Option<Vec<f64>>, EpcaError> {
        let _ = coordinates;
        Ok(None)
    }
}

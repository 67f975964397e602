//! The "no compression" compressor (`--compressor none`): a belief's own
//! coordinates.

use epca::Compressor;

use crate::BeliefMdpError;

/// What the [`IdentityCompressor`] refuses.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum IdentityError {
    /// A distribution or coordinate vector of the wrong length.
    #[error("{what} of {found} entries given to an identity compressor that expects {expected}")]
    Length {
        /// `"a distribution"` or `"coordinates"`.
        what: &'static str,
        /// The length expected (|S| for a distribution, |S| − 1 for coordinates).
        expected: usize,
        /// The length given.
        found: usize,
    },
    /// A coordinate that is NaN or infinite.
    #[error("coordinate {index} is {value}, not a finite number")]
    NonFinite {
        /// Its position.
        index: usize,
        /// Its value.
        value: f64,
    },
}

/// Plans on the belief itself: the coordinates of a belief over |S| states
/// are its first |S| − 1 entries (the last one is implied by Σ b = 1).
///
/// Reconstruction appends `1 − Σ b̃`, clips negative entries to zero and
/// renormalises, so any coordinate vector (a grid point outside the simplex,
/// say) maps to the nearest-looking distribution and nothing is ever NaN.
/// Only sensible where |S| is tiny: the planning space has |S| − 1 dimensions.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct IdentityCompressor {
    n_states: usize,
}

impl IdentityCompressor {
    /// The identity compressor for beliefs over `n_states` states.
    ///
    /// # Errors
    /// [`BeliefMdpError::InvalidParameter`] for `n_states = 0`.
    pub fn new(n_states: usize) -> Result<Self, BeliefMdpError> {
        if n_states == 0 {
            return Err(BeliefMdpError::InvalidParameter {
                name: "n_states",
                reason: "the identity compressor needs at least one state".into(),
            });
        }
        Ok(Self { n_states })
    }
}

impl Compressor for IdentityCompressor {
    type Error = IdentityError;

    fn n_bases(&self) -> usize {
        self.n_states - 1
    }

    fn dim(&self) -> usize {
        self.n_states
    }

    fn project(
        &self,
        distribution: &[f64],
        _warm_start: Option<&[f64]>,
    ) -> Result<Vec<f64>, IdentityError> {
        if distribution.len() != self.n_states {
            return Err(IdentityError::Length {
                what: "a distribution",
                expected: self.n_states,
                found: distribution.len(),
            });
        }
        Ok(distribution[..self.n_states - 1].to_vec())
    }

    fn reconstruct(&self, coordinates: &[f64]) -> Result<Vec<f64>, IdentityError> {
        if coordinates.len() != self.n_states - 1 {
            return Err(IdentityError::Length {
                what: "coordinates",
                expected: self.n_states - 1,
                found: coordinates.len(),
            });
        }
        if let Some((index, &value)) = coordinates.iter().enumerate().find(|(_, x)| !x.is_finite())
        {
            return Err(IdentityError::NonFinite { index, value });
        }
        let last = 1.0 - coordinates.iter().sum::<f64>();
        let mut b: Vec<f64> = coordinates
            .iter()
            .copied()
            .chain(std::iter::once(last))
            .map(|p| p.max(0.0))
            .collect();
        // Positive: if every coordinate is ≤ 0 then `last` ≥ 1.
        let total: f64 = b.iter().sum();
        b.iter_mut().for_each(|p| *p /= total);
        Ok(b)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn round_trip_on_the_simplex() {
        let c = IdentityCompressor::new(3).unwrap();
        let b = [0.2, 0.3, 0.5];
        let x = c.project(&b, None).unwrap();
        assert_eq!(x, vec![0.2, 0.3]);
        let r = c.reconstruct(&x).unwrap();
        for (p, q) in r.iter().zip(b) {
            assert!((p - q).abs() < 1e-15);
        }
    }

    #[test]
    fn wrong_sizes_and_non_finite_are_errors() {
        let c = IdentityCompressor::new(2).unwrap();
        assert_eq!(
            c.project(&[1.0], None),
            Err(IdentityError::Length {
                what: "a distribution",
                expected: 2,
                found: 1
            })
        );
        assert!(matches!(
            c.reconstruct(&[0.1, 0.2]),
            Err(IdentityError::Length {
                expected: 1,
                found: 2,
                ..
            })
        ));
        assert!(matches!(
            c.reconstruct(&[f64::NAN]),
            Err(IdentityError::NonFinite { index: 0, .. })
        ));
        assert!(matches!(
            IdentityCompressor::new(0),
            Err(BeliefMdpError::InvalidParameter {
                name: "n_states",
                ..
            })
        ));
    }

    #[test]
    fn a_single_state_has_no_coordinates() {
        let c = IdentityCompressor::new(1).unwrap();
        assert!(c.project(&[1.0], None).unwrap().is_empty());
        assert_eq!(c.reconstruct(&[]).unwrap(), vec![1.0]);
    }

    proptest! {
        #[test]
        fn reconstruction_is_a_distribution(x in proptest::collection::vec(-2.0f64..2.0, 4)) {
            let c = IdentityCompressor::new(5).unwrap();
            let b = c.reconstruct(&x).unwrap();
            prop_assert!(b.iter().all(|&p| p >= 0.0));
            prop_assert!((b.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        }
    }
}

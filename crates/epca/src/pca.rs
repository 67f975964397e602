//! Principal components analysis by thin SVD (section 3, eq. 1-2), with and
//! without mean-centring.
//!
//! The paper's eq. 1 factors B = U B̃ᵀ with no mean term, so its PCA
//! figures (9, 10) are uncentred; that is the default here. Reconstructions
//! compared with beliefs follow footnote 4: shift to non-negative, floor at
//! [`crate::RECONSTRUCTION_FLOOR`] (so KL stays finite), renormalise.

use std::io::{Read, Write};
use std::path::Path;

use faer::diag::Diag;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::svd::{self, ComputeSvdVectors};
use faer::{Mat, MatRef, Par};
use serde::{Deserialize, Serialize};

use crate::data::{validate_coordinates, validate_distribution};
use crate::fitted::FittedModel;
use crate::{Compressor, Distributions, EpcaError, io, recon};

/// PCA parameters: `Pca::params(l).centered(false).fit(data)`.
#[derive(Debug, Clone, Copy)]
pub struct Pca {
    n_bases: usize,
    centered: bool,
}

impl Pca {
    /// PCA with `n_bases` components, uncentred (as eq. 1).
    pub fn params(n_bases: usize) -> Self {
        Self {
            n_bases,
            centered: false,
        }
    }

    /// Subtract the mean distribution before the SVD (default false).
    pub fn centered(mut self, yes: bool) -> Self {
        self.centered = yes;
        self
    }

    /// Thin SVD of B (or of B − μ1ᵀ): U = the first l left singular vectors,
    /// B̃ = Uᵀ(B − μ1ᵀ) = Σ_l V_lᵀ.
    ///
    /// # Errors
    /// [`EpcaError::TooManyBases`] when l exceeds min(|S|, n); [`EpcaError::Decomposition`] if
    /// the SVD fails.
    pub fn fit(&self, data: Distributions<'_>) -> Result<PcaModel, EpcaError> {
        let (d, n, l) = (data.n_rows(), data.n_cols(), self.n_bases);
        if l == 0 {
            return Err(EpcaError::InvalidParameter {
                name: "n_bases",
                reason: "at least one basis is needed".into(),
            });
        }
        if l > d.min(n) {
            return Err(EpcaError::TooManyBases {
                requested: l,
                max: d.min(n),
                why: "PCA has at most min(|S|, n) components",
            });
        }
        let mean = if self.centered {
            let mut m = vec![0.0; d];
            for j in 0..n {
                for (mi, v) in m.iter_mut().zip(data.column(j)) {
                    *mi += v / n as f64;
                }
            }
            m
        } else {
            vec![0.0; d]
        };
        let centred: Vec<f64> = data
            .values()
            .chunks_exact(d)
            .flat_map(|c| c.iter().zip(&mean).map(|(v, m)| v - m))
            .collect();
        let b = MatRef::from_column_major_slice(&centred, d, n);
        let ThinSvd(u, s, v) = thin_svd_sequential(b)?;
        let mut basis = vec![0.0; d * l];
        let mut coordinates = vec![0.0; l * n];
        for a in 0..l {
            for i in 0..d {
                basis[a * d + i] = u[(i, a)];
            }
            for j in 0..n {
                coordinates[j * l + a] = s[a] * v[(j, a)];
            }
        }
        let singular_values = (0..l).map(|a| s[a]).collect();
        Ok(PcaModel {
            dim: d,
            n_bases: l,
            centered: self.centered,
            mean,
            basis,
            coordinates,
            singular_values,
        })
    }
}

/// Thin SVD `B = U S Vᵀ`, computed on one thread.
///
/// faer's parallel SVD splits its work by the current rayon pool, and the
/// rounding (and so the signs and digits of the singular vectors) then
/// depends on the thread count; one thread keeps a fit bit-for-bit
/// reproducible. The SVD is a small part of any pipeline here.
fn thin_svd_sequential(b: MatRef<'_, f64>) -> Result<ThinSvd, EpcaError> {
    let (m, n) = b.shape();
    let k = m.min(n);
    let (mut u, mut v, mut s) = (Mat::zeros(m, k), Mat::zeros(n, k), Diag::zeros(k));
    let thin = ComputeSvdVectors::Thin;
    let scratch = svd::svd_scratch::<f64>(m, n, thin, thin, Par::Seq, Default::default());
    svd::svd(
        b,
        s.as_mut(),
        Some(u.as_mut()),
        Some(v.as_mut()),
        Par::Seq,
        MemStack::new(&mut MemBuffer::new(scratch)),
        Default::default(),
    )
    .map_err(|_| EpcaError::Decomposition("singular value decomposition"))?;
    let s = (0..k).map(|i| s[i]).collect();
    Ok(ThinSvd(u, s, v))
}

/// `(U, singular values, V)` of a thin SVD.
struct ThinSvd(Mat<f64>, Vec<f64>, Mat<f64>);

/// A fitted PCA model.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct PcaModel {
    dim: usize,
    n_bases: usize,
    centered: bool,
    mean: Vec<f64>,
    basis: Vec<f64>,
    coordinates: Vec<f64>,
    singular_values: Vec<f64>,
}

impl PcaModel {
    /// Orthonormal bases U, |S| × l, column-major.
    pub fn basis(&self) -> &[f64] {
        &self.basis
    }
    /// Training coordinates B̃, l × n, column-major.
    pub fn coordinates(&self) -> &[f64] {
        &self.coordinates
    }
    /// The first l singular values, decreasing.
    pub fn singular_values(&self) -> &[f64] {
        &self.singular_values
    }
    /// The subtracted mean (zeros when uncentred).
    pub fn mean(&self) -> &[f64] {
        &self.mean
    }
    /// Whether the data was mean-centred.
    pub fn is_centered(&self) -> bool {
        self.centered
    }

    /// μ + U b̃ (the raw PCA reconstruction, possibly negative).
    ///
    /// # Errors
    /// Coordinates of the wrong length or not finite.
    pub fn reconstruct_raw(&self, coordinates: &[f64]) -> Result<Vec<f64>, EpcaError> {
        validate_coordinates(coordinates, self.n_bases)?;
        let d = self.dim;
        let mut x = self.mean.clone();
        for (a, &c) in coordinates.iter().enumerate() {
            for (xi, &u) in x.iter_mut().zip(&self.basis[a * d..(a + 1) * d]) {
                *xi += u * c;
            }
        }
        Ok(x)
    }

    /// Writes the model (magic header, format version, kind, bincode body).
    ///
    /// # Errors
    /// [`EpcaError::Io`] from the writer, [`EpcaError::Format`] if encoding fails.
    pub fn save(&self, writer: impl Write) -> Result<(), EpcaError> {
        io::write_model(writer, "pca", self)
    }

    /// Reads a model written by [`PcaModel::save`].
    ///
    /// # Errors
    /// [`EpcaError::Io`] from the reader; [`EpcaError::Format`] for a truncated or foreign file
    /// or another format version.
    pub fn load(reader: impl Read) -> Result<Self, EpcaError> {
        let m: Self = io::read_model(reader, "pca")?;
        let n = m.coordinates.len() / m.n_bases.max(1);
        let consistent = m.dim > 0
            && m.n_bases > 0
            && m.dim.checked_mul(m.n_bases) == Some(m.basis.len())
            && m.mean.len() == m.dim
            && n.checked_mul(m.n_bases) == Some(m.coordinates.len())
            && m.singular_values.len() == m.n_bases;
        if !consistent {
            return Err(EpcaError::Format(
                "the stored sizes are inconsistent".into(),
            ));
        }
        // A NaN or infinity in a loaded model would spread into every
        // projection (found by the epca_model fuzz target).
        let stored = [&m.basis, &m.mean, &m.coordinates, &m.singular_values];
        if stored.iter().any(|v| v.iter().any(|x| !x.is_finite())) {
            return Err(EpcaError::Format(
                "the model holds a value that is not a finite number".into(),
            ));
        }
        Ok(m)
    }

    /// Saves to a file (see [`PcaModel::save`]).
    ///
    /// # Errors
    /// As [`PcaModel::save`], and creating the file.
    pub fn save_file(&self, path: impl AsRef<Path>) -> Result<(), EpcaError> {
        io::save_file(path.as_ref(), |w| self.save(w))
    }

    /// Loads from a file (see [`PcaModel::load`]).
    ///
    /// # Errors
    /// As [`PcaModel::load`], and opening the file.
    pub fn load_file(path: impl AsRef<Path>) -> Result<Self, EpcaError> {
        Self::load(std::io::BufReader::new(std::fs::File::open(path)?))
    }
}

impl Compressor for PcaModel {
    type Error = EpcaError;

    fn n_bases(&self) -> usize {
        self.n_bases
    }

    fn dim(&self) -> usize {
        self.dim
    }

    /// b̃ = Uᵀ(b − μ): exact, so `warm_start` is not needed (it is ignored).
    fn project(
        &self,
        distribution: &[f64],
        _warm_start: Option<&[f64]>,
    ) -> Result<Vec<f64>, EpcaError> {
        validate_distribution(distribution, self.dim)?;
        let d = self.dim;
        Ok((0..self.n_bases)
            .map(|a| {
                self.basis[a * d..(a + 1) * d]
                    .iter()
                    .zip(distribution.iter().zip(&self.mean))
                    .map(|(u, (b, m))| u * (b - m))
                    .sum()
            })
            .collect())
    }

    /// Footnote 4: μ + U b̃ shifted non-negative, floored, renormalised.
    fn reconstruct(&self, coordinates: &[f64]) -> Result<Vec<f64>, EpcaError> {
        let mut x = self.reconstruct_raw(coordinates)?;
        recon::footnote4_log(&mut x);
        Ok(recon::normalised_from_log(&x))
    }
}

impl FittedModel for PcaModel {
    fn log_reconstruction(&self, coordinates: &[f64], _mass: f64) -> Result<Vec<f64>, EpcaError> {
        let mut x = self.reconstruct_raw(coordinates)?;
        recon::footnote4_log(&mut x);
        Ok(x)
    }

    /// μ + U b̃: PCA's own reconstruction, on which its squared L2 error is
    /// measured (footnote 4 is for the KL only).
    fn linear_reconstruction(&self, coordinates: &[f64]) -> Result<Option<Vec<f64>>, EpcaError> {
        self.reconstruct_raw(coordinates).map(Some)
    }

    fn training_coordinates(&self) -> &[f64] {
        &self.coordinates
    }
}

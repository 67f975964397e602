//! A fitted E-PCA model: bases U, training coordinates B̃, projection of new
//! distributions (eq. 26 with U fixed) and reconstruction (eq. 28).

use std::io::{Read, Write};
use std::marker::PhantomData;
use std::path::Path;

use faer::{MatRef, Side};
use serde::{Deserialize, Serialize};

use crate::data::{validate_coordinates, validate_distribution};
use crate::family::{Family, Kernels};
use crate::fitted::FittedModel;
use crate::linalg::{
    newton_direction, packed_kron_columns, packed_len, transpose_times, unpack_into,
};
use crate::params::FitInfo;
use crate::problem::{backtrack, dot, half_ridge};
use crate::vexp::Affine;
use crate::{Compressor, EpcaError, io, recon};

/// Newton iterations allowed when projecting one distribution.
const PROJECT_MAX_ITERATIONS: usize = 100;
/// Entries below this fraction of max b get this weight in the cold start.
const START_WEIGHT_FLOOR: f64 = 1e-3;
/// Entries below this fraction of max b are aimed at this value in the cold start.
const START_TARGET_FLOOR: f64 = 1e-9;
/// Largest increase of any natural parameter tried first by the
/// projection's line search.
const MAX_THETA_STEP: f64 = 4.0;

/// The part of a model that is saved.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub(crate) struct EpcaData {
    pub(crate) dim: usize,
    pub(crate) n_bases: usize,
    pub(crate) normalized: bool,
    pub(crate) ridge: f64,
    pub(crate) basis: Vec<f64>,
    pub(crate) coordinates: Vec<f64>,
    pub(crate) offsets: Vec<f64>,
    pub(crate) mean_coordinates: Vec<f64>,
    pub(crate) info: FitInfo,
}

/// A fitted E-PCA model of family `F`: b ≈ f(U b̃) (eq. 4), or its
/// normalised form e^{U b̃}/Σ e^{U b̃} (footnote 5).
#[derive(Debug, Clone)]
pub struct EpcaModel<F: Family> {
    data: EpcaData,
    /// [kron(U) | U | 1], |S| × (l(l+1)/2 + l + 1), for projection.
    kmat: Vec<f64>,
    family: PhantomData<F>,
}

impl<F: Family> EpcaModel<F> {
    /// A model from a fit's results; `data.mean_coordinates` is computed
    /// here from `data.coordinates`.
    pub(crate) fn from_fit(mut data: EpcaData) -> Self {
        data.mean_coordinates = column_mean(&data.coordinates, data.n_bases);
        Self::from_data(data)
    }

    fn from_data(data: EpcaData) -> Self {
        let (d, l) = (data.dim, data.n_bases);
        let ps = packed_len(l);
        let mut kmat = vec![0.0; d * (ps + l + 1)];
        packed_kron_columns(&data.basis, d, l, &mut kmat[..d * ps]);
        kmat[d * ps..d * (ps + l)].copy_from_slice(&data.basis);
        kmat[d * (ps + l)..].fill(1.0);
        Self {
            data,
            kmat,
            family: PhantomData,
        }
    }

    /// The bases U, |S| × l, column-major (basis a is `basis()[a*|S|..(a+1)*|S|]`).
    pub fn basis(&self) -> &[f64] {
        &self.data.basis
    }

    /// The fitted coordinates B̃ of the training data, l × n, column-major.
    pub fn coordinates(&self) -> &[f64] {
        &self.data.coordinates
    }

    /// Per-column offsets c_j of the normalised link (zeros otherwise):
    /// the fit's natural parameters are U b̃_j + c_j.
    pub fn offsets(&self) -> &[f64] {
        &self.data.offsets
    }

    /// Number of training distributions n.
    pub fn n_train(&self) -> usize {
        self.data.offsets.len()
    }

    /// Whether this is the normalised link of footnote 5.
    pub fn is_normalized(&self) -> bool {
        self.data.normalized
    }

    /// The ridge λ used by the fit and by [`Compressor::project`].
    pub fn ridge(&self) -> f64 {
        self.data.ridge
    }

    /// What the fit did (iterations, objective history, stop reason).
    pub fn info(&self) -> &FitInfo {
        &self.data.info
    }

    /// The natural parameters U b̃ for coordinates b̃.
    fn natural(&self, coordinates: &[f64]) -> Vec<f64> {
        let d = self.data.dim;
        let mut theta = vec![0.0; d];
        for (a, &x) in coordinates.iter().enumerate() {
            for (t, &u) in theta.iter_mut().zip(&self.data.basis[a * d..(a + 1) * d]) {
                *t += u * x;
            }
        }
        theta
    }

    /// θ = U x[..l] + x[l] into `means`, then f(θ); returns Σ F(θ).
    fn means_at(&self, x: &[f64], means: &mut [f64]) -> f64 {
        let theta = Affine::new(&self.data.basis, self.data.dim, &x[..=self.data.n_bases]);
        F::affine_means(theta, means, None)
    }

    /// A starting point for projecting `b` without a warm start: the
    /// weighted least-squares fit of U x (+ c) to f⁻¹(b) with weights f'(θ)
    /// at θ = f⁻¹(b) — one IRLS step (eq. 25) taken from the data itself —
    /// with small entries weighted as 1e-3 · max b and aimed at 1e-9 · max b
    /// (so the many empty cells neither dominate nor carry much mass). Falls
    /// back to the mean training coordinates.
    fn cold_start(&self, b: &[f64]) -> Vec<f64> {
        let (d, l) = (self.data.dim, self.data.n_bases);
        let normalized = self.data.normalized;
        let k = l + usize::from(normalized);
        let ps = packed_len(l);
        let q = ps + l + 1;
        let max = b.iter().copied().fold(0.0, f64::max);
        let (weight_floor, target_floor) = (START_WEIGHT_FLOOR * max, START_TARGET_FLOOR * max);
        let mut w = vec![0.0; d];
        let mut wt = vec![0.0; d];
        for ((wi, wti), &bi) in w.iter_mut().zip(wt.iter_mut()).zip(b) {
            *wi = F::variance(bi.max(weight_floor));
            *wti = *wi * F::natural_of_mean(bi.max(target_floor));
        }
        let kref = MatRef::from_column_major_slice(&self.kmat, d, q);
        let mut g = vec![0.0; q];
        transpose_times(kref, &w, &mut g);
        let mut rhs = vec![0.0; l + 1];
        transpose_times(kref.subcols(ps, l + 1), &wt, &mut rhs);
        let mut h = vec![0.0; k * k];
        unpack_into(&g[..ps], l, &mut h, k);
        for a in 0..l {
            h[a * k + a] += self.data.ridge;
        }
        if normalized {
            for a in 0..l {
                h[a * k + l] = g[ps + a];
                h[l * k + a] = g[ps + a];
            }
            h[l * k + l] = g[ps + l];
        }
        let neg: Vec<f64> = rhs[..k].iter().map(|v| -v).collect();
        match newton_direction(&h, k, &neg) {
            Some(mut x) => {
                x.resize(l + 1, 0.0);
                x
            }
            None => {
                let mut x = self.data.mean_coordinates.clone();
                x.push(0.0);
                x
            }
        }
    }

    /// The section-4 orthonormalisation: a model with orthonormal bases
    /// U' = Q P and coordinates B̃' = Pᵀ R B̃, where U = Q R (thin QR) and P
    /// holds the eigenvectors of (R B̃)(R B̃)ᵀ by decreasing eigenvalue, so
    /// U' B̃' = U B̃ (the fit is unchanged) and the rows of B̃' are uncorrelated.
    /// The ridge penalty of the new factors differs, so later projections
    /// find the ridge optimum for U', which is close to but not exactly B̃'.
    ///
    /// The decompositions run on one thread (faer splits work by the current
    /// rayon pool, and its rounding would then depend on the thread count),
    /// so the result is the same bits whatever the caller's pool.
    ///
    /// # Errors
    /// [`EpcaError::Decomposition`] if the QR or eigendecomposition fails (or the one-thread
    /// pool cannot be started).
    pub fn orthonormalized(&self) -> Result<Self, EpcaError> {
        single_thread_pool()
            .ok_or(EpcaError::Decomposition(
                "a one-thread pool for orthonormalisation",
            ))?
            .install(|| self.orthonormalized_here())
    }

    /// [`Self::orthonormalized`] in the current rayon pool.
    fn orthonormalized_here(&self) -> Result<Self, EpcaError> {
        let (d, l, n) = (self.data.dim, self.data.n_bases, self.n_train());
        let u = MatRef::from_column_major_slice(&self.data.basis, d, l);
        let qr = u.qr();
        let q = qr.compute_thin_Q();
        let r = qr.thin_R();
        let bt = MatRef::from_column_major_slice(&self.data.coordinates, l, n);
        let w = r * bt;
        let gram = &w * w.transpose();
        let eig = gram.self_adjoint_eigen(Side::Lower).map_err(|_| {
            EpcaError::Decomposition("eigendecomposition of the coordinates' Gram matrix")
        })?;
        // Eigenvalues ascend; reverse to put the largest first.
        let p = eig.U().reverse_cols().to_owned();
        let u_new = &q * &p;
        let bt_new = p.transpose() * &w;
        let mut basis = vec![0.0; d * l];
        for a in 0..l {
            for i in 0..d {
                basis[a * d + i] = u_new[(i, a)];
            }
        }
        let mut coordinates = vec![0.0; l * n];
        for j in 0..n {
            for a in 0..l {
                coordinates[j * l + a] = bt_new[(a, j)];
            }
        }
        if basis.iter().chain(&coordinates).any(|v| !v.is_finite()) {
            return Err(EpcaError::Decomposition("orthonormalisation"));
        }
        let mut data = self.data.clone();
        data.basis = basis;
        data.coordinates = coordinates;
        Ok(Self::from_fit(data))
    }

    /// Writes the model (magic header, format version, family, bincode body).
    ///
    /// # Errors
    /// [`EpcaError::Io`] from the writer, [`EpcaError::Format`] if encoding fails.
    pub fn save(&self, writer: impl Write) -> Result<(), EpcaError> {
        io::write_model(writer, &kind::<F>(), &self.data)
    }

    /// Reads a model written by [`EpcaModel::save`] for the same family.
    ///
    /// # Errors
    /// [`EpcaError::Io`] from the reader; [`EpcaError::Format`] for a truncated or foreign
    /// file, another format version or another model kind.
    pub fn load(reader: impl Read) -> Result<Self, EpcaError> {
        let data: EpcaData = io::read_model(reader, &kind::<F>())?;
        let (d, l) = (data.dim, data.n_bases);
        let n = data.offsets.len();
        // Products checked: the sizes come from the file (a fuzzed file
        // overflowed `d * l`); no more bases than the dimension, as in fitting.
        let consistent = d > 0
            && l > 0
            && l <= d
            && d.checked_mul(l) == Some(data.basis.len())
            && l.checked_mul(n) == Some(data.coordinates.len())
            && data.mean_coordinates.len() == l
            && data.ridge.is_finite()
            && data.ridge > 0.0
            && [
                &data.basis,
                &data.coordinates,
                &data.offsets,
                &data.mean_coordinates,
            ]
            .iter()
            .all(|v| v.iter().all(|x| x.is_finite()));
        if !consistent {
            return Err(EpcaError::Format(
                "the stored sizes or values are inconsistent".into(),
            ));
        }
        // The projection table from_data builds: d x (l(l+1)/2 + l + 1).
        io::check_derived(d, packed_len(l) + l + 1, "its projection table")?;
        Ok(Self::from_data(data))
    }

    /// Saves to a file (see [`EpcaModel::save`]).
    ///
    /// # Errors
    /// As [`EpcaModel::save`], and creating the file.
    pub fn save_file(&self, path: impl AsRef<Path>) -> Result<(), EpcaError> {
        io::save_file(path.as_ref(), |w| self.save(w))
    }

    /// Loads from a file (see [`EpcaModel::load`]).
    ///
    /// # Errors
    /// As [`EpcaModel::load`], and opening the file.
    pub fn load_file(path: impl AsRef<Path>) -> Result<Self, EpcaError> {
        Self::load(std::io::BufReader::new(std::fs::File::open(path)?))
    }
}

/// The one-thread rayon pool the dense decompositions run in, built on
/// first use and kept (`None` if the operating system refused the thread).
fn single_thread_pool() -> Option<&'static rayon::ThreadPool> {
    static POOL: std::sync::OnceLock<Option<rayon::ThreadPool>> = std::sync::OnceLock::new();
    POOL.get_or_init(|| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .thread_name(|_| "epca-decomposition".into())
            .build()
            .ok()
    })
    .as_ref()
}

fn kind<F: Family>() -> String {
    format!("epca-{}", F::NAME)
}

/// Mean of the columns of an l × n column-major matrix.
pub(crate) fn column_mean(values: &[f64], l: usize) -> Vec<f64> {
    let n = values.len() / l.max(1);
    let mut mean = vec![0.0; l];
    for col in values.chunks_exact(l) {
        for (m, v) in mean.iter_mut().zip(col) {
            *m += v;
        }
    }
    for m in &mut mean {
        *m /= n.max(1) as f64;
    }
    mean
}

impl<F: Family> Compressor for EpcaModel<F> {
    type Error = EpcaError;

    fn n_bases(&self) -> usize {
        self.data.n_bases
    }

    fn dim(&self) -> usize {
        self.data.dim
    }

    /// Minimises the penalised loss of this one column over b̃ with U fixed,
    /// by guarded Newton steps (eq. 26; for the normalised link jointly with
    /// the column's offset). Starts from `warm_start`, or else from the mean
    /// training coordinates.
    fn project(
        &self,
        distribution: &[f64],
        warm_start: Option<&[f64]>,
    ) -> Result<Vec<f64>, EpcaError> {
        let (d, l) = (self.data.dim, self.data.n_bases);
        let mass = validate_distribution(distribution, d)?;
        if let Some(w) = warm_start {
            validate_coordinates(w, l)?;
        }
        let ridge = self.data.ridge;
        let normalized = self.data.normalized;
        let k = l + usize::from(normalized);
        let ps = packed_len(l);
        let q = ps + l + 1;
        let mut utb = vec![0.0; l];
        for (i, &b) in distribution.iter().enumerate() {
            if b != 0.0 {
                for (a, t) in utb.iter_mut().enumerate() {
                    *t += b * self.data.basis[a * d + i];
                }
            }
        }
        let objective = |x: &[f64], pot: f64| {
            pot - dot(&utb, &x[..l]) - mass * x[l] + half_ridge(&x[..l], ridge)
        };
        let mut means = vec![0.0; d];
        let mut x = match warm_start {
            Some(w) => {
                let mut x = w.to_vec();
                x.push(0.0);
                x
            }
            None => self.cold_start(distribution),
        };
        let mut pot = self.means_at(&x, &mut means);
        if normalized {
            let shift = F::offset_shift(mass, means.iter().sum(), d);
            if shift.is_finite() {
                x[l] = shift;
                pot = self.means_at(&x, &mut means);
            }
        }
        let mut current = objective(&x, pot);
        let kref = MatRef::from_column_major_slice(&self.kmat, d, q);
        let mut g = vec![0.0; q];
        let mut gm = vec![0.0; l + 1];
        let mut h = vec![0.0; k * k];
        for _ in 0..PROJECT_MAX_ITERATIONS {
            let weights: Vec<f64>;
            let w: &[f64] = if F::VARIANCE_IS_MEAN {
                &means
            } else {
                weights = means.iter().map(|&m| F::variance(m)).collect();
                &weights
            };
            transpose_times(kref, w, &mut g);
            if F::VARIANCE_IS_MEAN {
                gm.copy_from_slice(&g[ps..]);
            } else {
                transpose_times(kref.subcols(ps, l + 1), &means, &mut gm);
            }
            unpack_into(&g[..ps], l, &mut h, k);
            let mut grad = vec![0.0; k];
            for a in 0..l {
                h[a * k + a] += ridge;
                grad[a] = gm[a] - utb[a] + ridge * x[a];
            }
            if normalized {
                for a in 0..l {
                    h[a * k + l] = g[ps + a];
                    h[l * k + a] = g[ps + a];
                }
                h[l * k + l] = g[ps + l];
                grad[l] = gm[l] - mass;
            }
            let Some(step) = newton_direction(&h, k, &grad) else {
                break;
            };
            // Newton decrement: the predicted decrease is −gᵀδ/2.
            let predicted = -0.5 * dot(&grad, &step);
            if predicted <= 1e-13 * current.abs().max(1.0) {
                break;
            }
            let mut delta = step;
            delta.resize(l + 1, 0.0);
            // Start the line search where no natural parameter grows by more
            // than MAX_THETA_STEP: from a poor start a full Newton step can
            // raise U b̃ by hundreds (e^θ far out of range). Decreases are
            // harmless (e^θ only shrinks) and are not limited.
            let theta_step = self.natural(&delta[..l]);
            let largest = theta_step.iter().fold(0.0f64, |m, v| m.max(v + delta[l]));
            let first = if largest > MAX_THETA_STEP {
                (largest / MAX_THETA_STEP).log2().ceil() as i32
            } else {
                0
            };
            let x_old = x.clone();
            let (value, halvings) = backtrack(&mut x, &x_old, &delta, first, current, |x| {
                objective(x, self.means_at(x, &mut means))
            });
            let Some(halvings) = halvings else {
                break;
            };
            let decrease = current - value;
            current = value;
            let moved = 0.5f64.powi(halvings) * delta.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let scale = 1.0 + x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            if decrease <= 1e-15 * current.abs().max(1.0) || moved <= 1e-12 * scale {
                break;
            }
        }
        x.truncate(l);
        Ok(x)
    }

    /// e^{U b̃} / Σ e^{U b̃} for the exponential links (eq. 28, normalised,
    /// computed through log-sum-exp); for the Gaussian family footnote 4.
    fn reconstruct(&self, coordinates: &[f64]) -> Result<Vec<f64>, EpcaError> {
        validate_coordinates(coordinates, self.data.n_bases)?;
        let mut theta = self.natural(coordinates);
        F::log_reconstruction_in_place(&mut theta);
        Ok(recon::normalised_from_log(&theta))
    }
}

impl<F: Family> FittedModel for EpcaModel<F> {
    fn log_reconstruction(&self, coordinates: &[f64], mass: f64) -> Result<Vec<f64>, EpcaError> {
        validate_coordinates(coordinates, self.data.n_bases)?;
        let mut theta = self.natural(coordinates);
        if self.data.normalized {
            let mut means = theta.clone();
            F::means_in_place(&mut means);
            let shift = F::offset_shift(mass, means.iter().sum(), self.data.dim);
            if shift.is_finite() {
                for t in &mut theta {
                    *t += shift;
                }
            }
        }
        F::log_reconstruction_in_place(&mut theta);
        Ok(theta)
    }

    /// For the Gaussian family without the normalisation constraint, U b̃
    /// (its mean is its natural parameter, and it minimises the squared L2
    /// error as PCA does); `None` otherwise (eq. 28 is not linear).
    fn linear_reconstruction(&self, coordinates: &[f64]) -> Result<Option<Vec<f64>>, EpcaError> {
        if F::NAME != <crate::Gaussian as Kernels>::NAME || self.data.normalized {
            return Ok(None);
        }
        validate_coordinates(coordinates, self.data.n_bases)?;
        Ok(Some(self.natural(coordinates)))
    }

    fn training_coordinates(&self) -> &[f64] {
        &self.data.coordinates
    }
}

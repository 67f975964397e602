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
use crate::gram::{TILE, weighted_gram};
use crate::linalg::{newton_direction, newton_direction_into, packed_len, unpack_into};
use crate::params::FitInfo;
use crate::problem::{backtrack, dot, half_ridge};
use crate::vexp::{Affine, affine_max};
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
/// Halvings of the Newton step tried for [`MAX_THETA_STEP`] at most.
const MAX_CAP_HALVINGS: i32 = 30;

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
        Self {
            data,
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

    /// Σ F(θ) and Σ f(θ) at θ = U x[..l] + x[l], tile by tile without
    /// storing the means; with `products`, also g = Σ_i f'(θ_i) [u_i ⊗ u_i
    /// (packed) | u_i | 1] (the Newton weights' side of eq. 26, Kᵀ D) and
    /// gm = Σ_i f(θ_i) [u_i | 1] (the gradient's), computed from each tile's
    /// means while its rows of U are in L1.
    ///
    /// `means` is scratch of at least min(|S|, [`TILE`]) entries (passed in
    /// so that a projection at a few dozen states does not clear a whole
    /// tile's stack array at every evaluation).
    fn evaluate_at(
        &self,
        x: &[f64],
        products: Option<(&mut [f64], &mut [f64])>,
        means: &mut [f64],
    ) -> (f64, f64) {
        let (d, l) = (self.data.dim, self.data.n_bases);
        let basis = &self.data.basis;
        let (mut pot, mut mean_sum) = (0.0, 0.0);
        let mut products = products;
        if let Some((g, gm)) = products.as_mut() {
            g.fill(0.0);
            gm.fill(0.0);
        }
        for r0 in (0..d).step_by(TILE) {
            let rows = TILE.min(d - r0);
            let m = &mut means[..rows];
            let tile_pot = F::affine_means(Affine::new(&basis[r0..], d, &x[..=l]), m, None);
            pot += tile_pot;
            mean_sum += if F::POTENTIAL_IS_MEAN {
                tile_pot
            } else {
                m.iter().sum()
            };
            if let Some((g, gm)) = products.as_mut() {
                if F::VARIANCE_IS_MEAN {
                    weighted_gram(&basis[r0..], d, l, m, true, g);
                } else {
                    let mut weights = [0.0; TILE];
                    let w = &mut weights[..rows];
                    for (wi, &mi) in w.iter_mut().zip(m.iter()) {
                        *wi = F::variance(mi);
                    }
                    weighted_gram(&basis[r0..], d, l, w, true, g);
                    weighted_gram(&basis[r0..], d, l, m, false, gm);
                }
            }
        }
        if let Some((g, gm)) = products
            && F::VARIANCE_IS_MEAN
        {
            gm.copy_from_slice(&g[packed_len(l)..]);
        }
        (pot, mean_sum)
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
        // Most entries of a belief sit below both floors: their weight and
        // target are these two numbers (f⁻¹ is not recomputed for each).
        let (floor_weight, floor_target) =
            (F::variance(weight_floor), F::natural_of_mean(target_floor));
        let basis = &self.data.basis;
        let mut g = vec![0.0; q];
        let mut rhs = vec![0.0; l + 1];
        let mut w = [0.0; TILE];
        let mut wt = [0.0; TILE];
        for r0 in (0..d).step_by(TILE) {
            let rows = TILE.min(d - r0);
            for ((wi, wti), &bi) in w[..rows]
                .iter_mut()
                .zip(wt[..rows].iter_mut())
                .zip(&b[r0..r0 + rows])
            {
                // target_floor < weight_floor, so such an entry is below both.
                if bi <= target_floor {
                    *wi = floor_weight;
                    *wti = floor_weight * floor_target;
                } else {
                    *wi = F::variance(bi.max(weight_floor));
                    *wti = *wi * F::natural_of_mean(bi.max(target_floor));
                }
            }
            weighted_gram(&basis[r0..], d, l, &w[..rows], true, &mut g);
            weighted_gram(&basis[r0..], d, l, &wt[..rows], false, &mut rhs);
        }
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
        // Every work vector of one projection in one allocation (they are
        // small and a projection at a few dozen states is dominated by
        // fixed costs): Uᵀ b (+ Σ b), g, gm, H, ∇, the previous x, δ and
        // the Cholesky scratch.
        let mut scratch = vec![0.0; 4 * (l + 1) + q + 2 * k * k + k + TILE.min(d)];
        let (utb_all, rest) = scratch.split_at_mut(l + 1);
        let (g, rest) = rest.split_at_mut(q);
        let (gm, rest) = rest.split_at_mut(l + 1);
        let (h, rest) = rest.split_at_mut(k * k);
        let (grad, rest) = rest.split_at_mut(k);
        let (x_old, rest) = rest.split_at_mut(l + 1);
        let (delta, rest) = rest.split_at_mut(l + 1);
        let (work, means) = rest.split_at_mut(k * k);
        // Uᵀ b (and Σ b, unused: `mass` is the validated sum).
        weighted_gram(&self.data.basis, d, l, distribution, false, utb_all);
        let utb = &utb_all[..l];
        let objective = |x: &[f64], pot: f64| {
            pot - dot(utb, &x[..l]) - mass * x[l] + half_ridge(&x[..l], ridge)
        };
        let mut x = match warm_start {
            Some(w) => {
                let mut x = w.to_vec();
                x.push(0.0);
                x
            }
            None => self.cold_start(distribution),
        };
        // g and gm at the current x (see `evaluate_at`); every evaluation
        // computes them, and the line search's last evaluation is at the x
        // it returns, so they are always those of x.
        let (mut pot, mean_sum) = self.evaluate_at(&x, Some((&mut *g, &mut *gm)), means);
        if normalized {
            let shift = F::offset_shift(mass, mean_sum, d);
            if shift.is_finite() {
                x[l] = shift;
                pot = self.evaluate_at(&x, Some((&mut *g, &mut *gm)), means).0;
            }
        }
        let mut current = objective(&x, pot);
        // The largest natural parameter at x (for the line search's start),
        // computed when first needed.
        let mut theta_max: Option<f64> = None;
        // δ: k Newton entries, then 0 for the offset when it is not a variable.
        for _ in 0..PROJECT_MAX_ITERATIONS {
            unpack_into(&g[..ps], l, h, k);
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
            if !newton_direction_into(h, k, grad, work, &mut delta[..k]) {
                break;
            }
            // Newton decrement: the predicted decrease is −gᵀδ/2.
            let predicted = -0.5 * dot(grad, &delta[..k]);
            if predicted <= 1e-13 * current.abs().max(1.0) {
                break;
            }
            // Start the line search at the longest step 2⁻ʰ δ after which
            // no natural parameter exceeds the largest one now by more than
            // MAX_THETA_STEP: from a poor start a full Newton step can raise
            // U b̃ by hundreds (e^θ far out of range). Entries far below the
            // largest may rise further (their e^θ stays small), which is
            // what a posterior that empties a region of a peaked belief
            // needs; decreases are not limited.
            let cap = *theta_max
                .get_or_insert_with(|| affine_max(Affine::new(&self.data.basis, d, &x), d))
                + MAX_THETA_STEP;
            x_old.copy_from_slice(&x);
            let mut first = 0;
            let mut first_max = f64::INFINITY;
            while first <= MAX_CAP_HALVINGS {
                let t = 0.5f64.powi(first);
                for ((xi, &o), &di) in x.iter_mut().zip(&*x_old).zip(&*delta) {
                    *xi = o + t * di;
                }
                first_max = affine_max(Affine::new(&self.data.basis, d, &x), d);
                if first_max <= cap {
                    break;
                }
                first += 1;
            }
            let (value, halvings) = backtrack(&mut x, x_old, delta, first, current, |x| {
                objective(x, self.evaluate_at(x, Some((&mut *g, &mut *gm)), means).0)
            });
            theta_max = match halvings {
                Some(h) if h == first => Some(first_max),
                _ => None,
            };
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

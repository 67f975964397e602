//! Fitting parameters, checked once (linfa `ParamGuard` style), and what a
//! fit reports back (faer-style Info).

use std::marker::PhantomData;

use serde::{Deserialize, Serialize};

use crate::family::{Exponential, Family};
use crate::{Distributions, EpcaError, EpcaModel};

/// The ridge λ of eq. 26/27: the penalised objective is
/// L + (λ/2)(‖U‖² + ‖B̃‖²).
pub const DEFAULT_RIDGE: f64 = 1e-5;

/// Entry point: `Epca::params(l)` (exponential link, eq. 6),
/// `Epca::normalized(l)` (footnote 5) or `Epca::with_family::<F>(l)`.
#[derive(Debug, Clone, Copy)]
pub struct Epca;

impl Epca {
    /// Parameters for E-PCA with the exponential link (eq. 6-8) and `n_bases` bases.
    pub fn params(n_bases: usize) -> EpcaParams<Exponential> {
        EpcaParams::new(n_bases)
    }

    /// Parameters for E-PCA with the normalised link of footnote 5,
    /// f(U b̃) = e^{U b̃} / Σ e^{U b̃}, whose loss is the normalised KL
    /// divergence (weighted by each column's mass).
    pub fn normalized(n_bases: usize) -> EpcaParams<Exponential> {
        EpcaParams::new(n_bases).normalized(true)
    }

    /// Parameters for E-PCA with any [`Family`] (e.g. [`crate::Gaussian`], which is PCA).
    pub fn with_family<F: Family>(n_bases: usize) -> EpcaParams<F> {
        EpcaParams::new(n_bases)
    }
}

/// Unchecked E-PCA parameters (a builder). Call [`EpcaParams::check`] to get
/// [`EpcaValidParams`], or [`EpcaParams::fit`] to check and fit at once.
#[derive(Debug, Clone)]
pub struct EpcaParams<F: Family> {
    n_bases: usize,
    max_iterations: usize,
    tolerance: f64,
    min_loss: f64,
    restarts: usize,
    seed: u64,
    ridge: f64,
    init_scale: f64,
    normalized: bool,
    refine_steps: usize,
    max_stored_means: usize,
    family: PhantomData<F>,
}

/// Default of [`EpcaParams::max_stored_means`]: 1 GiB.
pub const DEFAULT_MAX_STORED_MEANS: usize = 1 << 30;

impl<F: Family> EpcaParams<F> {
    fn new(n_bases: usize) -> Self {
        Self {
            n_bases,
            max_iterations: 200,
            tolerance: 1e-7,
            min_loss: 0.0,
            restarts: 1,
            seed: 0,
            ridge: DEFAULT_RIDGE,
            init_scale: 0.1,
            normalized: false,
            refine_steps: 20,
            max_stored_means: DEFAULT_MAX_STORED_MEANS,
            family: PhantomData,
        }
    }

    /// Sweep budget: at most this many iterations of Table 1 (default 200).
    pub fn max_iterations(mut self, n: usize) -> Self {
        self.max_iterations = n;
        self
    }

    /// Stop when the penalised objective changes by at most this fraction
    /// of itself in one sweep (default 1e-7; 0 disables).
    pub fn tolerance(mut self, tol: f64) -> Self {
        self.tolerance = tol;
        self
    }

    /// Stop when the total divergence Σ_j B_{F*}(b_j ‖ U b̃_j) (eq. 5, without
    /// the ridge) is at most this (the ε of Table 1; default 0 = disabled).
    pub fn min_loss(mut self, eps: f64) -> Self {
        self.min_loss = eps;
        self
    }

    /// Number of random restarts; the lowest penalised objective wins (default 1).
    pub fn restarts(mut self, n: usize) -> Self {
        self.restarts = n;
        self
    }

    /// Seed of the ChaCha8 generator that draws the initial U and B̃ (default 0).
    pub fn seed(mut self, seed: u64) -> Self {
        self.seed = seed;
        self
    }

    /// The ridge λ of eq. 26/27 (default 1e-5).
    pub fn ridge(mut self, lambda: f64) -> Self {
        self.ridge = lambda;
        self
    }

    /// Standard deviation of the random initial entries of U and B̃ (default 0.1).
    pub fn init_scale(mut self, scale: f64) -> Self {
        self.init_scale = scale;
        self
    }

    /// Use the normalised link of footnote 5 (default false).
    pub fn normalized(mut self, yes: bool) -> Self {
        self.normalized = yes;
        self
    }

    /// After the sweeps, at most this many extra B̃ steps (eq. 26, U fixed)
    /// polish the training coordinates for the final U, so that they agree
    /// with [`crate::Compressor::project`] (default 20; 0 disables).
    pub fn refine_steps(mut self, n: usize) -> Self {
        self.refine_steps = n;
        self
    }

    /// The largest the |S| × n matrix of means f(U B̃) may be, in bytes, to
    /// be kept between half-steps (default [`DEFAULT_MAX_STORED_MEANS`]).
    /// Above it the means are never stored whole: each half-step recomputes
    /// them block by block from U and B̃ (two exponentials per entry per
    /// half-step instead of one per half-step), so memory stays O((|S| + n) l).
    /// The steps are the same; results differ by rounding only for the
    /// normalised link (stored means are shifted, streamed ones recomputed),
    /// and not at all otherwise (tested).
    pub fn max_stored_means(mut self, bytes: usize) -> Self {
        self.max_stored_means = bytes;
        self
    }

    /// Checks every rule once and returns the valid parameters.
    ///
    /// # Errors
    /// [`EpcaError::InvalidParameter`] naming the first parameter that breaks its rule.
    pub fn check(self) -> Result<EpcaValidParams<F>, EpcaError> {
        let bad = |name, reason: &str| {
            Err(EpcaError::InvalidParameter {
                name,
                reason: reason.to_string(),
            })
        };
        if self.n_bases == 0 {
            return bad("n_bases", "at least one basis is needed");
        }
        if self.max_iterations == 0 {
            return bad("max_iterations", "at least one iteration is needed");
        }
        if !(self.tolerance.is_finite() && self.tolerance >= 0.0) {
            return bad("tolerance", "must be a finite number >= 0");
        }
        if !(self.min_loss.is_finite() && self.min_loss >= 0.0) {
            return bad("min_loss", "must be a finite number >= 0");
        }
        if self.restarts == 0 {
            return bad("restarts", "at least one start is needed");
        }
        if !(self.ridge.is_finite() && self.ridge > 0.0) {
            return bad("ridge", "must be a finite number > 0 (the paper uses 1e-5)");
        }
        if !(self.init_scale.is_finite() && self.init_scale > 0.0) {
            return bad("init_scale", "must be a finite number > 0");
        }
        Ok(EpcaValidParams(self))
    }

    /// Checks the parameters and fits (see [`EpcaValidParams::fit`]).
    ///
    /// # Errors
    /// As [`EpcaParams::check`] and [`EpcaValidParams::fit`].
    pub fn fit(self, data: Distributions<'_>) -> Result<EpcaModel<F>, EpcaError> {
        self.check()?.fit(data)
    }
}

/// Parameters that passed [`EpcaParams::check`].
#[derive(Debug, Clone)]
pub struct EpcaValidParams<F: Family>(EpcaParams<F>);

impl<F: Family> EpcaValidParams<F> {
    /// The same parameters with the means never stored (a distributed fit:
    /// stored means would be split between the ranks' columns and rows).
    pub(crate) fn streamed(&self) -> Self {
        let mut p = self.clone();
        p.0.max_stored_means = 0;
        p
    }

    /// Number of bases l.
    pub fn n_bases(&self) -> usize {
        self.0.n_bases
    }
    /// Sweep budget.
    pub fn max_iterations(&self) -> usize {
        self.0.max_iterations
    }
    /// Relative-change tolerance.
    pub fn tolerance(&self) -> f64 {
        self.0.tolerance
    }
    /// Minimum-loss stop (0 = disabled).
    pub fn min_loss(&self) -> f64 {
        self.0.min_loss
    }
    /// Number of random starts.
    pub fn restarts(&self) -> usize {
        self.0.restarts
    }
    /// Seed.
    pub fn seed(&self) -> u64 {
        self.0.seed
    }
    /// Ridge λ.
    pub fn ridge(&self) -> f64 {
        self.0.ridge
    }
    /// Initial entry scale.
    pub fn init_scale(&self) -> f64 {
        self.0.init_scale
    }
    /// Whether the normalised link of footnote 5 is used.
    pub fn is_normalized(&self) -> bool {
        self.0.normalized
    }
    /// Extra B̃ steps after the sweeps.
    pub fn refine_steps(&self) -> usize {
        self.0.refine_steps
    }
    /// Largest stored means matrix, in bytes.
    pub fn max_stored_means(&self) -> usize {
        self.0.max_stored_means
    }
}

/// Why a fit stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum StopReason {
    /// The penalised objective changed by at most `tolerance` (relative).
    Converged,
    /// The divergence reached `min_loss` (Table 1's ε).
    MinLoss,
    /// The sweep budget ran out (the paper's "stopped before it fully converged").
    MaxIterations,
}

/// What a fit did: the info value returned beside the model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FitInfo {
    /// Iterations (sweeps) of the winning start.
    pub iterations: usize,
    /// Penalised objective Σ B_{F*} + (λ/2)(‖U‖² + ‖B̃‖²) of the winning
    /// start: entry 0 at the initialisation, entry k after sweep k. It never
    /// rises (up to floating-point summation order, ~1e-12 relative).
    pub objective_history: Vec<f64>,
    /// Final penalised objective, after the coordinate polish (≤ the last
    /// history entry).
    pub objective: f64,
    /// Final divergence Σ_j B_{F*}(b_j ‖ U b̃_j) without the ridge (for the
    /// exponential link: the total unnormalised KL; normalised link: Σ_j m_j KL).
    pub divergence: f64,
    /// Which criterion stopped the winning start.
    pub stop: StopReason,
    /// Final penalised objective of every start, in order (the lowest wins).
    pub restart_objectives: Vec<f64>,
    /// Index of the winning start.
    pub best_restart: usize,
}

/// Passed to the observer after every sweep.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IterationReport {
    /// Which random start (from 0).
    pub restart: usize,
    /// Sweep number (from 1).
    pub iteration: usize,
    /// Penalised objective after this sweep.
    pub objective: f64,
    /// Divergence (objective without the ridge) after this sweep.
    pub divergence: f64,
    /// Columns of B̃ whose full Newton step (eq. 26) was cut back by the line search.
    pub backtracked_columns: usize,
    /// Rows of U whose full Newton step (eq. 27) was cut back by the line search.
    pub backtracked_rows: usize,
}

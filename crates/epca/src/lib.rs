#![doc = include_str!("../README.md")]
//!
//! ## In this crate
//!
//! PCA and exponential-family PCA (E-PCA) of matrices whose columns are
//! probability distributions or counts (sections 3-5 and Table 1 of Roy,
//! Gordon & Thrun 2005). Nothing here knows about POMDPs.
//!
//! - [`Distributions`]: the validated |S| × n data matrix B (column-major).
//! - [`Pca`] → [`PcaModel`]: thin SVD, centred or not (the paper's eq. 1 is
//!   uncentred); footnote-4 reconstructions.
//! - [`Epca`] → [`EpcaParams`] → [`EpcaValidParams`] → [`EpcaModel`]: E-PCA
//!   with any [`Family`] (loss = Bregman divergence eq. 5, link f):
//!   [`Exponential`] (eq. 6-8, the paper's), its normalised form of
//!   footnote 5 (`Epca::normalized`), and [`Gaussian`] (= PCA). Fitting is
//!   Gordon's alternating Newton method (eq. 26/27, ridge 1e-5), each block
//!   step guarded by backtracking so the penalised objective never rises,
//!   with restarts, stop criteria, a [`FitInfo`] and an observer.
//! - Every model is a [`Compressor`] (project eq. 26 with U fixed,
//!   reconstruct eq. 28) and a [`FittedModel`]; models save and load.
//! - [`error_table`] / [`reconstruction_errors`]: model selection by
//!   reconstruction error; [`ErrorRow`] is the `errors.csv` schema.
//!
//! # The normalised link (footnote 5)
//! For a column b of mass m = Σb and natural parameters θ = U b̃, the
//! normalised loss is m·KL(b/m ‖ softmax θ) = Σ b ln(b/m) − b·θ + m·lse(θ).
//! Since m·lse(θ) = min_c [Σ_i e^{θ_i + c} − m c] + m ln m − m, the
//! normalised E-PCA problem is exactly the exponential one with one free,
//! unpenalised offset c_j per column: minimising over (U, B̃, c) the loss
//! Σ_ij e^{θ_ij + c_j} − b_ij(θ_ij + c_j) is minimising the normalised loss
//! over (U, B̃). Every block stays convex: (b̃_j, c_j) jointly (a Newton step
//! of eq. 26 with the constant basis 1 appended and no ridge on c), each row
//! of U with the offsets fixed (eq. 27 unchanged, still separable by rows),
//! and c alone, whose minimiser is closed-form (c_j += ln(m_j / Σ_i e^{θ_ij + c_j})).
//! After each sweep the offsets are exact, so the monitored objective *is*
//! the normalised one, and it never rises. The model keeps l bases; the
//! offset is only the normalisation constant, which is why the normalised
//! link needs one basis fewer.
//!
//! # Speed
//! See `README.md`: the sweep is built on GEMMs over fixed blocks (the
//! row-wise Kronecker product of U with itself times e^{U B̃}), a vectorised
//! exponential, rayon, and sparse data terms; the result does not depend on
//! the number of threads.
// `# Errors` and `# Panics` sections on every public function that needs
// one (CI's clippy runs with `-D warnings`).
#![warn(clippy::missing_errors_doc, clippy::missing_panics_doc)]

mod batched;
mod comm;
mod compressor;
mod data;
mod error;
mod family;
mod fit;
mod fitted;
mod gram;
mod io;
mod linalg;
mod model;
mod params;
mod pca;
mod problem;
mod recon;
mod selection;
mod shard;
mod sparse;
mod synthetic;
mod unbatched;
mod vexp;

#[cfg(test)]
mod tests;

pub use comm::{Collective, SingleProcess};
pub use compressor::Compressor;
pub use data::Distributions;
pub use error::EpcaError;
pub use family::{Exponential, Family, Gaussian};
pub use fitted::FittedModel;
pub use io::{FORMAT_VERSION, MAGIC};
pub use model::EpcaModel;
pub use params::{
    DEFAULT_MAX_STORED_MEANS, DEFAULT_RIDGE, Epca, EpcaParams, EpcaValidParams, FitInfo,
    IterationReport, StopReason,
};
pub use pca::{Pca, PcaModel};
pub use recon::RECONSTRUCTION_FLOOR;
pub use selection::{
    ErrorRow, ReconstructionErrors, SelectionEntry, Summary, error_table, reconstruction_errors,
};
pub use shard::Shard;
pub use sparse::SparseDistributions;
pub use synthetic::grid_blobs;
pub use vexp::exp_in_place;

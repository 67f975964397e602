//! PCA and exponential-family PCA (E-PCA) of matrices whose columns are
//! probability distributions or counts (sections 3-5 and Table 1 of Roy,
//! Gordon & Thrun 2005). Nothing here knows about POMDPs.

mod compressor;
mod error;

pub use compressor::Compressor;
pub use error::EpcaError;

//! The toy problem of sections 3, 5 and 7: two circular corridors, and the
//! experiments of Figures 8-11 (compression) and 15 (policies).

mod compression;
mod config;
mod model;
mod policy;
mod settings;

pub use compression::{
    collect_toy_beliefs, compression_table, distributions, error_row, fit_epca, fit_pca,
};
pub use config::ToyConfig;
pub use model::{DECLARE, LEFT, RIGHT, SENSE, Toy};
pub use policy::{CompressedPolicy, Heuristic, PolicyRow, evaluate_compressed, evaluate_heuristic};
pub use settings::{
    BaselineSettings, CollectionSettings, CompressionSettings, EpcaSettings, PolicySettings,
    QuickSettings, SensitivitySettings, Support, ToyExperiment,
};

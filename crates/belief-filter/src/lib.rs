#![doc = include_str!("../README.md")]
//!
//! ## In this crate
//!
//! Beliefs and the exact Bayes filter of section 6 (eq. 34-36).
//!
//! The filter works through the small [`FilterModel`] trait, which a tabular
//! POMDP implements directly and a structured model (a known robot pose beside
//! a hidden person) implements without tables.
// `# Errors` and `# Panics` sections on every public function that needs
// one (CI's clippy runs with `-D warnings`).
#![warn(clippy::missing_errors_doc, clippy::missing_panics_doc)]

mod collect;
mod error;
pub mod filter;
pub mod mdp;
mod model;
mod tabular;

pub use collect::{
    BeliefSet, CollectInfo, CollectParams, Controller, collect_beliefs, collect_episodes,
};
pub use error::FilterError;
pub use model::{FilterModel, GenerativeModel, Outcome};

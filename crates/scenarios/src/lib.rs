//! The paper's problems — toy, Wean Hall, Longwood, people-finding — built
//! from configuration files, with their heuristic controllers and experiments.
//!
//! This project's experiments, not a crate to depend on: `publish = false`
//! (the library crates are `pomdp-model`, `belief-filter`, `epca`, `fvi`,
//! `belief-mdp` and `pbvi`).

mod error;
pub mod heuristics;
pub mod longwood;
pub mod maps;
pub mod mdp;
pub mod nav;
pub mod navigation;
pub mod people;
pub mod toy;
pub mod von_mises;
pub mod wean;

pub use error::ScenarioError;
use error::{check_probability, parse_checked};
pub use toy::{Toy, ToyConfig, ToyExperiment};

//! The paper's problems — toy, Wean Hall, Longwood, people-finding — built
//! from configuration files, with their heuristic controllers and experiments.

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
use error::{check_probability, parse_toml};
pub use toy::{Toy, ToyConfig, ToyExperiment};

//! The toy problem of sections 3, 5 and 7: two circular corridors.

mod config;
mod model;

pub use config::ToyConfig;
pub use model::{DECLARE, LEFT, RIGHT, SENSE, Toy};

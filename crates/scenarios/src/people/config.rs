//! The constants of the people-finding problem, read from TOML
//! (`fixtures/people.toml`; `docs/people.md` gives the reason for each).

use serde::{Deserialize, Serialize};

use crate::ScenarioError;
use crate::maps::ResampleParams;

/// Every constant of one people-finding problem (section 7, "Finding People").
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PeopleConfig {
    /// The person's grid: the map resampled to these cells (the paper: 0.2 m).
    pub person_cells: ResampleParams,
    /// The robot's navigation grid: the map resampled to these cells; each
    /// free cell is one robot pose, placed on the free person cell nearest
    /// its centre. Must be a whole multiple of `person_cells.resolution`.
    pub robot_cells: ResampleParams,
    /// The robot's start, metres from the map's lower-left corner.
    pub start: [f64; 2],
    /// Random-walk sub-steps the person takes per time step.
    pub person_substeps: usize,
    /// Per sub-step, the probability of moving to one of the four
    /// neighbouring person cells (a quarter each; a move into a wall stays).
    pub person_move_probability: f64,
    /// The sensor sees the person at most this far (metres, centre to centre).
    pub sensor_range: f64,
    /// Probability of not seeing a person who is in view (the paper: 1%).
    pub false_negative: f64,
}

impl PeopleConfig {
    /// Parses and checks a configuration.
    ///
    /// # Errors
    /// [`ScenarioError::Parse`] for TOML that does not fit, [`ScenarioError::Config`] naming
    /// the value for a value that cannot describe a problem.
    pub fn from_toml(text: &str) -> Result<Self, ScenarioError> {
        crate::parse_checked(text, Self::check)
    }

    /// Checks the values that do not need the map; the error names the value.
    ///
    /// # Errors
    /// [`ScenarioError::Config`].
    pub fn check(&self) -> Result<(), ScenarioError> {
        let bad = |msg: String| Err(ScenarioError::Config(msg));
        let ratio = self.robot_cells.resolution / self.person_cells.resolution;
        if !(ratio.is_finite() && ratio >= 1.0 - 1e-9 && (ratio - ratio.round()).abs() < 1e-6) {
            return bad(format!(
                "robot_cells.resolution = {} m must be a whole multiple of person_cells.resolution = {} m",
                self.robot_cells.resolution, self.person_cells.resolution
            ));
        }
        if !self.start.iter().all(|v| v.is_finite()) {
            return bad(format!("start = {:?} must be finite metres", self.start));
        }
        if self.person_substeps == 0 || self.person_substeps > 8 {
            return bad(format!(
                "person_substeps = {} must lie in 1..=8 (the stencil grows with its square)",
                self.person_substeps
            ));
        }
        crate::check_probability("person_move_probability", self.person_move_probability)?;
        if !(self.sensor_range.is_finite() && self.sensor_range > 0.0 && self.sensor_range <= 50.0)
        {
            return bad(format!(
                "sensor_range = {} m must lie in (0, 50]",
                self.sensor_range
            ));
        }
        if !(0.0..1.0).contains(&self.false_negative) {
            return bad(format!(
                "false_negative = {} must lie in [0, 1): a sensor that never sees finds nobody",
                self.false_negative
            ));
        }
        Ok(())
    }
}

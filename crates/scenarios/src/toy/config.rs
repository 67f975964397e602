//! The constants of one toy problem instance, read from TOML.

use serde::{Deserialize, Serialize};

use crate::ScenarioError;

/// Every constant of a toy problem (section 3, Figure 7): two circular
/// corridors of `positions` cells each. `docs/toy.md` gives the reasoning
/// behind the values in `fixtures/toy.toml`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ToyConfig {
    /// N, the positions per corridor (|S| = 2N, |Z| = N + 2).
    pub positions: usize,
    /// Cells moved by one `left` or `right` before noise.
    pub step: usize,
    /// Concentration κ of the von Mises motion noise (radians⁻², on the
    /// circle of N cells mapped to [−π, π)).
    pub motion_concentration: f64,
    /// Concentration of the von Mises position reading after `left`/`right`.
    pub observation_concentration: f64,
    /// Mean position of the initial belief (the same in both corridors).
    pub initial_mean: f64,
    /// Concentration of the initial belief's position (the paper: 1.0).
    pub initial_concentration: f64,
    /// The goal position of corridor 0 and of corridor 1.
    pub goals: [usize; 2],
    /// `declare_goal` pays off within this many cells of the goal (0: the goal cell only).
    pub goal_half_width: usize,
    /// R(s, declare_goal) inside the goal region of the current corridor.
    pub goal_reward: f64,
    /// R(s, declare_goal) everywhere else.
    pub wrong_goal_reward: f64,
    /// R(s, left) = R(s, right).
    pub move_reward: f64,
    /// R(s, sense_corridor).
    pub sense_reward: f64,
    /// γ (the paper uses 1: episodes end at `declare_goal`).
    pub discount: f64,
}

impl ToyConfig {
    /// Parses a `ToyConfig` from TOML text.
    pub fn from_toml(text: &str) -> Result<Self, ScenarioError> {
        crate::parse_checked(text, Self::check)
    }

    /// Checks every rule a valid problem needs; the error says which value to change.
    pub fn check(&self) -> Result<(), ScenarioError> {
        let bad = |msg: String| Err(ScenarioError::Config(msg));
        if self.positions < 3 {
            return bad(format!(
                "positions = {} but a corridor needs at least 3 positions",
                self.positions
            ));
        }
        if self.step >= self.positions {
            return bad(format!(
                "step = {} must be smaller than positions = {}",
                self.step, self.positions
            ));
        }
        for (name, k) in [
            ("motion_concentration", self.motion_concentration),
            ("observation_concentration", self.observation_concentration),
            ("initial_concentration", self.initial_concentration),
        ] {
            if !(k.is_finite() && k >= 0.0) {
                return bad(format!("{name} = {k} must be a finite number >= 0"));
            }
        }
        if !(self.initial_mean.is_finite()
            && (0.0..self.positions as f64).contains(&self.initial_mean))
        {
            return bad(format!(
                "initial_mean = {} must lie in [0, {})",
                self.initial_mean, self.positions
            ));
        }
        if let Some(g) = self.goals.iter().find(|&&g| g >= self.positions) {
            return bad(format!(
                "goal {g} is outside the corridor (positions 0..{})",
                self.positions
            ));
        }
        if 2 * self.goal_half_width + 1 >= self.positions {
            return bad(format!(
                "goal_half_width = {} covers the whole corridor of {} positions",
                self.goal_half_width, self.positions
            ));
        }
        for (name, r) in [
            ("goal_reward", self.goal_reward),
            ("wrong_goal_reward", self.wrong_goal_reward),
            ("move_reward", self.move_reward),
            ("sense_reward", self.sense_reward),
        ] {
            if !r.is_finite() {
                return bad(format!("{name} = {r} must be finite"));
            }
        }
        if self.goal_reward <= self.wrong_goal_reward {
            return bad(format!(
                "goal_reward = {} must exceed wrong_goal_reward = {}",
                self.goal_reward, self.wrong_goal_reward
            ));
        }
        if !(self.discount > 0.0 && self.discount <= 1.0) {
            return bad(format!("discount = {} must lie in (0, 1]", self.discount));
        }
        if self.discount == 1.0 && (self.move_reward >= 0.0 || self.sense_reward >= 0.0) {
            return bad(
                "with discount = 1 the move and sense rewards must be negative, otherwise \
                 wandering forever is worth as much as reaching the goal"
                    .to_string(),
            );
        }
        Ok(())
    }
}

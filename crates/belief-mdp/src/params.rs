//! The parameters of planning, evaluation and refinement, checked once:
//! `XxxParams::check()` returns [`Checked`] parameters (which the entry
//! points take) or [`BeliefMdpError::InvalidParameter`] naming the field.

use std::ops::Deref;

use fvi::GridMode;
use serde::{Deserialize, Serialize};

use crate::BeliefMdpError;
use crate::support::SupportKind;

/// Parameters that passed their `check()`; read them through `Deref`.
///
/// Only the `check()` methods of this crate make one, so an entry point
/// taking `&Checked<P>` never sees an invalid `P`.
#[derive(Debug, Clone, PartialEq)]
pub struct Checked<P>(P);

impl<P> Deref for Checked<P> {
    type Target = P;

    fn deref(&self) -> &P {
        &self.0
    }
}

impl<P> Checked<P> {
    /// The parameters themselves (to change and check again).
    pub fn into_inner(self) -> P {
        self.0
    }
}

/// `Err(InvalidParameter)` unless `ok`.
fn rule(ok: bool, name: &'static str, reason: &str) -> Result<(), BeliefMdpError> {
    if ok {
        Ok(())
    } else {
        Err(BeliefMdpError::InvalidParameter {
            name,
            reason: reason.to_string(),
        })
    }
}

/// The most simulated steps one evaluation (trials × horizon) or one
/// refinement (rounds × episodes × horizon) may ask for: 10⁹, a quarter of
/// an hour or more on a small model and far above any run of the project
/// (issue 16: `--horizon 18446744073709551615` ran forever).
pub const MAX_SIMULATED_STEPS: u64 = 1_000_000_000;

/// Refuses `runs × horizon` simulated steps above [`MAX_SIMULATED_STEPS`].
fn check_steps(runs: usize, horizon: usize, what: &str) -> Result<(), BeliefMdpError> {
    let steps = (runs as u128) * (horizon as u128);
    rule(
        steps <= u128::from(MAX_SIMULATED_STEPS),
        "horizon",
        &format!(
            "{what} = {runs} x {horizon} = {steps} simulated steps at most, above the limit \
             of {MAX_SIMULATED_STEPS}: use a shorter horizon or fewer trials"
        ),
    )
}

/// How to choose the support points B̃* and solve (Table 2, steps 1-4).
#[derive(Debug, Clone, PartialEq)]
pub struct PlanParams {
    /// Where the support points come from.
    pub support: SupportKind,
    /// The size budget (at least 1): a grid has at most this many nodes, and
    /// at most this many distinct training points are used (evenly spread
    /// over them).
    pub n_points: usize,
    /// Grid weighting (the paper's cell representative, or multilinear).
    pub grid_mode: GridMode,
    /// k of the k-nearest-neighbour averager used for point-set supports
    /// (at least 1; capped at the number of points).
    pub neighbours: usize,
    /// Value iteration stops at this max-norm Bellman residual (finite, ≥ 0).
    pub tolerance: f64,
    /// ... or after this many backups (at least 1).
    pub max_iterations: usize,
}

impl PlanParams {
    /// A multilinear grid of at most `n_points` nodes, 1-NN for point sets,
    /// residual 1e-9, at most 100,000 backups.
    pub fn new(support: SupportKind, n_points: usize) -> Self {
        Self {
            support,
            n_points,
            grid_mode: GridMode::Multilinear,
            neighbours: 1,
            tolerance: 1e-9,
            max_iterations: 100_000,
        }
    }

    /// Checks every rule stated on the fields.
    ///
    /// # Errors
    /// [`BeliefMdpError::InvalidParameter`] naming the first field that breaks its rule.
    pub fn check(self) -> Result<Checked<Self>, BeliefMdpError> {
        rule(
            self.n_points >= 1,
            "n_points",
            "at least one support point is needed",
        )?;
        rule(
            self.neighbours >= 1,
            "neighbours",
            "k-nearest-neighbour needs k >= 1",
        )?;
        rule(
            self.tolerance.is_finite() && self.tolerance >= 0.0,
            "tolerance",
            "must be a finite number >= 0",
        )?;
        rule(
            self.max_iterations >= 1,
            "max_iterations",
            "at least one backup is needed",
        )?;
        Ok(Checked(self))
    }
}

/// How to evaluate a controller by simulation ([`crate::evaluate`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct EvaluationParams {
    /// Number of independent trials (at least 1).
    pub trials: usize,
    /// Steps per trial at most (at least 1).
    pub horizon: usize,
    /// The master seed every trial's seed is derived from.
    pub seed: u64,
}

impl EvaluationParams {
    /// The default horizon for a discount γ: for γ < 1 the first H with
    /// γ^H ≤ 1e-4 (rewards later than that barely count; 180 for γ = 0.95);
    /// for γ = 1, 1,000 steps (episodes are expected to end at a reset
    /// long before).
    pub fn default_horizon(discount: f64) -> usize {
        if discount < 1.0 && discount > 0.0 {
            ((1e-4f64).ln() / discount.ln()).ceil().max(1.0) as usize
        } else if discount <= 0.0 {
            1
        } else {
            1000
        }
    }

    /// Checks every rule stated on the fields.
    ///
    /// # Errors
    /// [`BeliefMdpError::InvalidParameter`] naming the first field that breaks its rule.
    pub fn check(self) -> Result<Checked<Self>, BeliefMdpError> {
        rule(self.trials >= 1, "trials", "at least one trial is needed")?;
        rule(self.horizon >= 1, "horizon", "at least one step is needed")?;
        check_steps(self.trials, self.horizon, "trials x horizon")?;
        Ok(Checked(self))
    }
}

/// How to refine the support points ([`crate::refine::refine`]).
///
/// With serde, every field but the seed is read and written (a settings
/// file names the rules; the caller derives the seed of a run and sets it
/// before `check()`), and an unknown field is an error.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RefineParams {
    /// Refinement rounds at most (0 only converts a grid support to k-NN).
    pub rounds: usize,
    /// Simulated episodes per round (at least 1).
    pub episodes: usize,
    /// Steps per episode at most (at least 1).
    pub horizon: usize,
    /// Total-variation distance above which a cell is split, in (0, 1].
    pub threshold: f64,
    /// Visits a (cell, action) pair needs before it is judged (at least 1).
    pub min_visits: usize,
    /// New support points per round at most (at least 1).
    pub max_new_points: usize,
    /// Master seed of the simulated episodes (not read from a file: 0 there).
    #[serde(skip)]
    pub seed: u64,
}

impl RefineParams {
    /// `rounds` rounds of 200 episodes of at most `horizon` steps, threshold
    /// 0.2, 30 visits, at most 100 new points per round.
    pub fn new(rounds: usize, horizon: usize, seed: u64) -> Self {
        Self {
            rounds,
            episodes: 200,
            horizon,
            threshold: 0.2,
            min_visits: 30,
            max_new_points: 100,
            seed,
        }
    }

    /// Checks every rule stated on the fields.
    ///
    /// # Errors
    /// [`BeliefMdpError::InvalidParameter`] naming the first field that breaks its rule.
    pub fn check(self) -> Result<Checked<Self>, BeliefMdpError> {
        rule(
            self.episodes >= 1,
            "episodes",
            "at least one episode per round is needed",
        )?;
        rule(
            self.horizon >= 1,
            "horizon",
            "at least one step per episode is needed",
        )?;
        rule(
            self.threshold > 0.0 && self.threshold <= 1.0,
            "threshold",
            "a total-variation distance in (0, 1] is needed",
        )?;
        rule(
            self.min_visits >= 1,
            "min_visits",
            "at least one visit is needed",
        )?;
        rule(
            self.max_new_points >= 1,
            "max_new_points",
            "at least one new point per round is needed",
        )?;
        let episodes = self.episodes.saturating_mul(self.rounds.max(1));
        check_steps(episodes, self.horizon, "rounds x episodes x horizon")?;
        Ok(Checked(self))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The name of the field `check` rejects.
    fn rejected<P>(result: Result<Checked<P>, BeliefMdpError>) -> &'static str {
        match result {
            Err(BeliefMdpError::InvalidParameter { name, .. }) => name,
            Err(e) => panic!("expected InvalidParameter, got {e}"),
            Ok(_) => panic!("expected InvalidParameter, got valid parameters"),
        }
    }

    fn plan() -> PlanParams {
        PlanParams::new(SupportKind::Grid, 10)
    }

    fn evaluation() -> EvaluationParams {
        EvaluationParams {
            trials: 3,
            horizon: 5,
            seed: 0,
        }
    }

    #[test]
    fn defaults_pass() {
        assert!(plan().check().is_ok());
        assert!(evaluation().check().is_ok());
        assert!(RefineParams::new(0, 10, 1).check().is_ok());
        assert_eq!(*plan().check().unwrap(), plan());
        assert_eq!(plan().check().unwrap().into_inner(), plan());
    }

    #[test]
    fn a_huge_horizon_is_refused_not_run() {
        // Issue 16: `solve --horizon 18446744073709551615` ran forever.
        let huge = EvaluationParams {
            horizon: usize::MAX,
            ..evaluation()
        };
        assert_eq!(rejected(huge.check()), "horizon");
        let just = EvaluationParams {
            trials: 1000,
            horizon: 1_000_000,
            ..evaluation()
        };
        assert!(just.check().is_ok());
        assert_eq!(
            rejected(RefineParams::new(3, usize::MAX / 2, 1).check()),
            "horizon"
        );
    }

    #[test]
    fn plan_needs_a_support_point() {
        assert_eq!(
            rejected(
                PlanParams {
                    n_points: 0,
                    ..plan()
                }
                .check()
            ),
            "n_points"
        );
    }

    #[test]
    fn plan_needs_a_neighbour() {
        assert_eq!(
            rejected(
                PlanParams {
                    neighbours: 0,
                    ..plan()
                }
                .check()
            ),
            "neighbours"
        );
    }

    #[test]
    fn plan_tolerance_is_finite_and_non_negative() {
        for tolerance in [-1e-9, f64::NAN, f64::INFINITY] {
            assert_eq!(
                rejected(
                    PlanParams {
                        tolerance,
                        ..plan()
                    }
                    .check()
                ),
                "tolerance"
            );
        }
        assert!(
            PlanParams {
                tolerance: 0.0,
                ..plan()
            }
            .check()
            .is_ok()
        );
    }

    #[test]
    fn plan_needs_a_backup() {
        let p = PlanParams {
            max_iterations: 0,
            ..plan()
        };
        assert_eq!(rejected(p.check()), "max_iterations");
    }

    #[test]
    fn evaluation_needs_a_trial() {
        let p = EvaluationParams {
            trials: 0,
            ..evaluation()
        };
        assert_eq!(rejected(p.check()), "trials");
    }

    #[test]
    fn evaluation_needs_a_step() {
        let p = EvaluationParams {
            horizon: 0,
            ..evaluation()
        };
        assert_eq!(rejected(p.check()), "horizon");
    }

    #[test]
    fn default_horizons() {
        assert_eq!(EvaluationParams::default_horizon(0.95), 180);
        assert_eq!(EvaluationParams::default_horizon(1.0), 1000);
        assert_eq!(EvaluationParams::default_horizon(0.0), 1);
    }

    #[test]
    fn refine_needs_an_episode() {
        let p = RefineParams {
            episodes: 0,
            ..RefineParams::new(1, 10, 0)
        };
        assert_eq!(rejected(p.check()), "episodes");
    }

    #[test]
    fn refine_needs_a_step() {
        assert_eq!(rejected(RefineParams::new(1, 0, 0).check()), "horizon");
    }

    #[test]
    fn refine_threshold_is_in_zero_one() {
        for threshold in [0.0, -0.1, 1.5, f64::NAN] {
            let p = RefineParams {
                threshold,
                ..RefineParams::new(1, 10, 0)
            };
            assert_eq!(rejected(p.check()), "threshold");
        }
        let p = RefineParams {
            threshold: 1.0,
            ..RefineParams::new(1, 10, 0)
        };
        assert!(p.check().is_ok());
    }

    #[test]
    fn refine_needs_a_visit() {
        let p = RefineParams {
            min_visits: 0,
            ..RefineParams::new(1, 10, 0)
        };
        assert_eq!(rejected(p.check()), "min_visits");
    }

    #[test]
    fn refine_needs_room_for_a_new_point() {
        let p = RefineParams {
            max_new_points: 0,
            ..RefineParams::new(1, 10, 0)
        };
        assert_eq!(rejected(p.check()), "max_new_points");
    }
}

//! The point-based baseline (issue 15): Perseus (crate `pbvi`) on a toy
//! model, its greedy policy scored by the same seeded trials as every other
//! controller (`belief_mdp::evaluate`: a trial ends at `declare_goal`, the
//! reset, as Perseus's γ = 1 treatment ends the episode there — see
//! `pbvi::ends_episode`).

use std::time::{Duration, Instant};

use anyhow::Result;
use belief_mdp::{EvaluationParams, evaluate};
use pbvi::PerseusParams;
use scenarios::Toy;
use scenarios::toy::PolicyRow;
use serde::{Deserialize, Serialize};

use crate::toy::PolicyResult;

/// What Perseus reached in its budget.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PerseusSummary {
    /// LB(b₀), the value of its alpha vectors at b₀.
    pub lower: f64,
    /// UB(b₀), the sawtooth upper bound.
    pub upper: f64,
    /// Iterations run.
    pub iterations: usize,
    /// Alpha vectors at the end.
    pub n_alpha: usize,
    /// Why it stopped (`pbvi::StopReason` in words).
    pub stop: String,
    /// The iteration cap it was given.
    pub max_iterations: usize,
    /// The time limit it was given, seconds.
    pub time_limit: f64,
}

impl PerseusSummary {
    /// UB(b₀) − LB(b₀).
    pub fn gap(&self) -> f64 {
        self.upper - self.lower
    }
}

/// Solves `toy` with Perseus within `max_iterations` and `time_limit`
/// seconds (belief set from `belief_steps` random steps, stream `seed`),
/// then scores its policy on `trials` trials of at most `horizon` steps
/// seeded by `trial_seed`. The row is named `perseus`.
pub fn perseus(
    toy: &Toy,
    max_iterations: usize,
    time_limit: f64,
    belief_steps: usize,
    seed: u64,
    (trials, horizon, trial_seed): (usize, usize, u64),
) -> Result<PolicyResult> {
    let t = Instant::now();
    let params = PerseusParams {
        belief_steps,
        seed,
        max_iterations,
        time_limit: Some(Duration::from_secs_f64(time_limit)),
        ..Default::default()
    };
    let (solution, info) = pbvi::solve(toy.pomdp(), &params)?;
    let plan_seconds = t.elapsed().as_secs_f64();
    let last = info.last();
    let policy = solution.policy();
    let eval = evaluate(
        toy.pomdp(),
        || policy.clone(),
        &EvaluationParams {
            trials,
            horizon,
            seed: trial_seed,
        }
        .check()?,
    )?;
    Ok(PolicyResult {
        row: PolicyRow::from_evaluation("perseus", None, &eval, toy),
        support_points: None,
        initial_value: None,
        training_kl: None,
        plan_seconds: Some(plan_seconds),
        perseus: Some(PerseusSummary {
            lower: last.lower,
            upper: last.upper,
            iterations: last.iteration,
            n_alpha: last.n_alpha,
            stop: info.stop.to_string(),
            max_iterations,
            time_limit,
        }),
    })
}

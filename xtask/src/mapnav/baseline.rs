//! The point-based baseline of issue 15 on a map scenario's policy problem:
//! Perseus (crate `pbvi`) on the same model, its greedy policy (argmax α·b)
//! run over the same seeded trials as every other controller. With γ = 1,
//! `at_goal` resets the model and Perseus ends the episode there
//! (`pbvi::ends_episode`), exactly as a trial ends at `at_goal`, so its
//! bounds at b₀ and the achieved mean reward measure the same thing.
//!
//! Perseus runs with four options of `pbvi` that the corridor needs
//! (docs/wean.md, "Why Perseus did not converge"): a trial ends where its
//! node's weighted gap is below 0.1% of gap(b₀) (`trial_cutoff`), each
//! upper-bound trial also backs the lower bound up along its path
//! (`trial_lower_backups`), a trial draws its observations
//! (`TrialRule::Sampled`), and every 5 iterations the beliefs of the lower
//! bound's ε-greedy policy join the set (`expand_every`, `belief_steps`
//! steps). The trials act by the one-step
//! lookahead on the lower bound (`PerseusSolution::lookahead_policy`): the
//! greedy argmax-α policy can put off `at_goal` for ever at γ = 1.

use std::time::{Duration, Instant};

use anyhow::Result;
use belief_filter::BeliefSet;
use pbvi::{PerseusParams, TrialRule};
use scenarios::nav::NavProblem;
use scenarios::navigation::{Baseline, NavEvaluation, TrialParams, run_trials};

/// Iterations between two expansions of the belief set by the lower
/// bound's policy.
pub const EXPAND_EVERY: usize = 5;

/// `PerseusParams::trial_cutoff`: a trial ends where its node's weighted
/// gap falls below this fraction of gap(b₀) (with γ = 1 HSVI's depth rule
/// alone runs every trial to `max_depth`).
pub const TRIAL_CUTOFF: f64 = 1e-3;

/// Solves `nav` with Perseus within the budget of `settings` (belief set:
/// b₀, `belief_steps` random steps from stream `seed`, and `training` when
/// `settings.training_beliefs`), then runs the seeded `trials`. The row is
/// named `perseus`; `planned_value` holds LB(b₀), `upper_bound` UB(b₀) and
/// `note` the iterations, stop and size.
pub fn perseus<P: NavProblem + ?Sized>(
    nav: &P,
    settings: &Baseline,
    training: &BeliefSet,
    seed: u64,
    trials: TrialParams,
) -> Result<NavEvaluation> {
    let start = Instant::now();
    let extra_beliefs = if settings.training_beliefs {
        (0..training.len())
            .map(|j| training.belief(j).to_vec())
            .collect()
    } else {
        Vec::new()
    };
    let params = PerseusParams {
        belief_steps: settings.belief_steps,
        extra_beliefs,
        seed,
        max_iterations: settings.max_iterations,
        time_limit: Some(Duration::from_secs_f64(settings.time_limit)),
        trial_rule: TrialRule::Sampled,
        trial_lower_backups: true,
        expand_every: EXPAND_EVERY,
        expand_steps: settings.belief_steps,
        trial_cutoff: TRIAL_CUTOFF,
        ..Default::default()
    };
    let (solution, info) = pbvi::solve(nav.pomdp(), &params)?;
    let plan_seconds = start.elapsed().as_secs_f64();
    let policy = solution.lookahead_policy(nav.pomdp());
    let runs = run_trials(nav, || policy.clone(), trials)?;
    let mut e = NavEvaluation::new("perseus", None, runs);
    let last = info.last();
    e.planned_value = Some(last.lower);
    e.upper_bound = Some(last.upper);
    e.note = Some(format!(
        "{} iterations ({}), {} alpha vectors, {} belief points, {:.0} s",
        last.iteration, info.stop, last.n_alpha, last.n_beliefs, last.seconds
    ));
    e.seconds = Some((plan_seconds, start.elapsed().as_secs_f64() - plan_seconds));
    Ok(e)
}

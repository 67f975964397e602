//! Runs Perseus on a `.pomdp` file, prints the anytime table, then
//! evaluates the lower bound's policy by seeded trials.
//!
//! `perseus FILE [iterations] [horizon]`; the environment variables
//! `PERSEUS_BELIEF_STEPS`, `PERSEUS_EXPAND_EVERY`, `PERSEUS_EXPAND_STEPS`,
//! `PERSEUS_SAMPLED_TRIALS=1`, `PERSEUS_TRIAL_LOWER=1`, `PERSEUS_CUTOFF`
//! (`trial_cutoff`), `PERSEUS_LOOKAHEAD=1`, `PERSEUS_TIME_LIMIT` (seconds)
//! and `PERSEUS_TRIALS` set the matching parameters.

fn env<T: std::str::FromStr>(name: &str) -> Option<T> {
    std::env::var(name).ok().and_then(|s| s.parse().ok())
}

fn main() {
    let path = std::env::args()
        .nth(1)
        .expect("usage: perseus FILE [iterations] [horizon]");
    let iterations = std::env::args().nth(2).map_or(100, |s| s.parse().unwrap());
    let model = pomdp_model::load(&path).unwrap();
    let defaults = pbvi::PerseusParams::default();
    let params = pbvi::PerseusParams {
        max_iterations: iterations,
        belief_steps: env("PERSEUS_BELIEF_STEPS").unwrap_or(defaults.belief_steps),
        expand_every: env("PERSEUS_EXPAND_EVERY").unwrap_or(0),
        expand_steps: env("PERSEUS_EXPAND_STEPS").unwrap_or(defaults.expand_steps),
        trial_rule: if env::<u8>("PERSEUS_SAMPLED_TRIALS") == Some(1) {
            pbvi::TrialRule::Sampled
        } else {
            pbvi::TrialRule::Largest
        },
        trial_lower_backups: env::<u8>("PERSEUS_TRIAL_LOWER") == Some(1),
        trial_cutoff: env("PERSEUS_CUTOFF").unwrap_or(0.0),
        time_limit: env::<f64>("PERSEUS_TIME_LIMIT").map(std::time::Duration::from_secs_f64),
        ..defaults
    };
    let (solution, info) = pbvi::solve_with_progress(&model, &params, |r| {
        println!(
            "{:>4} {:>8.3}s {:>8} {:>6} {:>6} {:>6} {:>12.5} {:>12.5} {:>10.5}",
            r.iteration,
            r.seconds,
            r.lower_backups + r.upper_backups,
            r.n_alpha,
            r.n_beliefs,
            r.n_upper_points,
            r.lower,
            r.upper,
            r.gap()
        )
    })
    .unwrap();
    println!("stop: {}", info.stop);
    let horizon = std::env::args().nth(3).map_or_else(
        || belief_mdp::EvaluationParams::default_horizon(model.discount()),
        |s| s.parse().unwrap(),
    );
    let eval_params = belief_mdp::EvaluationParams {
        trials: env("PERSEUS_TRIALS").unwrap_or(200),
        horizon,
        seed: 1,
    };
    let checked = eval_params.check().unwrap();
    let eval = if env::<u8>("PERSEUS_LOOKAHEAD") == Some(1) {
        let policy = solution.lookahead_policy(&model);
        belief_mdp::evaluate(&model, || policy.clone(), &checked).unwrap()
    } else {
        let policy = solution.policy();
        belief_mdp::evaluate(&model, || policy.clone(), &checked).unwrap()
    };
    println!(
        "policy: mean reward {:.3} [{:.3}, {:.3}] over {} trials of at most {horizon} steps, {:.2} steps on average",
        eval.mean,
        eval.ci95.0,
        eval.ci95.1,
        eval.trials.len(),
        eval.mean_steps
    );
}

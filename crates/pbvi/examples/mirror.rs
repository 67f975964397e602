//! Runs Perseus on the mirror corridor of the regression test
//! (`tests/common/mirror.rs`) and prints the anytime table; the
//! environment variables of the `perseus` example set the options.

#[path = "../tests/common/mirror.rs"]
mod mirror;

fn env<T: std::str::FromStr>(name: &str) -> Option<T> {
    std::env::var(name).ok().and_then(|s| s.parse().ok())
}

fn main() {
    let iterations = std::env::args().nth(1).map_or(100, |s| s.parse().unwrap());
    let model = mirror::mirror_corridor();
    let defaults = pbvi::PerseusParams::default();
    let fib = pbvi::upper_bounds(&model, &pbvi::BoundsParams::default())
        .unwrap()
        .fib_value(model.initial_belief());
    println!("FIB(b0) {fib:.5}");
    let params = pbvi::PerseusParams {
        max_iterations: iterations,
        belief_steps: env("PERSEUS_BELIEF_STEPS").unwrap_or(defaults.belief_steps),
        expand_every: env("PERSEUS_EXPAND_EVERY").unwrap_or(0),
        trial_rule: if env::<u8>("PERSEUS_SAMPLED_TRIALS") == Some(1) {
            pbvi::TrialRule::Sampled
        } else {
            pbvi::TrialRule::Largest
        },
        trial_lower_backups: env::<u8>("PERSEUS_TRIAL_LOWER") == Some(1),
        trial_cutoff: env("PERSEUS_CUTOFF").unwrap_or(0.0),
        max_depth: env("PERSEUS_MAX_DEPTH").unwrap_or(defaults.max_depth),
        ..defaults
    };
    let (_, info) = pbvi::solve_with_progress(&model, &params, |r| {
        if r.iteration % 10 == 0 {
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
            );
        }
    })
    .unwrap();
    println!("stop: {} after {}", info.stop, info.last().iteration);
}

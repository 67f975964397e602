//! Measures Perseus with dense and with sparse alpha vectors on the same
//! model: seconds in all and in the iterations (after the fast informed
//! bound, the blind policies and the belief set), lower- and upper-bound
//! backups and their rate over the iterations' time, bytes of the lower
//! bound, LB(b₀) and UB(b₀).
//!
//! `storage N [iterations] [belief_steps]` runs the ring of N cells
//! (`tests/common/ring.rs`); `storage FILE.pomdp [iterations]
//! [belief_steps]` a model file. `STORAGE_ONLY=sparse` (or `dense`) runs one
//! storage only (dense vectors of a very large model do not fit).

#[path = "../tests/common/ring.rs"]
mod ring;

use std::time::Instant;

use pbvi::{AlphaStorage, PerseusParams, solve};

fn main() {
    let mut args = std::env::args().skip(1);
    let what = args
        .next()
        .expect("usage: storage N|FILE [iterations] [belief_steps]");
    let iterations = args.next().map_or(10, |s| s.parse().unwrap());
    let belief_steps = args.next().map_or(1000, |s| s.parse().unwrap());
    let model = match what.parse::<usize>() {
        Ok(n) => ring::ring(n),
        Err(_) => pomdp_model::load(&what).unwrap(),
    };
    let only = std::env::var("STORAGE_ONLY").ok();
    println!(
        "{} states, {} actions, {} observations; {iterations} iterations, {belief_steps} belief steps",
        model.n_states(),
        model.n_actions(),
        model.n_observations()
    );
    println!(
        "{:>7} {:>9} {:>9} {:>9} {:>12} {:>6} {:>14} {:>12} {:>12}",
        "storage", "seconds", "iterated", "backups", "backups/s", "#α", "bytes", "LB(b0)", "UB(b0)"
    );
    for (name, storage) in [
        ("dense", AlphaStorage::Dense),
        ("sparse", AlphaStorage::Sparse),
    ] {
        if only.as_deref().is_some_and(|o| o != name) {
            continue;
        }
        let params = PerseusParams {
            max_iterations: iterations,
            belief_steps,
            alpha_storage: storage,
            ..Default::default()
        };
        let start = Instant::now();
        let (solution, info) = solve(&model, &params).unwrap();
        let seconds = start.elapsed().as_secs_f64();
        let last = info.last();
        // The backups' time: the run less the bounds and belief collection
        // before iteration 0.
        let backup_seconds = seconds - info.history[0].seconds;
        println!(
            "{name:>7} {seconds:>9.2} {backup_seconds:>9.2} {:>9} {:>12.1} {:>6} {:>14} {:>12.5} {:>12.5}",
            last.lower_backups + last.upper_backups,
            (last.lower_backups + last.upper_backups) as f64 / backup_seconds,
            last.n_alpha,
            solution.lower.bytes(),
            last.lower,
            last.upper
        );
    }
}

//! Perseus on the people problem's flat form (docs/people.md, "Perseus on
//! the people model"): hidden state = (robot pose, person cell or
//! `found`), 162 × 4,190 = 678,780 product states on thickwean, built
//! sparsely (no |S| × |S| matrix: a transition row holds the person's
//! stencil, at most 13 cells, each split in two where the new pose sees
//! it). Prints the build time, then the anytime table (iteration 0 comes
//! after the fast informed bound, the blind policies and the belief set)
//! until the time budget.
//!
//! `people_flat MAP [seconds] [belief_steps] [--quick] [--absorbing G]`
//! (the settings of `fixtures/people.toml`, or its `[quick]` ones;
//! `--absorbing G` solves `pbvi::absorbing_form` with discount G < 1
//! instead of the γ = 1 model, whose initial lower bound, the blind
//! policies, converges very slowly: docs/people.md).

use std::time::{Duration, Instant};

use pbvi::{PerseusParams, solve_with_progress};
use pomdp_model::{CsrMatrix, Pomdp, Space};
use scenarios::people::{NOT_SEEN, PeopleExperiment, PeopleFinding, SEEN};

fn flat(model: &PeopleFinding) -> Pomdp {
    let layout = model.layout();
    let (n, poses) = (model.n_cells(), layout.nodes().len());
    let width = n + 1;
    let ns = poses * width;
    let index = |pose: usize, c: usize| pose * width + c;
    let missed = model.config().false_negative;
    let mut b0 = vec![0.0; ns];
    for c in 0..n {
        b0[index(layout.start(), c)] = 1.0 / n as f64;
    }
    let reset: Vec<(usize, f64)> = (0..n)
        .map(|c| (index(layout.start(), c), 1.0 / n as f64))
        .collect();
    let mut builder =
        Pomdp::builder(Space::numbered(ns), Space::numbered(4), Space::numbered(2)).discount(1.0);
    let mut rewards = vec![-1.0; ns * 4];
    for pose in 0..poses {
        for a in 0..4 {
            rewards[index(pose, n) * 4 + a] = 0.0;
        }
    }
    for a in 0..4 {
        let mut t = Vec::new();
        for pose in 0..poses {
            let next = layout.next(pose, a);
            for c in 0..n {
                for &(to, q) in model.motion(c) {
                    if layout.sees(next, to as usize) {
                        t.push((index(pose, c), index(next, to as usize), q * missed));
                        t.push((index(pose, c), index(next, n), q * (1.0 - missed)));
                    } else {
                        t.push((index(pose, c), index(next, to as usize), q));
                    }
                }
            }
            for &(s2, p) in &reset {
                t.push((index(pose, n), s2, p));
            }
        }
        // Sum duplicates (several stencil cells move to `found`):
        // `from_triplets` keeps the last of a cell's triplets.
        t.sort_unstable_by_key(|&(s, s2, _)| (s, s2));
        t.dedup_by(|b, a| {
            if (a.0, a.1) == (b.0, b.1) {
                a.2 += b.2;
                true
            } else {
                false
            }
        });
        builder = builder.transition(a, CsrMatrix::from_triplets(ns, ns, t).unwrap());
        let o = (0..ns).map(|s| (s, if s % width == n { SEEN } else { NOT_SEEN }, 1.0));
        builder = builder.observation(a, CsrMatrix::from_triplets(ns, 2, o).unwrap());
    }
    builder.rewards(rewards).initial_belief(b0).build().unwrap()
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let map = args
        .first()
        .expect("usage: people_flat MAP [seconds] [belief_steps] [--quick]");
    let seconds: f64 = args.get(1).map_or(300.0, |s| s.parse().unwrap());
    let belief_steps: usize = args.get(2).map_or(200, |s| s.parse().unwrap());
    let quick = args.iter().any(|a| a == "--quick");
    let absorbing: Option<f64> = args
        .iter()
        .position(|a| a == "--absorbing")
        .map(|i| args[i + 1].parse().unwrap());
    let text = std::fs::read_to_string(
        std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/people.toml"),
    )
    .unwrap();
    let full = PeopleExperiment::from_toml(&text).unwrap();
    let settings = if quick { full.quick() } else { full };
    let start = Instant::now();
    let occupancy = scenarios::maps::read_map(map).unwrap();
    let model = PeopleFinding::new(&occupancy, settings.problem.clone()).unwrap();
    let pomdp = flat(&model);
    let pomdp = match absorbing {
        Some(g) => pbvi::absorbing_form(&pomdp, g).unwrap(),
        None => pomdp,
    };
    let nnz: usize = (0..4).map(|a| pomdp.transition_nnz(a)).sum();
    println!(
        "{} poses x {} (+ episode end if absorbing) = {} states, {} transition entries, discount {}; built in {:.1} s",
        model.layout().nodes().len(),
        model.n_cells() + 1,
        pomdp.n_states(),
        nnz,
        pomdp.discount(),
        start.elapsed().as_secs_f64()
    );
    let params = PerseusParams {
        belief_steps,
        max_iterations: 100_000,
        time_limit: Some(Duration::from_secs_f64(seconds)),
        trial_cutoff: 1e-3,
        max_memory: Some(8 << 30),
        ..Default::default()
    };
    let t = Instant::now();
    let result = solve_with_progress(&pomdp, &params, |r| {
        println!(
            "{:>4} {:>8.1}s {:>8} {:>6} {:>6} {:>12.3} {:>12.3} {:>10.3}",
            r.iteration,
            r.seconds,
            r.lower_backups + r.upper_backups,
            r.n_alpha,
            r.n_beliefs,
            r.lower,
            r.upper,
            r.gap()
        );
    });
    match result {
        Ok((solution, info)) => println!(
            "stop: {} after {} iterations, {:.1} s; lower bound {} sparse, {} bytes",
            info.stop,
            info.last().iteration,
            t.elapsed().as_secs_f64(),
            if solution.lower.is_sparse() {
                ""
            } else {
                "not"
            },
            solution.lower.bytes()
        ),
        Err(e) => println!(
            "Perseus failed after {:.1} s: {e}",
            t.elapsed().as_secs_f64()
        ),
    }
}

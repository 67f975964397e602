//! The Wean corridor's non-convergence (docs/wean.md, "Why Perseus did not
//! converge"), reproduced on a 48-state corridor with the same structure
//! (`tests/common/mirror.rs`): γ = 1, two mirror-image starts, a goal near
//! one of them, an opening that tells them apart.

#[path = "common/mirror.rs"]
mod mirror;

use pbvi::{BoundsParams, PbviError, PerseusParams, TrialRule, solve, upper_bounds};

use mirror::mirror_corridor;

#[test]
fn with_discount_1_trials_end_only_with_the_weighted_cutoff() {
    // HSVI's depth rule gap(b_t) ≤ ε γ^{−t} does not tighten with γ = 1:
    // every trial ran to `max_depth` (200), adding about that many upper
    // points per iteration, deep past any sensible episode. The weighted
    // cutoff ends a trial where γ^t P(path) gap(b_t) < 0.1% of gap(b₀).
    let model = mirror_corridor();
    let fib = upper_bounds(&model, &BoundsParams::default())
        .unwrap()
        .fib_value(model.initial_belief());
    let run = |cutoff| {
        let params = PerseusParams {
            max_iterations: 10,
            trial_cutoff: cutoff,
            ..Default::default()
        };
        *solve(&model, &params).unwrap().1.last()
    };
    let (hsvi, cut) = (run(0.0), run(1e-3));
    eprintln!("FIB {fib}\nno cutoff {hsvi:?}\ncutoff {cut:?}");
    for r in [hsvi, cut] {
        assert!(r.lower <= r.upper && r.upper <= fib + 1e-9, "{r:?}");
    }
    assert!(hsvi.n_upper_points > 10 * 150, "{hsvi:?}");
    assert!(cut.n_upper_points < 10 * 15, "{cut:?}");
}

#[test]
fn sampled_trials_keep_moving_the_upper_bound_where_the_largest_gap_rule_stalls() {
    // The largest-gap rule is deterministic: with the lower bound still
    // loose every trial follows the same path, so the sawtooth improves on
    // that path only (a point helps a belief only when the belief's support
    // holds the point's, and the successors of other observations have
    // other supports) and UB(b₀) stalls a few units under the fast informed
    // bound. Drawing the observation spreads the trials. The thresholds
    // were set after measuring (`cargo run --release -p pbvi --example
    // mirror`): Largest 51.427 from iteration 60 on; Sampled with the
    // lower-bound options 50.69 and LB 14.3 at iteration 40.
    let model = mirror_corridor();
    let largest = PerseusParams {
        max_iterations: 60,
        trial_cutoff: 1e-3,
        ..Default::default()
    };
    let sampled = PerseusParams {
        max_iterations: 40,
        trial_cutoff: 1e-4,
        trial_rule: TrialRule::Sampled,
        trial_lower_backups: true,
        expand_every: 5,
        ..Default::default()
    };
    let l = *solve(&model, &largest).unwrap().1.last();
    let s = *solve(&model, &sampled).unwrap().1.last();
    eprintln!("largest {l:?}\nsampled {s:?}");
    assert!(l.lower <= l.upper && s.lower <= s.upper);
    assert!(s.upper < l.upper - 0.5, "largest {l:?} sampled {s:?}");
    assert!(s.lower > 10.0 && s.gap() < 40.0, "{s:?}");
}

#[test]
fn a_bad_trial_cutoff_is_named() {
    for cutoff in [-1.0, f64::NAN, f64::INFINITY] {
        let params = PerseusParams {
            trial_cutoff: cutoff,
            ..Default::default()
        };
        match solve(&mirror_corridor(), &params) {
            Err(PbviError::InvalidParameter { name, .. }) => assert_eq!(name, "trial_cutoff"),
            other => panic!("expected InvalidParameter, got {:?}", other.map(|_| ())),
        }
    }
}

/// Episodes of a belief-driven controller on the mirror corridor, filtered
/// exactly: `at_goal` once P(goal cell) ≥ 0.8, else the move toward the
/// goal from the most likely state (the maximum-likelihood heuristic), a
/// random move with probability 0.2; at most 60 steps each.
fn ml_episodes(model: &pomdp_model::Pomdp, episodes: usize, seed: u64) -> Vec<Vec<Vec<f64>>> {
    use belief_filter::{GenerativeModel, filter};
    use rand::{Rng, SeedableRng};
    let n = mirror::N;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut out = Vec::new();
    for _ in 0..episodes {
        let ((), mut state) = model.sample_initial(&mut rng);
        let mut belief = model.initial_belief().to_vec();
        let mut path = Vec::new();
        for _ in 0..60 {
            path.push(belief.clone());
            let at_goal: f64 = (0..2).map(|h| belief[h * n + mirror::GOAL]).sum();
            let action = if at_goal >= 0.8 {
                2
            } else if rng.random::<f64>() < 0.2 {
                rng.random_range(0..2)
            } else {
                let s = (0..belief.len())
                    .max_by(|&a, &b| belief[a].total_cmp(&belief[b]).then(b.cmp(&a)))
                    .unwrap();
                let (h, i) = (s / n, s % n);
                let east = i < mirror::GOAL;
                usize::from((h == 0) != east)
            };
            if action == 2 {
                break;
            }
            let outcome = model.step(&(), state, action, &mut rng);
            belief = filter::step(model, &(), &belief, action, outcome.observation)
                .unwrap()
                .1;
            state = outcome.hidden;
        }
        out.push(path);
    }
    out
}

#[test]
fn episodes_of_a_good_controller_raise_both_bounds_at_b0_before_iteration_1() {
    // The blind policies give LB(b₀) = −100 + ... (declare at once, or move
    // for ever); reverse passes along the heuristic's episodes carry its
    // values back to b₀ at once, and as upper points they lower the
    // sawtooth at b₀ below the fast informed bound.
    let model = mirror_corridor();
    let fib = upper_bounds(&model, &BoundsParams::default())
        .unwrap()
        .fib_value(model.initial_belief());
    let bounds = upper_bounds(&model, &BoundsParams::default()).unwrap();
    let run = |trajectories, upper| {
        let params = PerseusParams {
            max_iterations: 1,
            belief_steps: 100,
            trajectories,
            trajectory_upper: upper,
            trial_cutoff: 1e-3,
            ..Default::default()
        };
        let (solution, info) = solve(&model, &params).unwrap();
        // Every vector is a plan's value, so at most the fully observed
        // MDP's at every state, the states the episodes never reach
        // (the other heading) included.
        for s in 0..model.n_states() {
            let mut corner = vec![0.0; model.n_states()];
            corner[s] = 1.0;
            let (lb, mdp) = (solution.lower_bound(&corner), bounds.mdp_value(&corner));
            assert!(lb <= mdp + 1e-9, "state {s}: LB {lb} > MDP {mdp}");
        }
        info.history[0]
    };
    let blind = run(Vec::new(), true);
    let lower_only = run(ml_episodes(&model, 40, 5), false);
    let both = run(ml_episodes(&model, 40, 5), true);
    eprintln!("FIB {fib}\nblind {blind:?}\nlower only {lower_only:?}\nboth {both:?}");
    assert!(lower_only.lower > blind.lower + 10.0, "{lower_only:?}");
    assert_eq!(lower_only.upper, blind.upper);
    assert_eq!(both.lower, lower_only.lower);
    assert!(
        both.upper < fib - 1.0 && both.lower <= both.upper,
        "{both:?}"
    );
}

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

//! Perseus on Tiger and the shared benchmark models, determinism across
//! thread counts, and the episodic (γ = 1) treatment.

mod common;

use belief_filter::Controller;
use pbvi::{BoundsParams, PerseusParams, StopReason, solve, upper_bounds};
use pomdp_model::{CsrMatrix, Pomdp, Space};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use common::{shared_model, tiger};

/// The optimal value of Tiger at b₀ = (0.5, 0.5) with γ = 0.95, as
/// published with the model (Cassandra's pomdp-solve examples; SARSOP and
/// Perseus report the same).
const TIGER_VALUE: f64 = 19.37;

#[test]
fn tiger_bounds_bracket_the_optimal_value_and_the_gap_closes_below_0_01() {
    let model = tiger();
    let params = PerseusParams {
        max_iterations: 2000,
        target_gap: Some(0.01),
        ..Default::default()
    };
    let (solution, info) = solve(&model, &params).unwrap();
    let last = info.last();
    assert_eq!(info.stop, StopReason::GapReached, "{last:?}");
    assert!(last.gap() <= 0.01 && last.gap() >= 0.0, "{last:?}");
    // 19.37 is rounded to 0.005.
    assert!(last.lower <= TIGER_VALUE + 0.005, "{last:?}");
    assert!(last.upper >= TIGER_VALUE - 0.005, "{last:?}");
    // The bounds of the solution are those of the history.
    let b0 = model.initial_belief();
    assert_eq!(solution.lower_bound(b0), last.lower);
    assert_eq!(solution.upper_bound(b0), last.upper);
    // Along the way the lower bound never falls and the upper never rises.
    for w in info.history.windows(2) {
        assert!(
            w[1].lower >= w[0].lower && w[1].upper <= w[0].upper,
            "{w:?}"
        );
    }
    // The policy listens at b₀ and opens the far door once sure.
    let mut policy = solution.policy();
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    assert_eq!(policy.act(&(), b0, &mut rng), 0);
    assert_eq!(policy.act(&(), &[0.01, 0.99], &mut rng), 1);
    assert_eq!(policy.act(&(), &[0.99, 0.01], &mut rng), 2);
}

/// Published lower bounds at b₀ of the classic benchmarks, as given in
/// issue 15 of this project ("published Perseus/PBVI values"). We have not
/// been able to check the originating table here; our own bounds (which
/// close to within the gaps printed on failure) agree with them.
const PUBLISHED: [(&str, f64); 4] = [
    ("shuttle.95.POMDP", 32.89),
    ("4x3.95.POMDP", 1.89),
    ("cheese.95.POMDP", 3.49),
    ("network.POMDP", 293.0),
];

#[test]
fn benchmark_lower_bounds_reach_the_published_values_within_2_percent() {
    let params = PerseusParams {
        max_iterations: 300,
        ..Default::default()
    };
    for (name, published) in PUBLISHED {
        let Some(model) = shared_model(name) else {
            continue;
        };
        let (_, info) = solve(&model, &params).unwrap();
        let last = info.last();
        eprintln!(
            "{name}: LB {} UB {} gap {}",
            last.lower,
            last.upper,
            last.gap()
        );
        assert!(last.lower <= last.upper, "{name}: {last:?}");
        assert!(
            (last.lower - published).abs() <= 0.02 * published.abs(),
            "{name}: lower bound {} vs published {published} ({last:?})",
            last.lower
        );
    }
}

#[test]
fn hallway_bounds_stay_ordered_and_tighten() {
    let Some(model) = shared_model("Hallway.pomdp") else {
        return;
    };
    let params = PerseusParams {
        max_iterations: 15,
        belief_steps: 500,
        ..Default::default()
    };
    let (_, info) = solve(&model, &params).unwrap();
    let (first, last) = (info.history[0], *info.last());
    let fib = upper_bounds(&model, &BoundsParams::default())
        .unwrap()
        .fib_value(model.initial_belief());
    assert_eq!(first.upper, fib);
    assert!(
        last.lower > first.lower && last.upper < first.upper,
        "{first:?} {last:?}"
    );
    assert!(last.lower <= last.upper);
}

#[test]
fn results_are_bit_identical_with_one_and_two_threads() {
    let model = shared_model("4x3.95.POMDP").unwrap_or_else(tiger);
    let params = PerseusParams {
        max_iterations: 40,
        batch: 4,
        ..Default::default()
    };
    let run = |threads| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| solve(&model, &params).unwrap())
    };
    let (s1, i1) = run(1);
    let (s2, i2) = run(2);
    assert_eq!(s1, s2);
    let strip = |i: &pbvi::PerseusInfo| {
        i.history
            .iter()
            .map(|r| {
                (
                    r.lower_backups,
                    r.upper_backups,
                    r.n_alpha,
                    r.lower,
                    r.upper,
                )
            })
            .collect::<Vec<_>>()
    };
    assert_eq!(strip(&i1), strip(&i2));
}

/// A three-state corridor with γ = 1: the agent starts at 0 or 2 (not
/// knowing which), "step" moves it toward the middle at cost 1 and "stop"
/// ends the episode with +10 in the middle and −10 elsewhere; it observes
/// only whether it is in the middle.
fn corridor() -> Pomdp {
    let step = CsrMatrix::from_triplets(3, 3, [(0, 1, 1.0), (1, 1, 1.0), (2, 1, 1.0)]).unwrap();
    let stop = CsrMatrix::from_triplets(
        3,
        3,
        [
            (0, 0, 0.5),
            (0, 2, 0.5),
            (1, 0, 0.5),
            (1, 2, 0.5),
            (2, 0, 0.5),
            (2, 2, 0.5),
        ],
    )
    .unwrap();
    let seen = CsrMatrix::from_triplets(3, 2, [(0, 0, 1.0), (1, 1, 1.0), (2, 0, 1.0)]).unwrap();
    Pomdp::builder(Space::numbered(3), Space::numbered(2), Space::numbered(2))
        .discount(1.0)
        .transition(0, step)
        .transition(1, stop)
        .observation(0, seen.clone())
        .observation(1, seen)
        .rewards(vec![-1.0, -10.0, -1.0, 10.0, -1.0, -10.0])
        .initial_belief(vec![0.5, 0.0, 0.5])
        .build()
        .unwrap()
}

#[test]
fn undiscounted_episodes_end_at_a_reset() {
    // One step (−1) then stop (+10): 9, which both bounds must find.
    let model = corridor();
    assert!(pbvi::ends_episode(&model, 1, 1) && !pbvi::ends_episode(&model, 1, 0));
    let (solution, info) = solve(
        &model,
        &PerseusParams {
            max_iterations: 50,
            target_gap: Some(1e-9),
            belief_steps: 50,
            ..Default::default()
        },
    )
    .unwrap();
    let last = info.last();
    assert_eq!(info.stop, StopReason::GapReached, "{last:?}");
    assert!(
        (last.lower - 9.0).abs() < 1e-9 && (last.upper - 9.0).abs() < 1e-6,
        "{last:?}"
    );
    let mut policy = solution.policy();
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    assert_eq!(policy.act(&(), model.initial_belief(), &mut rng), 0);
    assert_eq!(policy.act(&(), &[0.0, 1.0, 0.0], &mut rng), 1);
}

#[test]
fn bad_parameters_are_named() {
    let err = solve(
        &tiger(),
        &PerseusParams {
            batch: 0,
            ..Default::default()
        },
    )
    .unwrap_err();
    assert!(matches!(
        err,
        pbvi::PbviError::InvalidParameter { name: "batch", .. }
    ));
}

#[test]
fn the_absorbing_form_values_the_episode_like_the_undiscounted_model() {
    let episodic = corridor();
    let absorbing = pbvi::absorbing_form(&episodic, 0.999_999).unwrap();
    assert_eq!(absorbing.n_states(), 4);
    assert_eq!(absorbing.n_observations(), 3);
    assert!(!(0..4).any(|s| (0..2).any(|a| absorbing.resets(s, a))));
    // Through the text format and back, as another solver would read it.
    let text = pomdp_model::format::to_pomdp_string(&absorbing).unwrap();
    assert!(text.contains("discount: 0.999999"), "{text}");
    let reread = pomdp_model::format::read_pomdp_str(&text).unwrap();
    let params = PerseusParams {
        max_iterations: 200,
        target_gap: Some(1e-6),
        belief_steps: 50,
        ..Default::default()
    };
    let (_, info) = solve(&reread, &params).unwrap();
    // −1 + γ′·10 against the episodic 9.
    let expected = -1.0 + 0.999_999 * 10.0;
    let last = info.last();
    assert!(
        last.lower <= expected + 1e-9 && last.upper >= expected - 1e-9,
        "{last:?}"
    );
    assert!((last.lower - 9.0).abs() < 1e-4, "{last:?}");
    assert!(matches!(
        pbvi::absorbing_form(&episodic, 1.0),
        Err(pbvi::PbviError::InvalidParameter {
            name: "discount",
            ..
        })
    ));
}

#[test]
fn extra_beliefs_join_the_set_and_bad_ones_are_refused_by_name() {
    let model = tiger();
    let params = PerseusParams {
        max_iterations: 3,
        belief_steps: 0,
        extra_beliefs: vec![vec![0.85, 0.15], vec![0.15, 0.85]],
        ..Default::default()
    };
    let (_, info) = solve(&model, &params).unwrap();
    // b₀ and the two extra beliefs (the upper-bound trials may add more).
    assert!(info.history[0].n_beliefs >= 3, "{:?}", info.history[0]);
    for bad in [vec![0.5], vec![0.7, 0.7], vec![f64::NAN, 1.0]] {
        let params = PerseusParams {
            extra_beliefs: vec![bad.clone()],
            ..Default::default()
        };
        match solve(&model, &params) {
            Err(pbvi::PbviError::InvalidParameter { name, .. }) => {
                assert_eq!(name, "extra_beliefs", "{bad:?}")
            }
            other => panic!(
                "{bad:?}: expected InvalidParameter, got {:?}",
                other.map(|_| ())
            ),
        }
    }
}

//! The builder (Table 2 steps 2-3, eq. 36) and acting on the fitted values.

mod common;

use common::Walk;
use fvi::{
    ActionModel, Averager, BuildParams, ContinuousMdp, FviError, GridAverager, KnnAverager,
    KnnWeighting, StopReason, TabularMdp, ViParams, build_tabular, build_tabular_observed,
    build_tabular_part, lookahead, nearest_action, value_iteration,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn random_points(seed: u64, n: usize) -> Vec<Vec<f64>> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n)
        .map(|_| vec![rng.random::<f64>(), rng.random::<f64>()])
        .collect()
}

fn averagers() -> Vec<Box<dyn Averager>> {
    vec![
        Box::new(GridAverager::cells(&[0.0, 0.0], &[1.0, 1.0], &[7, 9]).unwrap()),
        Box::new(GridAverager::multilinear(&[0.0, 0.0], &[1.0, 1.0], &[6, 5]).unwrap()),
        Box::new(KnnAverager::nearest_neighbour(&random_points(1, 80)).unwrap()),
        Box::new(
            KnnAverager::new(&random_points(2, 80), 4, KnnWeighting::InverseDistance).unwrap(),
        ),
    ]
}

fn row_total(mdp: &TabularMdp, i: usize, a: usize) -> f64 {
    mdp.transitions(i, a).map(|e| e.1).sum::<f64>() + mdp.terminal_probability(i, a)
}

#[test]
fn built_rows_are_distributions_with_merged_columns() {
    let walk = Walk { fail_above: None };
    for avg in averagers() {
        let mdp = build_tabular(&walk, avg.as_ref(), &BuildParams::default()).unwrap();
        assert_eq!(mdp.n_states(), avg.n_points());
        assert_eq!(mdp.n_actions(), 4);
        for i in 0..mdp.n_states() {
            for a in 0..4 {
                assert!((row_total(&mdp, i, a) - 1.0).abs() < 1e-9);
                let cols: Vec<usize> = mdp.transitions(i, a).map(|e| e.0).collect();
                assert!(
                    cols.windows(2).all(|w| w[0] < w[1]),
                    "columns not merged: {cols:?}"
                );
                assert!(mdp.transitions(i, a).all(|(_, p)| p > 0.0));
            }
        }
    }
}

#[test]
fn built_rows_follow_equation_36() {
    // Each entry is Σ_k p_k w_j(x'_k), computed here directly.
    let walk = Walk { fail_above: None };
    let avg = KnnAverager::new(&random_points(5, 30), 3, KnnWeighting::Uniform).unwrap();
    let mdp = build_tabular(&walk, &avg, &BuildParams::default()).unwrap();
    let mut w = Vec::new();
    for i in 0..avg.n_points() {
        for a in 0..4 {
            let model = walk.action_model(avg.point(i), a).unwrap();
            let mut dense = vec![0.0; avg.n_points()];
            for (p, next) in &model.successors {
                avg.weights(next, &mut w);
                for &(j, wj) in &w {
                    dense[j] += p * wj;
                }
            }
            let mut built = vec![0.0; avg.n_points()];
            for (j, p) in mdp.transitions(i, a) {
                built[j] = p;
            }
            for j in 0..avg.n_points() {
                assert!((dense[j] - built[j]).abs() < 1e-15);
            }
            assert_eq!(mdp.reward(i, a), model.reward);
        }
    }
}

#[test]
fn the_build_does_not_depend_on_the_thread_count() {
    let walk = Walk { fail_above: None };
    let avg = KnnAverager::new(&random_points(9, 500), 3, KnnWeighting::InverseDistance).unwrap();
    let build = |threads| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| build_tabular(&walk, &avg, &BuildParams::default()).unwrap())
    };
    let (a, b) = (build(1), build(2));
    let seen = std::sync::Mutex::new(Vec::new());
    let c = build_tabular_observed(&walk, &avg, &BuildParams::default(), &|done| {
        seen.lock().unwrap().push(done)
    })
    .unwrap();
    let mut seen = seen.into_inner().unwrap();
    seen.sort_unstable();
    assert_eq!(seen, (1..=avg.n_points()).collect::<Vec<_>>());
    assert_eq!(a, c);
    assert_eq!(a.nnz(), b.nnz());
    for i in 0..a.n_states() {
        for act in 0..4 {
            let ra: Vec<(usize, u64)> = a
                .transitions(i, act)
                .map(|(j, p)| (j, p.to_bits()))
                .collect();
            let rb: Vec<(usize, u64)> = b
                .transitions(i, act)
                .map(|(j, p)| (j, p.to_bits()))
                .collect();
            assert_eq!(ra, rb);
        }
    }
}

#[test]
fn model_errors_name_the_lowest_failing_point_and_action() {
    let walk = Walk {
        fail_above: Some(0.5),
    };
    let avg = GridAverager::multilinear(&[0.0, 0.0], &[1.0, 1.0], &[5, 3]).unwrap();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    let err = pool.install(|| build_tabular(&walk, &avg, &BuildParams::default()).unwrap_err());
    // Nodes with x > 0.5 start at row 3 of 5 (x = 0.75): first index 3 * 3 = 9.
    match &err {
        FviError::Model {
            point,
            action,
            source,
        } => {
            assert_eq!((*point, *action), (9, 2));
            assert_eq!(source.to_string(), "walk model refused the point");
        }
        other => panic!("unexpected {other:?}"),
    }
    assert!(err.to_string().contains("support point 9, action 2"));
}

/// A continuous MDP returning a fixed (possibly broken) action model.
struct Fixed(ActionModel, usize);

impl ContinuousMdp for Fixed {
    type Error = std::convert::Infallible;
    fn dim(&self) -> usize {
        self.1
    }
    fn n_actions(&self) -> usize {
        1
    }
    fn action_model(&self, _: &[f64], _: usize) -> Result<ActionModel, Self::Error> {
        Ok(self.0.clone())
    }
}

#[test]
fn invalid_action_models_are_errors() {
    let avg = KnnAverager::nearest_neighbour(&[vec![0.0], vec![1.0]]).unwrap();
    let model = |reward, successors: Vec<(f64, Vec<f64>)>, t| ActionModel {
        reward,
        successors,
        terminal_probability: t,
    };
    let cases = [
        model(f64::NAN, vec![], 1.0),
        model(0.0, vec![(0.5, vec![0.0])], 0.0),
        model(0.0, vec![(-0.5, vec![0.0]), (1.5, vec![1.0])], 0.0),
        model(0.0, vec![(1.0, vec![0.0, 1.0])], 0.0),
        model(0.0, vec![(1.0, vec![f64::NAN])], 0.0),
        model(0.0, vec![], f64::NAN),
    ];
    for case in cases {
        let err =
            build_tabular(&Fixed(case.clone(), 1), &avg, &BuildParams::default()).unwrap_err();
        assert!(
            matches!(
                err,
                FviError::InvalidTransition { .. }
                    | FviError::DimensionMismatch { .. }
                    | FviError::NonFiniteCoordinate { .. }
            ),
            "{case:?} gave {err:?}"
        );
        assert!(err.to_string().contains("support point 0"), "{err}");
    }
    let ok = model(0.0, vec![(0.5, vec![0.2]), (0.5, vec![0.9])], 0.0);
    assert!(matches!(
        build_tabular(&Fixed(ok.clone(), 2), &avg, &BuildParams::default()),
        Err(FviError::MdpDimension {
            mdp: 2,
            averager: 1
        })
    ));
    let loose = model(0.0, vec![(0.5, vec![0.2]), (0.4999, vec![0.9])], 0.0);
    assert!(build_tabular(&Fixed(loose.clone(), 1), &avg, &BuildParams::default()).is_err());
    let built = build_tabular(&Fixed(loose, 1), &avg, &BuildParams { tolerance: 1e-3 }).unwrap();
    assert!((row_total(&built, 0, 0) - 0.9999).abs() < 1e-12);
    assert!(matches!(
        build_tabular(&Fixed(ok, 1), &avg, &BuildParams { tolerance: -1.0 }),
        Err(FviError::InvalidParameter { .. })
    ));
}

#[test]
fn lookahead_at_support_points_matches_the_tabular_q_values() {
    let walk = Walk { fail_above: None };
    let avg = GridAverager::multilinear(&[0.0, 0.0], &[1.0, 1.0], &[11, 11]).unwrap();
    let mdp = build_tabular(&walk, &avg, &BuildParams::default()).unwrap();
    let sol = value_iteration(&mdp, &ViParams::new(1.0).tolerance(1e-10)).unwrap();
    assert_eq!(sol.info.stop, StopReason::Converged);
    let q = mdp.q_values(1.0, &sol.values).unwrap();
    let greedy = mdp.greedy_actions(1.0, &sol.values).unwrap();
    for i in 0..avg.n_points() {
        let look = lookahead(&walk, &avg, &sol.values, 1.0, avg.point(i)).unwrap();
        for a in 0..4 {
            assert!((look.q_values[a] - q[i * 4 + a]).abs() < 1e-9);
        }
        assert!((look.q_values[look.action] - sol.values[i]).abs() < 1e-9);
        assert_eq!(
            nearest_action(&avg, &greedy, avg.point(i)).unwrap(),
            greedy[i]
        );
    }
    // Far from the goal corner the greedy choice heads towards it (+x or +y).
    let look = lookahead(&walk, &avg, &sol.values, 1.0, &[0.13, 0.42]).unwrap();
    assert!(look.action == 0 || look.action == 2, "{look:?}");
    assert_eq!(
        nearest_action(&avg, &greedy, &[0.13, 0.42]).unwrap(),
        greedy[avg.nearest_point(&[0.13, 0.42])]
    );
}

#[test]
fn lookahead_ties_go_to_the_lowest_action() {
    let avg = KnnAverager::nearest_neighbour(&[vec![0.0], vec![1.0]]).unwrap();
    let same = ActionModel {
        reward: 1.0,
        successors: vec![(1.0, vec![0.7])],
        terminal_probability: 0.0,
    };
    struct Two(ActionModel);
    impl ContinuousMdp for Two {
        type Error = std::convert::Infallible;
        fn dim(&self) -> usize {
            1
        }
        fn n_actions(&self) -> usize {
            3
        }
        fn action_model(&self, _: &[f64], _: usize) -> Result<ActionModel, Self::Error> {
            Ok(self.0.clone())
        }
    }
    let look = lookahead(&Two(same), &avg, &[0.0, 2.0], 0.5, &[0.3]).unwrap();
    assert_eq!(look.action, 0);
    assert_eq!(look.q_values, vec![2.0; 3]);
}

#[test]
fn lookahead_input_errors() {
    let walk = Walk {
        fail_above: Some(0.5),
    };
    let avg = GridAverager::cells(&[0.0, 0.0], &[1.0, 1.0], &[2, 2]).unwrap();
    let v = vec![0.0; 4];
    assert!(matches!(
        lookahead(&walk, &avg, &v, 1.0, &[0.2]),
        Err(FviError::DimensionMismatch { .. })
    ));
    assert!(matches!(
        lookahead(&walk, &avg, &v, 1.0, &[0.2, f64::NAN]),
        Err(FviError::NonFiniteCoordinate { .. })
    ));
    assert!(matches!(
        lookahead(&walk, &avg, &v[..3], 1.0, &[0.2, 0.2]),
        Err(FviError::SizeMismatch { .. })
    ));
    assert!(matches!(
        lookahead(&walk, &avg, &v, -0.1, &[0.2, 0.2]),
        Err(FviError::Discount(_))
    ));
    assert!(matches!(
        lookahead(&walk, &avg, &v, 1.0, &[0.7, 0.2]),
        Err(FviError::LookaheadModel { action: 2, .. })
    ));
    assert!(matches!(
        nearest_action(&avg, &[0, 1], &[0.2, 0.2]),
        Err(FviError::SizeMismatch { .. })
    ));
}

#[test]
fn parts_joined_in_order_give_the_whole_build_bit_for_bit() {
    let walk = Walk { fail_above: None };
    for avg in averagers() {
        let whole = build_tabular(&walk, avg.as_ref(), &BuildParams::default()).unwrap();
        let n = avg.n_points();
        // Cuts of one, two and four parts, one of them empty.
        for cuts in [vec![0, n], vec![0, n / 3, n], vec![0, 0, 5, n / 2, n]] {
            let parts: Vec<_> = cuts
                .windows(2)
                .map(|w| {
                    build_tabular_part(
                        &walk,
                        avg.as_ref(),
                        &BuildParams::default(),
                        w[0]..w[1],
                        &|_| {},
                    )
                    .unwrap()
                })
                .collect();
            let joined = TabularMdp::from_parts(n, 4, parts).unwrap();
            assert_eq!(joined.nnz(), whole.nnz(), "cuts {cuts:?}");
            for i in 0..n {
                for a in 0..4 {
                    let bits = |m: &TabularMdp| {
                        let row: Vec<(usize, u64)> =
                            m.transitions(i, a).map(|(j, p)| (j, p.to_bits())).collect();
                        (
                            m.reward(i, a).to_bits(),
                            m.terminal_probability(i, a).to_bits(),
                            row,
                        )
                    };
                    assert_eq!(bits(&joined), bits(&whole), "cuts {cuts:?}, row ({i}, {a})");
                }
            }
        }
    }
}

#[test]
fn parts_that_do_not_cover_the_points_in_order_are_refused() {
    let walk = Walk { fail_above: None };
    let avg = KnnAverager::nearest_neighbour(&random_points(3, 20)).unwrap();
    let part = |r: std::ops::Range<usize>| {
        build_tabular_part(&walk, &avg, &BuildParams::default(), r, &|_| {}).unwrap()
    };
    let gap = TabularMdp::from_parts(20, 4, vec![part(0..5), part(6..20)]);
    assert!(matches!(
        gap,
        Err(FviError::SizeMismatch {
            expected: 5,
            found: 6,
            ..
        })
    ));
    let short = TabularMdp::from_parts(20, 4, vec![part(0..19)]);
    assert!(matches!(
        short,
        Err(FviError::SizeMismatch {
            expected: 20,
            found: 19,
            ..
        })
    ));
    let mut damaged = part(0..20);
    damaged.probabilities.pop();
    assert!(matches!(
        TabularMdp::from_parts(20, 4, vec![damaged]),
        Err(FviError::SizeMismatch { .. })
    ));
    let mut out_of_range = part(0..20);
    out_of_range.columns[0] = 20;
    assert!(matches!(
        TabularMdp::from_parts(20, 4, vec![out_of_range]),
        Err(FviError::InvalidTransition { .. })
    ));
    let past = build_tabular_part(&walk, &avg, &BuildParams::default(), 15..21, &|_| {});
    assert!(matches!(
        past,
        Err(FviError::SizeMismatch {
            expected: 20,
            found: 21,
            ..
        })
    ));
}

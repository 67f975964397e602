//! Degenerate inputs (issue 16): one state, one action, all-zero rewards,
//! γ = 1 without terminal outcomes, a single or repeated support point.
//! Each gives a result or a clear error, never NaN or a hang.

use fvi::{
    Averager, KnnAverager, KnnWeighting, StopReason, TabularMdp, TabularRow, ViParams,
    value_iteration,
};

fn row(reward: f64, transitions: Vec<(usize, f64)>, terminal: f64) -> TabularRow {
    TabularRow {
        reward,
        transitions,
        terminal_probability: terminal,
    }
}

#[test]
fn one_state_one_action_zero_reward_undiscounted_converges_to_zero() {
    // A self-loop forever at reward 0: V = 0 at once, whatever γ.
    for gamma in [0.0, 0.5, 1.0] {
        let mdp = TabularMdp::new(1, 1, vec![row(0.0, vec![(0, 1.0)], 0.0)]).unwrap();
        let sol = value_iteration(&mdp, &ViParams::new(gamma)).unwrap();
        assert_eq!(sol.info.stop, StopReason::Converged, "γ = {gamma}");
        assert_eq!(sol.values, vec![0.0]);
    }
}

#[test]
fn one_state_paying_forever_is_bounded_below_1_and_unbounded_at_1() {
    let mdp = TabularMdp::new(1, 1, vec![row(1.0, vec![(0, 1.0)], 0.0)]).unwrap();
    let sol = value_iteration(&mdp, &ViParams::new(0.9).tolerance(1e-10)).unwrap();
    assert_eq!(sol.info.stop, StopReason::Converged);
    assert!((sol.values[0] - 10.0).abs() < 1e-8, "{:?}", sol.values);
    // γ = 1: certified divergence long before the (huge) iteration cap.
    let sol = value_iteration(&mdp, &ViParams::new(1.0).max_iterations(usize::MAX)).unwrap();
    assert!(
        matches!(sol.info.stop, StopReason::Unbounded { .. }),
        "{:?}",
        sol.info
    );
    assert!(sol.info.iterations < 1000);
}

#[test]
fn all_zero_rewards_without_terminals_give_zero_values() {
    // Three states in a cycle, two actions, no terminal: V = 0 for γ = 1.
    let rows = (0..3)
        .flat_map(|s| {
            [
                row(0.0, vec![((s + 1) % 3, 1.0)], 0.0),
                row(0.0, vec![(s, 0.5), ((s + 2) % 3, 0.5)], 0.0),
            ]
        })
        .collect();
    let mdp = TabularMdp::new(3, 2, rows).unwrap();
    let sol = value_iteration(&mdp, &ViParams::new(1.0)).unwrap();
    assert_eq!(sol.info.stop, StopReason::Converged);
    assert_eq!(sol.values, vec![0.0; 3]);
}

#[test]
fn a_single_and_repeated_support_points_average_without_nan() {
    // One point: every query gets weight 1 on it.
    let one = KnnAverager::new(&[vec![0.5, 0.5]], 1, KnnWeighting::InverseDistance).unwrap();
    let mut w = Vec::new();
    one.weights(&[3.0, -1.0], &mut w);
    assert_eq!(w, vec![(0, 1.0)]);
    // Identical points, queried at the point and away from it.
    let same = vec![vec![0.25, 0.75]; 4];
    for weighting in [KnnWeighting::Uniform, KnnWeighting::InverseDistance] {
        let knn = KnnAverager::new(&same, 3, weighting).unwrap();
        for q in [[0.25, 0.75], [1.0, 0.0]] {
            knn.weights(&q, &mut w);
            let total: f64 = w.iter().map(|(_, x)| x).sum();
            assert!(w.iter().all(|(_, x)| x.is_finite() && *x >= 0.0), "{w:?}");
            assert!((total - 1.0).abs() < 1e-12, "{w:?}");
            assert!(knn.interpolate(&q, &[1.0, 2.0, 3.0, 4.0]).is_finite());
        }
    }
    // k above the number of points is an error, not a panic.
    assert!(KnnAverager::new(&same, 5, KnnWeighting::Uniform).is_err());
}

//! Averager invariants (non-negative weights summing to one, max-norm
//! non-expansion), kd-tree against brute force, and input errors.

use fvi::{Averager, FviError, GridAverager, GridMode, KdTree, KnnAverager, KnnWeighting};
use proptest::prelude::*;

fn brute_force_knn(points: &[Vec<f64>], x: &[f64], k: usize) -> Vec<(usize, f64)> {
    let mut all: Vec<(usize, f64)> = points
        .iter()
        .enumerate()
        .map(|(i, p)| {
            (
                i,
                p.iter().zip(x).map(|(a, b)| (a - b) * (a - b)).sum::<f64>(),
            )
        })
        .collect();
    all.sort_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
    all.truncate(k);
    all
}

/// Checks the averager axioms at `x` for two value vectors.
fn check_averager(
    avg: &dyn Averager,
    x: &[f64],
    v: &[f64],
    v2: &[f64],
) -> Result<(), TestCaseError> {
    let mut w = Vec::new();
    avg.try_weights(x, &mut w).unwrap();
    prop_assert!(!w.is_empty());
    for &(i, wi) in &w {
        prop_assert!(i < avg.n_points());
        prop_assert!(wi >= 0.0, "negative weight {wi}");
    }
    let total: f64 = w.iter().map(|e| e.1).sum();
    prop_assert!((total - 1.0).abs() < 1e-12, "weights sum to {total}");
    let a = avg.interpolate(x, v);
    let b = avg.interpolate(x, v2);
    let sup = v
        .iter()
        .zip(v2)
        .fold(0.0f64, |m, (p, q)| m.max((p - q).abs()));
    prop_assert!(
        (a - b).abs() <= sup * (1.0 + 1e-12) + 1e-12,
        "|{a} - {b}| > {sup}"
    );
    Ok(())
}

fn grid_strategy() -> impl Strategy<Value = (Vec<f64>, Vec<f64>, Vec<usize>)> {
    (1usize..=3).prop_flat_map(|d| {
        (
            prop::collection::vec((-5.0f64..5.0, 0.0f64..4.0, 1usize..5), d),
            Just(d),
        )
            .prop_map(|(axes, _)| {
                let lower: Vec<f64> = axes.iter().map(|a| a.0).collect();
                let upper: Vec<f64> = axes
                    .iter()
                    .map(|a| if a.2 == 1 { a.0 + a.1 } else { a.0 + a.1 + 0.1 })
                    .collect();
                (lower, upper, axes.iter().map(|a| a.2).collect())
            })
    })
}

proptest! {
    #[test]
    fn grid_weights_are_an_averager(
        (lower, upper, counts) in grid_strategy(),
        mode in prop_oneof![Just(GridMode::Cell), Just(GridMode::Multilinear)],
        raw_x in prop::collection::vec(-0.5f64..1.5, 3),
        seed_values in prop::collection::vec(-100.0f64..100.0, 64),
        shift in prop::collection::vec(-1.0f64..1.0, 64),
    ) {
        let grid = GridAverager::new(&lower, &upper, &counts, mode).unwrap();
        let n = grid.n_points();
        let x: Vec<f64> = (0..lower.len())
            .map(|d| lower[d] + raw_x[d] * (upper[d] - lower[d]))
            .collect();
        let v: Vec<f64> = (0..n).map(|i| seed_values[i % 64]).collect();
        let v2: Vec<f64> = (0..n).map(|i| v[i] + shift[(i * 7) % 64]).collect();
        check_averager(&grid, &x, &v, &v2)?;
    }

    #[test]
    fn grid_nearest_point_matches_a_scan_and_multilinear_is_exact_on_affine_functions(
        (lower, upper, counts) in grid_strategy(),
        raw_x in prop::collection::vec(-0.5f64..1.5, 3),
        slope in prop::collection::vec(-3.0f64..3.0, 3),
    ) {
        let x: Vec<f64> = (0..lower.len())
            .map(|d| lower[d] + raw_x[d] * (upper[d] - lower[d]))
            .collect();
        for mode in [GridMode::Cell, GridMode::Multilinear] {
            let grid = GridAverager::new(&lower, &upper, &counts, mode).unwrap();
            let points: Vec<Vec<f64>> = (0..grid.n_points()).map(|i| grid.point(i).to_vec()).collect();
            let nearest = grid.nearest_point(&x);
            let best = brute_force_knn(&points, &x, 1)[0].1;
            let got: f64 = points[nearest].iter().zip(&x).map(|(a, b)| (a - b) * (a - b)).sum();
            // Equal up to rounding at cell boundaries (ties may pick either side).
            prop_assert!(got <= best + 1e-9, "nearest {nearest} at {got}, best {best}");
        }
        let grid = GridAverager::multilinear(&lower, &upper, &counts).unwrap();
        let f = |p: &[f64]| p.iter().zip(&slope).map(|(a, b)| a * b).sum::<f64>() + 0.5;
        let values: Vec<f64> = (0..grid.n_points()).map(|i| f(grid.point(i))).collect();
        // Affine functions are reproduced on every axis with at least two nodes;
        // single-node axes are constant at their centre.
        let projected: Vec<f64> = (0..x.len())
            .map(|d| {
                if counts[d] == 1 {
                    0.5 * (lower[d] + upper[d])
                } else {
                    x[d].clamp(lower[d], upper[d])
                }
            })
            .collect();
        let got = grid.interpolate(&x, &values);
        prop_assert!((got - f(&projected)).abs() < 1e-9, "{} vs {}", got, f(&projected));
    }

    #[test]
    fn knn_weights_are_an_averager(
        points in prop::collection::vec(prop::collection::vec(-10.0f64..10.0, 3), 1..60),
        k_raw in 1usize..8,
        inverse in any::<bool>(),
        x in prop::collection::vec(-12.0f64..12.0, 3),
        on_point in any::<bool>(),
        shift in prop::collection::vec(-1.0f64..1.0, 60),
    ) {
        let k = k_raw.min(points.len());
        let weighting = if inverse { KnnWeighting::InverseDistance } else { KnnWeighting::Uniform };
        let knn = KnnAverager::new(&points, k, weighting).unwrap();
        let x = if on_point { points[0].clone() } else { x };
        let v: Vec<f64> = (0..points.len()).map(|i| points[i][0] * 3.0 - points[i][1]).collect();
        let v2: Vec<f64> = v.iter().zip(&shift).map(|(a, s)| a + s).collect();
        check_averager(&knn, &x, &v, &v2)?;
    }

    #[test]
    fn kdtree_knn_matches_brute_force(
        dim in 1usize..=10,
        n in 1usize..400,
        k in 1usize..12,
        seed in prop::collection::vec(-1.0f64..1.0, 4000),
        queries in prop::collection::vec(-1.2f64..1.2, 100),
        coarse in any::<bool>(),
    ) {
        // `coarse` rounds coordinates to a few values, producing many exact ties.
        let coord = |v: f64| if coarse { (v * 2.0).round() / 2.0 } else { v };
        let points: Vec<Vec<f64>> = (0..n)
            .map(|i| (0..dim).map(|d| coord(seed[(i * dim + d) % seed.len()] * (1.0 + d as f64))).collect())
            .collect();
        let flat: Vec<f64> = points.iter().flatten().copied().collect();
        let tree = KdTree::new(dim, &flat).unwrap();
        let mut got = Vec::new();
        for q in 0..(100 / dim).min(10) {
            let x: Vec<f64> = (0..dim).map(|d| coord(queries[q * dim + d] * (1.0 + d as f64))).collect();
            tree.k_nearest(&x, k, &mut got);
            prop_assert_eq!(&got, &brute_force_knn(&points, &x, k));
            prop_assert_eq!(tree.nearest(&x), brute_force_knn(&points, &x, 1)[0].0);
        }
    }
}

#[test]
fn multilinear_grid_reproduces_affine_functions() {
    let grid = GridAverager::multilinear(&[0.0, -1.0, 2.0], &[1.0, 1.0, 2.5], &[3, 5, 2]).unwrap();
    assert_eq!(grid.n_points(), 30);
    let f = |p: &[f64]| 2.0 * p[0] - 3.0 * p[1] + 0.5 * p[2] + 1.0;
    let values: Vec<f64> = (0..grid.n_points()).map(|i| f(grid.point(i))).collect();
    for x in [
        [0.3, 0.2, 2.1],
        [1.0, -1.0, 2.5],
        [0.0, 0.77, 2.0],
        [0.5, 0.0, 2.25],
    ] {
        let got = grid.interpolate(&x, &values);
        assert!((got - f(&x)).abs() < 1e-12, "{got} vs {}", f(&x));
    }
    // Outside the box: the value of the projection onto the box.
    let got = grid.interpolate(&[2.0, 0.5, 1.0], &values);
    assert!((got - f(&[1.0, 0.5, 2.0])).abs() < 1e-12);
}

#[test]
fn multilinear_weights_at_a_node_are_that_node() {
    let grid = GridAverager::multilinear(&[0.0, 0.0], &[1.0, 2.0], &[3, 3]).unwrap();
    // Node (1, 2) in row-major order is index 1 * 3 + 2 = 5, at (0.5, 2.0).
    assert_eq!(grid.point(5), &[0.5, 2.0]);
    let mut w = Vec::new();
    grid.weights(&[0.5, 2.0], &mut w);
    assert_eq!(w, vec![(5, 1.0)]);
    assert_eq!(grid.nearest_point(&[0.6, 1.7]), 5);
}

#[test]
fn cell_grid_puts_all_weight_on_the_cell_representative() {
    let grid = GridAverager::cells(&[0.0, 10.0], &[1.0, 20.0], &[4, 5]).unwrap();
    assert_eq!(grid.n_points(), 20);
    let mut w = Vec::new();
    for x in [
        [0.0, 10.0],
        [0.99, 19.9],
        [1.0, 20.0],
        [0.25, 12.0],
        [0.6, 15.5],
    ] {
        grid.weights(&x, &mut w);
        assert_eq!(w.len(), 1);
        let c = grid.point(w[0].0);
        // The representative is the centre of a cell of size 0.25 × 2 that holds x.
        assert!((c[0] - x[0]).abs() <= 0.125 + 1e-12 && (c[1] - x[1]).abs() <= 1.0 + 1e-12);
        assert_eq!(w[0].1, 1.0);
    }
    // Half-open cells: 0.25 starts the second cell along the first axis.
    grid.weights(&[0.25, 10.0], &mut w);
    assert_eq!(grid.point(w[0].0), &[0.375, 11.0]);
    assert_eq!(grid.point(0), &[0.125, 11.0]);
}

#[test]
fn nearest_point_agrees_with_a_scan() {
    let grid = GridAverager::multilinear(&[0.0, 0.0], &[1.0, 1.0], &[4, 6]).unwrap();
    let points: Vec<Vec<f64>> = (0..grid.n_points())
        .map(|i| grid.point(i).to_vec())
        .collect();
    let knn = KnnAverager::nearest_neighbour(&points).unwrap();
    for x in [[0.1, 0.93], [0.5, 0.51], [-3.0, 0.3], [0.77, 2.0]] {
        let scan = brute_force_knn(&points, &x, 1)[0].0;
        assert_eq!(grid.nearest_point(&x), scan);
        assert_eq!(knn.nearest_point(&x), scan);
    }
}

#[test]
fn inverse_distance_weights() {
    let points = vec![vec![0.0], vec![1.0], vec![3.0]];
    let knn = KnnAverager::new(&points, 2, KnnWeighting::InverseDistance).unwrap();
    let mut w = Vec::new();
    knn.weights(&[0.25], &mut w);
    // Distances 0.25 and 0.75: weights 3/4 and 1/4.
    assert_eq!(w.len(), 2);
    assert_eq!(w[0].0, 0);
    assert!((w[0].1 - 0.75).abs() < 1e-15 && (w[1].1 - 0.25).abs() < 1e-15);
    knn.weights(&[1.0], &mut w);
    assert_eq!(w, vec![(1, 1.0)]);
    let uniform = KnnAverager::new(&points, 3, KnnWeighting::Uniform).unwrap();
    uniform.weights(&[2.9], &mut w);
    assert_eq!(w.iter().map(|e| e.0).collect::<Vec<_>>(), vec![2, 1, 0]);
    assert!(w.iter().all(|e| (e.1 - 1.0 / 3.0).abs() < 1e-16));
}

#[test]
fn knn_input_errors() {
    let empty: Vec<Vec<f64>> = vec![];
    assert!(matches!(
        KnnAverager::nearest_neighbour(&empty),
        Err(FviError::EmptyPointSet)
    ));
    let ragged = vec![vec![0.0, 1.0], vec![2.0]];
    assert!(matches!(
        KnnAverager::nearest_neighbour(&ragged),
        Err(FviError::DimensionMismatch {
            expected: 2,
            found: 1,
            ..
        })
    ));
    let nan = vec![vec![0.0, 1.0], vec![f64::NAN, 0.0]];
    let err = KnnAverager::nearest_neighbour(&nan).unwrap_err();
    assert!(matches!(
        err,
        FviError::NonFiniteCoordinate { coordinate: 0, .. }
    ));
    assert!(err.to_string().contains("support point 1"), "{err}");
    let pts = vec![vec![0.0], vec![1.0]];
    assert!(matches!(
        KnnAverager::new(&pts, 0, KnnWeighting::Uniform),
        Err(FviError::ZeroNeighbours)
    ));
    assert!(matches!(
        KnnAverager::new(&pts, 3, KnnWeighting::Uniform),
        Err(FviError::TooManyNeighbours { k: 3, n_points: 2 })
    ));
    let zero_dim: Vec<Vec<f64>> = vec![vec![]];
    assert!(matches!(
        KnnAverager::nearest_neighbour(&zero_dim),
        Err(FviError::ZeroDimension)
    ));
    assert!(matches!(
        KnnAverager::from_flat(2, vec![1.0, 2.0, 3.0], 1, KnnWeighting::Uniform),
        Err(FviError::DimensionMismatch { .. })
    ));
    let knn = KnnAverager::nearest_neighbour(&pts).unwrap();
    let mut w = Vec::new();
    assert!(matches!(
        knn.try_weights(&[0.0, 1.0], &mut w),
        Err(FviError::DimensionMismatch {
            expected: 1,
            found: 2,
            ..
        })
    ));
    assert!(matches!(
        knn.try_weights(&[f64::INFINITY], &mut w),
        Err(FviError::NonFiniteCoordinate { .. })
    ));
    assert!(matches!(
        knn.try_interpolate(&[0.0], &[1.0]),
        Err(FviError::SizeMismatch { .. })
    ));
    assert_eq!(knn.try_interpolate(&[0.9], &[1.0, 5.0]).unwrap(), 5.0);
}

#[test]
#[should_panic(expected = "try_weights")]
fn unchecked_weights_panic_on_a_wrong_query() {
    let knn = KnnAverager::nearest_neighbour(&[vec![0.0]]).unwrap();
    knn.weights(&[f64::NAN], &mut Vec::new());
}

#[test]
fn grid_input_errors() {
    let grid_err =
        |lo: &[f64], hi: &[f64], n: &[usize]| GridAverager::cells(lo, hi, n).unwrap_err();
    assert!(matches!(grid_err(&[], &[], &[]), FviError::ZeroDimension));
    assert!(matches!(
        grid_err(&[0.0], &[1.0, 2.0], &[2]),
        FviError::DimensionMismatch { .. }
    ));
    assert!(matches!(
        grid_err(&[0.0], &[1.0], &[2, 2]),
        FviError::DimensionMismatch { .. }
    ));
    assert!(matches!(
        grid_err(&[0.0, 1.0], &[1.0, 0.0], &[2, 2]),
        FviError::InvalidGrid { dimension: 1, .. }
    ));
    assert!(matches!(
        grid_err(&[f64::NAN], &[1.0], &[2]),
        FviError::InvalidGrid { dimension: 0, .. }
    ));
    assert!(matches!(
        grid_err(&[0.0], &[1.0], &[0]),
        FviError::InvalidGrid { dimension: 0, .. }
    ));
    assert!(matches!(
        grid_err(&[1.0], &[1.0], &[3]),
        FviError::InvalidGrid { .. }
    ));
    assert!(matches!(
        grid_err(&[0.0; 4], &[1.0; 4], &[1 << 16; 4]),
        FviError::TooManyPoints { .. }
    ));
    // A zero-width dimension with one node is fine.
    let g = GridAverager::multilinear(&[0.0, 5.0], &[1.0, 5.0], &[2, 1]).unwrap();
    assert_eq!(g.n_points(), 2);
    assert_eq!(g.point(1), &[1.0, 5.0]);
    assert_eq!(g.counts(), vec![2, 1]);
}

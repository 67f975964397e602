//! Sparse alpha vectors and the memory budget.

mod common;

use pbvi::{AlphaStorage, PbviError, PerseusParams, StopReason, solve};
use pomdp_model::{CsrMatrix, Pomdp, Space};

use common::{shared_model, tiger};

/// A ring of `n` cells (γ = 0.95): "left"/"right" move one cell with
/// probability 0.9 (else stay), "stay" stays; the agent observes whether it
/// is at cell 0 (the only rewarded cell, +1 for staying there), every move
/// costs 0.1; it starts uniformly over the first 16 cells.
fn ring(n: usize) -> Pomdp {
    let mv = |d: usize| {
        CsrMatrix::from_triplets(
            n,
            n,
            (0..n).flat_map(move |s| [(s, (s + d) % n, 0.9), (s, s, 0.1)]),
        )
        .unwrap()
    };
    let stay = CsrMatrix::from_triplets(n, n, (0..n).map(|s| (s, s, 1.0))).unwrap();
    let seen = CsrMatrix::from_triplets(n, 2, (0..n).map(|s| (s, usize::from(s == 0), 1.0))).unwrap();
    let mut rewards = vec![0.0; n * 3];
    for s in 0..n {
        rewards[s * 3] = -0.1;
        rewards[s * 3 + 1] = -0.1;
        rewards[s * 3 + 2] = if s == 0 { 1.0 } else { 0.0 };
    }
    let mut b0 = vec![0.0; n];
    b0[..16].iter_mut().for_each(|p| *p = 1.0 / 16.0);
    Pomdp::builder(Space::numbered(n), Space::numbered(3), Space::numbered(2))
        .discount(0.95)
        .transition(0, mv(n - 1))
        .transition(1, mv(1))
        .transition(2, stay)
        .observation(0, seen.clone())
        .observation(1, seen.clone())
        .observation(2, seen)
        .rewards(rewards)
        .initial_belief(b0)
        .build()
        .unwrap()
}

#[test]
fn sparse_vectors_stay_below_the_upper_bound_and_near_the_dense_lower_bound() {
    let model = shared_model("4x3.95.POMDP").unwrap_or_else(tiger);
    let run = |storage| {
        let params = PerseusParams {
            max_iterations: 60,
            alpha_storage: storage,
            ..Default::default()
        };
        solve(&model, &params).unwrap()
    };
    let (dense, di) = run(AlphaStorage::Dense);
    let (sparse, si) = run(AlphaStorage::Sparse);
    assert!(!dense.lower.is_sparse() && sparse.lower.is_sparse());
    let (d, s) = (di.last(), si.last());
    eprintln!("dense {d:?}\nsparse {s:?}");
    assert!(s.lower <= s.upper && d.lower <= d.upper);
    // Both lower bounds lie below both upper bounds.
    assert!(s.lower <= d.upper + 1e-9 && d.lower <= s.upper + 1e-9);
    assert!(
        (s.lower - d.lower).abs() <= 0.01 * d.lower.abs().max(1.0),
        "sparse {} dense {}",
        s.lower,
        d.lower
    );
}

#[test]
fn a_large_model_gets_sparse_vectors_far_smaller_than_dense_ones() {
    let n = pbvi::SPARSE_ABOVE + 5_000;
    let model = ring(n);
    let params = PerseusParams {
        max_iterations: 10,
        belief_steps: 200,
        ..Default::default()
    };
    let (solution, info) = solve(&model, &params).unwrap();
    let last = info.last();
    assert!(solution.lower.is_sparse());
    assert!(last.lower <= last.upper, "{last:?}");
    // Staying blind is worth 1/16 · 1/(1 − γ) = 1.25 at b₀; search must do better.
    assert!(last.lower > 1.25, "{last:?}");
    let dense_bytes = solution.lower.len() * n * 8;
    assert!(
        solution.lower.bytes() * 20 < dense_bytes,
        "sparse {} dense {}",
        solution.lower.bytes(),
        dense_bytes
    );
}

#[test]
fn the_memory_budget_is_checked_before_allocating_and_during_the_run() {
    let model = ring(2_000);
    let planned = PerseusParams {
        alpha_storage: AlphaStorage::Dense,
        max_memory: Some(1_000_000),
        ..Default::default()
    };
    match solve(&model, &planned) {
        Err(PbviError::MemoryBudget {
            planned,
            budget,
            sparse,
        }) => {
            assert!(planned > budget && !sparse);
            assert_eq!(budget, 1_000_000);
        }
        other => panic!("expected MemoryBudget, got {:?}", other.map(|_| ())),
    }
    // Auto falls back to sparse vectors when the dense plan is over budget.
    let auto = PerseusParams {
        max_memory: Some(4_000_000),
        belief_steps: 300,
        max_iterations: 300,
        ..Default::default()
    };
    let (solution, info) = solve(&model, &auto).unwrap();
    assert!(solution.lower.is_sparse());
    eprintln!("{:?} {:?} {} bytes", info.stop, info.last(), solution.lower.bytes());
    if info.stop == StopReason::MemoryLimit {
        assert!(3 * solution.lower.bytes() > 4_000_000);
    } else {
        assert!(3 * solution.lower.bytes() <= 4_000_000);
    }
}

#[test]
fn sparse_vectors_are_refused_with_discount_1() {
    let text = std::fs::read_to_string(
        std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/tiger.pomdp"),
    )
    .unwrap()
    .replace("discount: 0.95", "discount: 1.0");
    let model = pomdp_model::format::read_pomdp_str(&text).unwrap();
    assert_eq!(model.discount(), 1.0);
    let err = solve(
        &model,
        &PerseusParams {
            alpha_storage: AlphaStorage::Sparse,
            ..Default::default()
        },
    )
    .unwrap_err();
    assert!(matches!(
        err,
        PbviError::InvalidParameter {
            name: "alpha_storage",
            ..
        }
    ));
}

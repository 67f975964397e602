//! Sparse alpha vectors and the memory budget.

mod common;
#[path = "common/mirror.rs"]
mod mirror;
#[path = "common/ring.rs"]
mod ring;

use pbvi::{
    AlphaStorage, PbviError, PerseusInfo, PerseusParams, PerseusSolution, StopReason, solve,
};
use pomdp_model::Pomdp;

use common::{shared_model, tiger};
use mirror::mirror_corridor;
use ring::ring;

/// Tiger with γ = 1: opening ends the episode.
fn episodic_tiger() -> Pomdp {
    let text = std::fs::read_to_string(
        std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/tiger.pomdp"),
    )
    .unwrap()
    .replace("discount: 0.95", "discount: 1.0");
    let model = pomdp_model::format::read_pomdp_str(&text).unwrap();
    assert_eq!(model.discount(), 1.0);
    model
}

fn run(
    model: &Pomdp,
    params: &PerseusParams,
    storage: AlphaStorage,
) -> (PerseusSolution, PerseusInfo) {
    let params = PerseusParams {
        alpha_storage: storage,
        ..params.clone()
    };
    solve(model, &params).unwrap()
}

/// Every record but the wall-clock time.
fn strip(info: &PerseusInfo) -> Vec<(usize, usize, usize, usize, usize, f64, f64)> {
    info.history
        .iter()
        .map(|r| {
            (
                r.lower_backups,
                r.upper_backups,
                r.n_alpha,
                r.n_beliefs,
                r.n_upper_points,
                r.lower,
                r.upper,
            )
        })
        .collect()
}

#[test]
fn sparse_vectors_over_every_reachable_state_give_the_dense_results_exactly() {
    // A reach of |S| steps puts every state reachable from a belief in its
    // backup's domain; on these models that is every state, so the sparse
    // arithmetic is the dense one, in the same order.
    let mut models = vec![("tiger", tiger()), ("tiger, γ = 1", episodic_tiger())];
    if let Some(m) = shared_model("4x3.95.POMDP") {
        models.push(("4x3", m));
    }
    models.push(("ring 40", ring(40)));
    for (name, model) in models {
        let params = PerseusParams {
            max_iterations: 30,
            belief_steps: 300,
            sparse_reach: model.n_states(),
            ..Default::default()
        };
        let (dense, di) = run(&model, &params, AlphaStorage::Dense);
        let (sparse, si) = run(&model, &params, AlphaStorage::Sparse);
        assert!(
            !dense.lower.is_sparse() && sparse.lower.is_sparse(),
            "{name}"
        );
        assert_eq!(strip(&di), strip(&si), "{name}: histories differ");
        assert_eq!(dense.lower.len(), sparse.lower.len(), "{name}");
        for k in 0..dense.lower.len() {
            assert_eq!(dense.lower.action(k), sparse.lower.action(k), "{name}");
            assert_eq!(
                dense.lower.vector(k),
                sparse.lower.vector(k),
                "{name}: vector {k}"
            );
        }
        assert_eq!(dense.upper, sparse.upper, "{name}");
        eprintln!(
            "{name}: {} iterations, LB {} UB {}",
            di.last().iteration,
            di.last().lower,
            di.last().upper
        );
    }
}

#[test]
fn sparse_vectors_with_a_short_reach_stay_valid_lower_bounds() {
    // With a reach of 1 the vectors hold their floors outside a small
    // domain: still lower bounds, below every upper bound (at every corner
    // too, where a state outside a domain is valued at the floor) and not
    // far from the dense lower bound.
    let model = ring(200);
    let params = PerseusParams {
        max_iterations: 60,
        belief_steps: 500,
        ..Default::default()
    };
    let (dense, di) = run(&model, &params, AlphaStorage::Dense);
    let (sparse, si) = run(&model, &params, AlphaStorage::Sparse);
    let (d, s) = (di.last(), si.last());
    eprintln!("dense {d:?}\nsparse {s:?}");
    assert!(s.lower <= d.upper + 1e-9 && d.lower <= s.upper + 1e-9);
    assert!(
        (s.lower - d.lower).abs() <= 0.05 * d.lower.abs().max(1.0),
        "sparse {} dense {}",
        s.lower,
        d.lower
    );
    for state in 0..model.n_states() {
        let mut e = vec![0.0; model.n_states()];
        e[state] = 1.0;
        assert!(
            sparse.lower_bound(&e) <= dense.upper_bound(&e) + 1e-9,
            "state {state}"
        );
    }
    assert!(sparse.lower.stored_entries() < sparse.lower.len() * model.n_states());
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
fn sparse_results_are_bit_identical_with_one_and_two_threads() {
    let model = ring(3_000);
    let params = PerseusParams {
        max_iterations: 15,
        belief_steps: 400,
        batch: 4,
        alpha_storage: AlphaStorage::Sparse,
        trial_lower_backups: true,
        ..Default::default()
    };
    let go = |threads| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| solve(&model, &params).unwrap())
    };
    let (s1, i1) = go(1);
    let (s2, i2) = go(2);
    assert!(s1.lower.is_sparse());
    assert_eq!(s1, s2);
    assert_eq!(strip(&i1), strip(&i2));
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
            // The message names both sizes.
            let text = PbviError::MemoryBudget {
                planned,
                budget,
                sparse,
            }
            .to_string();
            assert!(
                text.contains(&planned.to_string()) && text.contains("1000000"),
                "{text}"
            );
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
    eprintln!(
        "{:?} {:?} {} bytes",
        info.stop,
        info.last(),
        solution.lower.bytes()
    );
    if info.stop == StopReason::MemoryLimit {
        assert!(3 * solution.lower.bytes() > 4_000_000);
    } else {
        assert!(3 * solution.lower.bytes() <= 4_000_000);
    }
}

#[test]
fn sparse_vectors_with_discount_1_stay_below_the_upper_bound() {
    // γ = 1 (no R_min / (1 − γ)): the floors are carried per vector.
    let model = mirror_corridor();
    let params = PerseusParams {
        max_iterations: 20,
        trial_cutoff: 1e-3,
        ..Default::default()
    };
    let (dense, di) = run(&model, &params, AlphaStorage::Dense);
    let (sparse, si) = run(&model, &params, AlphaStorage::Sparse);
    let (d, s) = (di.last(), si.last());
    eprintln!("dense {d:?}\nsparse {s:?}");
    assert!(sparse.lower.is_sparse());
    assert!(s.lower <= d.upper + 1e-9 && s.lower > di.history[0].lower);
    for state in 0..model.n_states() {
        let mut e = vec![0.0; model.n_states()];
        e[state] = 1.0;
        assert!(
            sparse.lower_bound(&e) <= dense.upper_bound(&e) + 1e-9,
            "state {state}"
        );
    }
}

/// `episodes` filtered random walks of `steps` steps on `model`.
fn random_episodes(model: &Pomdp, episodes: usize, steps: usize) -> Vec<Vec<Vec<f64>>> {
    use belief_filter::{GenerativeModel, filter};
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
    (0..episodes)
        .map(|_| {
            let ((), mut state) = model.sample_initial(&mut rng);
            let mut belief = model.initial_belief().to_vec();
            let mut path = Vec::new();
            for _ in 0..steps {
                path.push(belief.clone());
                let action = rng.random_range(0..model.n_actions());
                let outcome = model.step(&(), state, action, &mut rng);
                belief = filter::step(model, &(), &belief, action, outcome.observation)
                    .unwrap()
                    .1;
                state = outcome.hidden;
            }
            path
        })
        .collect()
}

#[test]
fn reverse_passes_along_episodes_give_the_same_results_dense_and_sparse() {
    // A dense pass keeps its new vectors apart from the set
    // (`lower_backup_pair`, one by-state copy per pass); a sparse one backs
    // up over the whole set each step. With every reachable state in the
    // domains the two must agree exactly. The mirror corridor has
    // observations that are impossible from its localised beliefs: their
    // terms must still be kept at the states the belief does not reach.
    for (name, model) in [
        ("tiger", tiger()),
        ("tiger, γ = 1", episodic_tiger()),
        ("ring 40", ring(40)),
        ("mirror corridor", mirror_corridor()),
    ] {
        let params = PerseusParams {
            max_iterations: 5,
            belief_steps: 100,
            trajectories: random_episodes(&model, 10, 15),
            sparse_reach: model.n_states(),
            ..Default::default()
        };
        let (dense, di) = run(&model, &params, AlphaStorage::Dense);
        let (sparse, si) = run(&model, &params, AlphaStorage::Sparse);
        assert_eq!(strip(&di), strip(&si), "{name}: histories differ");
        assert_eq!(dense.upper, sparse.upper, "{name}");
        assert!(
            di.history[0].lower_backups >= 150,
            "{name}: {:?}",
            di.history[0]
        );
    }
}

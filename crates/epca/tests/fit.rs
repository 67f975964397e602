//! E-PCA fits through the public API: recovery, Gaussian = PCA, projection,
//! degenerate data, determinism across thread counts, orthonormalisation,
//! parameter checks.

mod common;

use epca::{
    Compressor, Distributions, Epca, EpcaError, FittedModel, Gaussian, Pca, SparseDistributions,
    StopReason, reconstruction_errors,
};

fn mean_kl<M: FittedModel>(m: &M, data: Distributions<'_>) -> f64 {
    reconstruction_errors(m, data, Some(m.training_coordinates()))
        .unwrap()
        .kl
        .mean
}

#[test]
fn recovers_exact_low_rank_exponential_data() {
    let (d, n, r) = (40, 60, 2);
    let data = common::low_rank_exp(1, d, n, r);
    let dist = Distributions::new(&data, d).unwrap();
    let model = Epca::params(r + 1)
        .max_iterations(2000)
        .tolerance(1e-12)
        .restarts(3)
        .seed(7)
        .fit(dist)
        .unwrap();
    let kl = mean_kl(&model, dist);
    assert!(kl < 1e-6, "mean KL {kl} after {:?}", model.info().stop);
    // One basis fewer than the rank + constant cannot do it.
    let small = Epca::params(1)
        .max_iterations(300)
        .seed(7)
        .fit(dist)
        .unwrap();
    assert!(mean_kl(&small, dist) > 100.0 * kl);
}

#[test]
fn normalised_link_recovers_with_one_basis_fewer() {
    let (d, n, r) = (40, 60, 2);
    let data = common::low_rank_exp(2, d, n, r);
    let dist = Distributions::new(&data, d).unwrap();
    let model = Epca::normalized(r)
        .max_iterations(2000)
        .tolerance(1e-12)
        .restarts(3)
        .seed(3)
        .fit(dist)
        .unwrap();
    assert!(model.is_normalized());
    let kl = mean_kl(&model, dist);
    assert!(kl < 1e-6, "mean KL {kl}");
    // The normalised objective is Σ_j m_j KL_j (m_j = 1 here): it matches.
    let total_kl = kl * n as f64;
    assert!((model.info().divergence - total_kl).abs() <= 1e-6 * total_kl.max(1e-3));
}

#[test]
fn gaussian_family_equals_uncentred_pca() {
    let (d, n, r) = (30, 25, 3);
    let data = common::low_rank_linear(4, d, n, r);
    let dist = Distributions::new(&data, d).unwrap();
    for l in [1, 2, 3] {
        let pca = Pca::params(l).fit(dist).unwrap();
        // A tiny ridge: with the default 1e-5 the singular values shrink by λ.
        let g = Epca::with_family::<Gaussian>(l)
            .ridge(1e-12)
            .max_iterations(3000)
            .tolerance(1e-15)
            .seed(1)
            .fit(dist)
            .unwrap();
        let ep = reconstruction_errors(&pca, dist, Some(pca.coordinates())).unwrap();
        let eg = reconstruction_errors(&g, dist, Some(g.coordinates())).unwrap();
        assert!(
            (ep.l2.mean - eg.l2.mean).abs() < 1e-8,
            "l={l}: {} vs {}",
            ep.l2.mean,
            eg.l2.mean
        );
        assert!(
            (ep.kl.mean - eg.kl.mean).abs() < 1e-6 * ep.kl.mean.max(1e-3),
            "l={l}: {} vs {}",
            ep.kl.mean,
            eg.kl.mean
        );
    }
}

#[test]
fn projecting_a_training_column_reproduces_its_reconstruction() {
    let (d, n, r) = (50, 40, 2);
    let data = common::low_rank_exp(5, d, n, r);
    let dist = Distributions::new(&data, d).unwrap();
    for model in [
        Epca::params(r + 1)
            .max_iterations(1000)
            .tolerance(1e-13)
            .seed(2)
            .fit(dist)
            .unwrap(),
        Epca::normalized(r)
            .max_iterations(1000)
            .tolerance(1e-13)
            .seed(2)
            .fit(dist)
            .unwrap(),
    ] {
        let l = model.n_bases();
        for j in [0, 7, 39] {
            let fitted = &model.coordinates()[j * l..(j + 1) * l];
            let a = model.reconstruct(fitted).unwrap();
            let cold = model.project(dist.column(j), None).unwrap();
            let warm = model.project(dist.column(j), Some(fitted)).unwrap();
            for c in [&cold, &warm] {
                let b = model.reconstruct(c).unwrap();
                let diff: f64 = a.iter().zip(&b).map(|(x, y)| (x - y).abs()).sum();
                assert!(diff < 1e-6, "column {j}: L1 difference {diff}");
            }
            let s: f64 = a.iter().sum();
            assert!((s - 1.0).abs() < 1e-12 && a.iter().all(|v| *v >= 0.0));
        }
    }
}

#[test]
fn degenerate_data_gives_a_result_or_an_error_never_nan() {
    let d = 12;
    let mut one_hot = vec![0.0; d * d];
    for j in 0..d {
        one_hot[j * d + j] = 1.0;
    }
    let mut duplicates = vec![0.0; d * 6];
    for col in duplicates.chunks_exact_mut(d) {
        col[3] = 0.5;
        col[4] = 0.5;
    }
    let single: Vec<f64> = (0..d)
        .map(|i| if i < 3 { 1.0 / 3.0 } else { 0.0 })
        .collect();
    let cases: [(&str, &[f64]); 3] = [
        ("one-hot", &one_hot),
        ("duplicates", &duplicates),
        ("single", &single),
    ];
    for (name, data) in cases {
        let dist = Distributions::new(data, d).unwrap();
        for l in [1, 3, 8] {
            for normalized in [false, true] {
                let m = Epca::params(l)
                    .normalized(normalized)
                    .max_iterations(60)
                    .fit(dist)
                    .unwrap();
                assert!(
                    m.basis()
                        .iter()
                        .chain(m.coordinates())
                        .all(|v| v.is_finite()),
                    "{name} l={l}"
                );
                assert!(m.info().objective_history.iter().all(|v| v.is_finite()));
                let e = reconstruction_errors(&m, dist, Some(m.coordinates())).unwrap();
                assert!(
                    e.kl.mean.is_finite() && e.l2.mean.is_finite(),
                    "{name} l={l}"
                );
                let p = m.project(dist.column(0), None).unwrap();
                assert!(p.iter().all(|v| v.is_finite()));
            }
            match Pca::params(l).fit(dist) {
                Ok(p) => {
                    let e = reconstruction_errors(&p, dist, Some(p.coordinates())).unwrap();
                    assert!(e.kl.mean.is_finite());
                }
                Err(err) => assert!(
                    matches!(err, EpcaError::TooManyBases { .. }),
                    "{name}: {err}"
                ),
            }
        }
    }
    assert!(matches!(
        Epca::params(d + 1).fit(Distributions::new(&single, d).unwrap()),
        Err(EpcaError::TooManyBases { .. })
    ));
}

#[test]
fn same_seed_same_bits_whatever_the_thread_count() {
    let (d, n) = (700, 90);
    let data = common::blobs(8, d, n);
    let dist = Distributions::new(&data, d).unwrap();
    let run = |threads: usize, normalized: bool, stored_means: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            Epca::params(3)
                .normalized(normalized)
                .max_iterations(12)
                .seed(11)
                .max_stored_means(stored_means)
                .fit(dist)
                .unwrap()
        })
    };
    for normalized in [false, true] {
        for stored_means in [usize::MAX, 0] {
            let a = run(1, normalized, stored_means);
            let b = run(2, normalized, stored_means);
            assert_eq!(a.basis(), b.basis());
            assert_eq!(a.coordinates(), b.coordinates());
            assert_eq!(a.info().objective_history, b.info().objective_history);
        }
    }
    let c = run(2, false, usize::MAX);
    let other = Epca::params(3)
        .max_iterations(12)
        .seed(12)
        .fit(dist)
        .unwrap();
    assert_ne!(c.basis(), other.basis());
}

#[test]
fn streamed_and_sparse_fits_give_the_stored_dense_fit() {
    // Three row chunks of the B̃ step (the last one partial), two column
    // blocks, twenty row blocks of the U step.
    let (d, n) = (2500, 45);
    let data = common::blobs(4, d, n);
    let dist = Distributions::new(&data, d).unwrap();
    let sparse = SparseDistributions::from_dense(dist);
    for normalized in [false, true] {
        let params = |stored_means| {
            Epca::params(3)
                .normalized(normalized)
                .max_iterations(8)
                .tolerance(0.0)
                .seed(5)
                .max_stored_means(stored_means)
                .check()
                .unwrap()
        };
        let stored = params(usize::MAX).fit(dist).unwrap();
        let streamed = params(0).fit(dist).unwrap();
        let from_sparse = params(0).fit_sparse(&sparse, |_| {}).unwrap();
        assert!(streamed.basis() == from_sparse.basis());
        assert_eq!(
            streamed.info().objective_history,
            from_sparse.info().objective_history
        );
        let (a, b) = (stored.info(), streamed.info());
        assert!(a.objective_history[8] < a.objective_history[0]);
        if normalized {
            // Stored means are shifted by the offset step, streamed ones
            // recomputed: the same steps up to rounding.
            for (x, y) in a.objective_history.iter().zip(&b.objective_history) {
                assert!((x - y).abs() <= 1e-9 * x.abs(), "{x} vs {y}");
            }
        } else {
            assert!(stored.basis() == streamed.basis());
            assert!(stored.coordinates() == streamed.coordinates());
            assert_eq!(a.objective_history, b.objective_history);
        }
    }
}

#[test]
fn orthonormalisation_keeps_the_product_and_makes_u_orthonormal() {
    let (d, n) = (30, 20);
    let data = common::blobs(9, d, n);
    let dist = Distributions::new(&data, d).unwrap();
    let m = Epca::params(3).max_iterations(100).fit(dist).unwrap();
    let o = m.orthonormalized().unwrap();
    let l = 3;
    for a in 0..l {
        for b in 0..l {
            let dotp: f64 = (0..d)
                .map(|i| o.basis()[a * d + i] * o.basis()[b * d + i])
                .sum();
            assert!((dotp - f64::from(u8::from(a == b))).abs() < 1e-10);
        }
    }
    for j in 0..n {
        for i in 0..d {
            let x: f64 = (0..l)
                .map(|a| m.basis()[a * d + i] * m.coordinates()[j * l + a])
                .sum();
            let y: f64 = (0..l)
                .map(|a| o.basis()[a * d + i] * o.coordinates()[j * l + a])
                .sum();
            assert!((x - y).abs() < 1e-9 * (1.0 + x.abs()));
        }
    }
}

#[test]
fn stop_reasons_and_observer() {
    let (d, n) = (20, 15);
    let data = common::blobs(3, d, n);
    let dist = Distributions::new(&data, d).unwrap();
    let p = Epca::params(2)
        .max_iterations(5)
        .tolerance(0.0)
        .check()
        .unwrap();
    let mut seen = Vec::new();
    let m = p
        .fit_with_observer(dist, |r| seen.push((r.iteration, r.objective)))
        .unwrap();
    assert_eq!(m.info().stop, StopReason::MaxIterations);
    assert_eq!(m.info().iterations, 5);
    assert_eq!(seen.len(), 5);
    assert_eq!(
        seen.last().unwrap().1,
        *m.info().objective_history.last().unwrap()
    );
    let loose = Epca::params(2)
        .max_iterations(1000)
        .tolerance(1e-3)
        .fit(dist)
        .unwrap();
    assert_eq!(loose.info().stop, StopReason::Converged);
    assert!(loose.info().iterations < 1000);
    let eps = Epca::params(2)
        .max_iterations(1000)
        .min_loss(1e9)
        .fit(dist)
        .unwrap();
    assert_eq!(eps.info().stop, StopReason::MinLoss);
    assert_eq!(eps.info().iterations, 1);
    let restarts = Epca::params(2)
        .max_iterations(20)
        .restarts(3)
        .fit(dist)
        .unwrap();
    let info = restarts.info();
    assert_eq!(info.restart_objectives.len(), 3);
    let best = info
        .restart_objectives
        .iter()
        .cloned()
        .fold(f64::INFINITY, f64::min);
    assert_eq!(info.restart_objectives[info.best_restart], best);
}

#[test]
fn each_parameter_rule_is_checked() {
    let bad = |r: Result<_, EpcaError>, name: &str| match r {
        Err(EpcaError::InvalidParameter { name: n, .. }) => assert_eq!(n, name),
        other => panic!("expected an error for {name}, got {other:?}"),
    };
    bad(Epca::params(0).check().map(|_| ()), "n_bases");
    bad(
        Epca::params(2).max_iterations(0).check().map(|_| ()),
        "max_iterations",
    );
    bad(
        Epca::params(2).tolerance(-1.0).check().map(|_| ()),
        "tolerance",
    );
    bad(
        Epca::params(2).tolerance(f64::NAN).check().map(|_| ()),
        "tolerance",
    );
    bad(
        Epca::params(2).min_loss(-1.0).check().map(|_| ()),
        "min_loss",
    );
    bad(Epca::params(2).restarts(0).check().map(|_| ()), "restarts");
    bad(Epca::params(2).ridge(0.0).check().map(|_| ()), "ridge");
    bad(
        Epca::params(2)
            .init_scale(f64::INFINITY)
            .check()
            .map(|_| ()),
        "init_scale",
    );
    let ok = Epca::params(2)
        .max_iterations(3)
        .tolerance(0.5)
        .restarts(2)
        .seed(4)
        .ridge(1e-3)
        .check()
        .unwrap();
    assert_eq!(
        (ok.n_bases(), ok.max_iterations(), ok.restarts(), ok.seed()),
        (2, 3, 2, 4)
    );
    assert!(matches!(
        Pca::params(0).fit(Distributions::new(&[1.0], 1).unwrap()),
        Err(EpcaError::InvalidParameter {
            name: "n_bases",
            ..
        })
    ));
}

#[test]
fn project_and_reconstruct_reject_bad_input() {
    let d = 10;
    let data = common::blobs(1, d, 8);
    let dist = Distributions::new(&data, d).unwrap();
    let m = Epca::params(2).max_iterations(10).fit(dist).unwrap();
    assert!(matches!(
        m.project(&[0.5; 9], None),
        Err(EpcaError::SizeMismatch { .. })
    ));
    assert!(matches!(
        m.project(&[0.0; 10], None),
        Err(EpcaError::ZeroColumn { .. })
    ));
    let mut neg = vec![0.1; 10];
    neg[2] = -0.1;
    assert!(matches!(
        m.project(&neg, None),
        Err(EpcaError::Negative { row: 2, .. })
    ));
    assert!(matches!(
        m.project(dist.column(0), Some(&[1.0])),
        Err(EpcaError::SizeMismatch { .. })
    ));
    assert!(matches!(
        m.reconstruct(&[1.0, f64::NAN]),
        Err(EpcaError::NonFiniteCoordinate { index: 1, .. })
    ));
    assert!(matches!(
        m.reconstruct(&[1.0]),
        Err(EpcaError::SizeMismatch { .. })
    ));
}

#[test]
fn pca_gives_the_same_bits_whatever_the_thread_count() {
    let (d, n) = (200, 500);
    let data = common::blobs(13, d, n);
    let dist = Distributions::new(&data, d).unwrap();
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| Pca::params(10).fit(dist).unwrap())
    };
    let (a, b) = (run(1), run(2));
    assert_eq!(a.basis(), b.basis());
    assert_eq!(a.coordinates(), b.coordinates());
}

#[test]
fn orthonormalisation_gives_the_same_bits_whatever_the_thread_count() {
    let (d, n) = (3000, 60);
    let data = common::blobs(14, d, n);
    let dist = Distributions::new(&data, d).unwrap();
    let model = Epca::params(4).max_iterations(5).seed(3).fit(dist).unwrap();
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| model.orthonormalized().unwrap())
    };
    let (a, b) = (run(1), run(2));
    assert_eq!(a.basis(), b.basis());
    assert_eq!(a.coordinates(), b.coordinates());
}

#[test]
fn a_warm_start_from_one_basis_fewer_never_ends_above_it() {
    // The warm start begins at the previous fit (plus a small random basis),
    // and sweeps never raise the objective, so it cannot end above it.
    let (d, n) = (30, 40);
    let data = common::blobs(3, d, n);
    let dist = Distributions::new(&data, d).unwrap();
    let params = |l: usize| Epca::params(l).max_iterations(40).tolerance(0.0).seed(7);
    let mut previous = params(1).fit(dist).unwrap();
    for l in 2..=5 {
        let warm = params(l)
            .check()
            .unwrap()
            .fit_extending(dist, &previous)
            .unwrap();
        let (before, after) = (previous.info().divergence, warm.info().divergence);
        assert!(
            after <= before * (1.0 + 1e-9) + 1e-9,
            "{l} bases: divergence {after} above the {} -basis {before}",
            l - 1
        );
        assert_eq!(warm.info().best_restart, 0);
        previous = warm;
    }
    // The warm model must have exactly one basis fewer, on the same data.
    let err = params(3)
        .check()
        .unwrap()
        .fit_extending(dist, &params(1).fit(dist).unwrap());
    assert!(matches!(
        err,
        Err(EpcaError::SizeMismatch {
            expected: 2,
            found: 1,
            ..
        })
    ));
}

#[test]
fn one_state_and_one_belief_give_a_result_or_an_error_never_nan() {
    // |S| = 1 (every belief is the point mass 1), and a single belief of
    // a larger space: fits give finite bases or refuse the bases count.
    let cases: [(&str, Vec<f64>, usize); 3] = [
        ("one state, five beliefs", vec![1.0; 5], 1),
        ("one belief", vec![0.2, 0.3, 0.5], 3),
        ("one point mass", vec![0.0, 1.0, 0.0, 0.0], 4),
    ];
    for (name, data, d) in cases {
        let dist = Distributions::new(&data, d).unwrap();
        for normalized in [false, true] {
            match Epca::params(1)
                .normalized(normalized)
                .max_iterations(40)
                .fit(dist)
            {
                Ok(m) => {
                    assert!(
                        m.basis()
                            .iter()
                            .chain(m.coordinates())
                            .all(|v| v.is_finite()),
                        "{name}"
                    );
                    let r = m.reconstruct(&m.coordinates()[..1]).unwrap();
                    assert!(r.iter().all(|v| v.is_finite()), "{name}: {r:?}");
                }
                Err(e) => assert!(matches!(e, EpcaError::TooManyBases { .. }), "{name}: {e}"),
            }
        }
        match Pca::params(1).fit(dist) {
            Ok(p) => {
                let e = reconstruction_errors(&p, dist, Some(p.coordinates())).unwrap();
                assert!(e.kl.mean.is_finite() && e.l2.mean.is_finite(), "{name}");
            }
            Err(e) => assert!(matches!(e, EpcaError::TooManyBases { .. }), "{name}: {e}"),
        }
    }
}

#[test]
fn one_process_distributed_fit_is_the_streamed_sparse_fit() {
    // Several column and row blocks; the MPI test (tests/mpi.rs) runs the
    // same comparison across 2 and 4 ranks.
    let data = epca::grid_blobs(40, 20, 70, 4).unwrap();
    let shard = epca::Shard::from_sparse(&data, 0, 1).unwrap();
    for normalized in [false, true] {
        let params = Epca::params(3)
            .normalized(normalized)
            .max_iterations(6)
            .seed(9)
            .check()
            .unwrap();
        let one = params
            .fit_distributed(&shard, &epca::SingleProcess, |_| {})
            .unwrap();
        let sparse = Epca::params(3)
            .normalized(normalized)
            .max_iterations(6)
            .seed(9)
            .max_stored_means(0)
            .check()
            .unwrap()
            .fit_sparse(&data, |_| {})
            .unwrap();
        assert!(one.basis() == sparse.basis());
        assert!(one.coordinates() == sparse.coordinates());
        assert!(one.offsets() == sparse.offsets());
        assert_eq!(one.info(), sparse.info());
    }
    let other = epca::Shard::from_sparse(&data, 1, 2).unwrap();
    assert!(matches!(
        Epca::params(3)
            .check()
            .unwrap()
            .fit_distributed(&other, &epca::SingleProcess, |_| {}),
        Err(EpcaError::InvalidParameter { name: "shard", .. })
    ));
}

//! The model-selection helper: error tables on training and held-out data.

mod common;

use epca::{Distributions, Epca, ErrorRow, FittedModel, Pca, error_table, reconstruction_errors};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

#[test]
fn pca_table_reaches_zero_error_at_the_rank_on_training_and_held_out_data() {
    let (d, r) = (20, 2);
    // Training and held-out columns from the same rank-2 non-negative model.
    let all = common::low_rank_linear(6, d, 40, r);
    let (train, held) = all.split_at(d * 30);
    let train = Distributions::new(train, d).unwrap();
    let held = Distributions::new(held, d).unwrap();
    let table = error_table(train, Some(held), 4, |l| Pca::params(l).fit(train)).unwrap();
    assert_eq!(
        table.iter().map(|e| e.bases).collect::<Vec<_>>(),
        vec![1, 2, 3, 4]
    );
    for e in &table {
        let h = e.held_out.unwrap();
        for s in [
            e.training.kl,
            e.training.l2,
            h.kl,
            h.l2,
            e.training.unnormalized_kl,
        ] {
            assert!(s.mean.is_finite() && s.std.is_finite() && s.mean >= 0.0 && s.std >= 0.0);
        }
    }
    assert!(table[0].training.l2.mean > 1e-6);
    assert!(table[1].training.l2.mean < 1e-9, "{:?}", table[1].training);
    assert!(table[1].held_out.unwrap().l2.mean < 1e-9);
    let row = ErrorRow::new("pca", 2, &table[1].training);
    assert_eq!(row.bases, 2);
    assert_eq!(row.mean_l2, table[1].training.l2.mean);
}

#[test]
fn epca_table_improves_with_bases() {
    let (d, n, r) = (30, 40, 2);
    let data = common::low_rank_exp(3, d, n, r);
    let dist = Distributions::new(&data, d).unwrap();
    let table = error_table(dist, Some(dist), 3, |l| {
        Epca::params(l).max_iterations(300).fit(dist)
    })
    .unwrap();
    let kl: Vec<f64> = table.iter().map(|e| e.training.kl.mean).collect();
    assert!(kl[2] < 1e-3 * kl[0], "{kl:?}");
    // Held-out = training data projected afresh: close to the fitted coordinates.
    let h = table[2].held_out.unwrap().kl.mean;
    assert!((h - kl[2]).abs() <= 1e-3 * kl[0], "{h} vs {}", kl[2]);
}

#[test]
fn pca_squared_l2_is_the_discarded_singular_values_eckart_young() {
    // Eckart–Young: the rank-l truncated SVD leaves ‖B − U Uᵀ B‖²_F =
    // Σ_{a>l} σ_a², so the mean squared L2 over the n columns (distributions,
    // mass one) is that sum over n — on the raw linear reconstruction, not
    // on footnote 4's shifted one.
    let (d, n) = (12, 30);
    let data = common::low_rank_linear(9, d, n, 5);
    // Full rank on top: a small random perturbation keeps every column a distribution.
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    let data: Vec<f64> = data
        .chunks(d)
        .flat_map(|c| {
            let noisy: Vec<f64> = c.iter().map(|v| v + 0.02 * rng.random::<f64>()).collect();
            let total: f64 = noisy.iter().sum();
            noisy.into_iter().map(move |v| v / total)
        })
        .collect();
    let b = faer::Mat::from_fn(d, n, |i, j| data[j * d + i]);
    let sigma = b.singular_values().unwrap();
    let dist = Distributions::new(&data, d).unwrap();
    for l in 1..=6 {
        let model = Pca::params(l).fit(dist).unwrap();
        let errors =
            reconstruction_errors(&model, dist, Some(model.training_coordinates())).unwrap();
        let discarded: f64 = sigma[l..].iter().map(|s| s * s).sum::<f64>() / n as f64;
        assert!(
            (errors.l2.mean - discarded).abs() < 1e-10,
            "{l} bases: mean squared L2 {} but Σ discarded σ² / n = {discarded}",
            errors.l2.mean
        );
    }
}

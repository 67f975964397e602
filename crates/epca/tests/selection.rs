//! The model-selection helper: error tables on training and held-out data.

mod common;

use epca::{Distributions, Epca, ErrorRow, Pca, error_table};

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

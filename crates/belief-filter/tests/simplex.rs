//! Invariants of the exact filter on random valid sparse models (proptest):
//! predict (eq. 34) and update (eq. 35) keep beliefs on the simplex, the
//! likelihoods of eq. 36 sum to 1, and the update is Bayes' rule.

use belief_filter::{FilterError, filter};
use pomdp_model::{CsrMatrix, Pomdp, Space};
use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A random distribution over `n` outcomes with 1 to 4 non-zeros.
fn sparse_row(rng: &mut ChaCha8Rng, n: usize) -> Vec<(usize, f64)> {
    let k = rng.random_range(1..=n.min(4));
    let mut cols: Vec<usize> = (0..n).collect();
    for i in 0..k {
        let j = rng.random_range(i..n);
        cols.swap(i, j);
    }
    let w: Vec<f64> = (0..k).map(|_| rng.random_range(0.01..1.0)).collect();
    let total: f64 = w.iter().sum();
    cols[..k]
        .iter()
        .zip(&w)
        .map(|(&c, &x)| (c, x / total))
        .collect()
}

fn random_model(rng: &mut ChaCha8Rng, ns: usize, na: usize, nz: usize) -> Pomdp {
    let mut b = Pomdp::builder(
        Space::numbered(ns),
        Space::numbered(na),
        Space::numbered(nz),
    );
    for a in 0..na {
        let t = CsrMatrix::from_rows(ns, (0..ns).map(|_| sparse_row(rng, ns))).unwrap();
        let o = CsrMatrix::from_rows(nz, (0..ns).map(|_| sparse_row(rng, nz))).unwrap();
        b = b.transition(a, t).observation(a, o);
    }
    b.build().unwrap()
}

fn random_belief(rng: &mut ChaCha8Rng, ns: usize) -> Vec<f64> {
    let mut b = vec![0.0; ns];
    for (s, p) in sparse_row(rng, ns) {
        b[s] = p;
    }
    b
}

fn assert_on_simplex(b: &[f64]) -> Result<(), TestCaseError> {
    prop_assert!(b.iter().all(|&p| p.is_finite() && p >= 0.0), "{:?}", b);
    let sum: f64 = b.iter().sum();
    prop_assert!((sum - 1.0).abs() < 1e-12, "sums to {}", sum);
    Ok(())
}

proptest! {
    #[test]
    fn predict_and_update_stay_on_the_simplex(
        seed in any::<u64>(), ns in 1usize..30, na in 1usize..4, nz in 1usize..6
    ) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let m = random_model(&mut rng, ns, na, nz);
        let belief = random_belief(&mut rng, ns);
        let a = rng.random_range(0..na);
        let predicted = filter::predict(&m, &(), &belief, a).unwrap();
        assert_on_simplex(&predicted)?;
        let p = filter::observation_likelihoods(&m, &(), &predicted, a).unwrap();
        prop_assert!(p.iter().all(|&x| x >= 0.0));
        prop_assert!((p.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        for (z, &pz) in p.iter().enumerate() {
            match filter::update(&m, &(), &predicted, a, z) {
                Ok(posterior) => {
                    prop_assert!(pz > 0.0);
                    assert_on_simplex(&posterior)?;
                    // Bayes' rule, written out densely.
                    for (s, &q) in posterior.iter().enumerate() {
                        let bayes = predicted[s] * m.observation(a).get(s, z) / pz;
                        prop_assert!((q - bayes).abs() < 1e-12, "s {}: {} vs {}", s, q, bayes);
                    }
                }
                Err(FilterError::ImpossibleObservation { action, observation }) => {
                    prop_assert_eq!(pz, 0.0);
                    prop_assert_eq!((action, observation), (a, z));
                }
                Err(other) => prop_assert!(false, "unexpected error {}", other),
            }
        }
    }
}

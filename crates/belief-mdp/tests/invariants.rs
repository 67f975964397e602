//! Invariants of the belief MDP on random small POMDPs.

use belief_mdp::{BeliefMdp, IdentityCompressor};
use epca::Compressor;
use fvi::ContinuousMdp;
use pomdp_model::{CsrMatrix, Pomdp, Space};
use proptest::prelude::*;

const S: usize = 3;
const A: usize = 2;
const Z: usize = 3;

/// Rows of non-negative weights (some exactly zero) normalised to sum to one.
fn rows(n_rows: usize, n_cols: usize) -> impl Strategy<Value = CsrMatrix> {
    proptest::collection::vec(
        proptest::collection::vec(prop_oneof![Just(0.0), 0.01f64..1.0], n_cols),
        n_rows,
    )
    .prop_map(move |mut rows| {
        for row in &mut rows {
            if row.iter().all(|&w| w == 0.0) {
                row[0] = 1.0;
            }
            let total: f64 = row.iter().sum();
            row.iter_mut().for_each(|w| *w /= total);
        }
        CsrMatrix::from_rows(
            n_cols,
            rows.into_iter()
                .map(|r| r.into_iter().enumerate().collect::<Vec<_>>()),
        )
        .unwrap()
    })
}

fn model() -> impl Strategy<Value = Pomdp> {
    (
        proptest::collection::vec(rows(S, S), A),
        proptest::collection::vec(rows(S, Z), A),
        proptest::collection::vec(-5.0f64..5.0, S * A),
        prop_oneof![Just(1.0), 0.5f64..0.99],
    )
        .prop_map(|(t, o, r, gamma)| {
            let mut b = Pomdp::builder(Space::numbered(S), Space::numbered(A), Space::numbered(Z))
                .discount(gamma)
                .rewards(r);
            for (a, (t, o)) in t.into_iter().zip(o).enumerate() {
                b = b.transition(a, t).observation(a, o);
            }
            b.build().unwrap()
        })
}

proptest! {
    #[test]
    fn successors_form_a_distribution_of_beliefs(
        model in model(),
        x in proptest::collection::vec(-0.2f64..1.2, S - 1),
    ) {
        let c = IdentityCompressor::new(S).unwrap();
        let mdp = BeliefMdp::new(&model, &c).unwrap();
        let b = c.reconstruct(&x).unwrap();
        for a in 0..A {
            let m = mdp.action_model(&x, a).unwrap();
            let total: f64 = m.successors.iter().map(|(p, _)| p).sum::<f64>() + m.terminal_probability;
            prop_assert!((total - 1.0).abs() < 1e-9, "action {a} sums to {total}");
            prop_assert!(m.successors.iter().all(|(p, _)| *p > 0.0));
            // Eq. 32 on the reconstruction.
            let reward: f64 = (0..S).map(|s| model.reward(s, a) * b[s]).sum();
            prop_assert!((m.reward - reward).abs() < 1e-12);
            // Every successor is a belief (its coordinates reconstruct to a distribution
            // that is the coordinates' own belief).
            for (_, y) in &m.successors {
                let post = c.reconstruct(y).unwrap();
                prop_assert!(post.iter().all(|&q| q >= 0.0));
                prop_assert!((post[..S - 1].iter().zip(y).map(|(p, q)| (p - q).abs()).sum::<f64>()) < 1e-9);
            }
        }
    }
}

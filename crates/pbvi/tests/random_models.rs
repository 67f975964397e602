//! Properties on small random POMDPs, checked against the exact optimal
//! value found by enumerating every belief tree of a bounded horizon.

use pbvi::{BoundsParams, PerseusParams, solve, upper_bounds};
use pomdp_model::{CsrMatrix, Pomdp, Space};
use proptest::prelude::*;

/// Rows of `n` weights in [0, 1) with at least one positive entry, normalised.
fn rows(n_rows: usize, n_cols: usize) -> impl Strategy<Value = Vec<Vec<f64>>> {
    prop::collection::vec(
        prop::collection::vec(prop_oneof![Just(0.0), 0.05f64..1.0], n_cols),
        n_rows,
    )
    .prop_map(|rows| {
        rows.into_iter()
            .map(|mut r| {
                if r.iter().all(|&v| v == 0.0) {
                    r[0] = 1.0;
                }
                let sum: f64 = r.iter().sum();
                r.iter().map(|v| v / sum).collect()
            })
            .collect()
    })
}

fn matrix(rows: &[Vec<f64>]) -> CsrMatrix {
    let n_cols = rows[0].len();
    CsrMatrix::from_triplets(
        rows.len(),
        n_cols,
        rows.iter()
            .enumerate()
            .flat_map(|(i, r)| r.iter().enumerate().map(move |(j, &v)| (i, j, v))),
    )
    .unwrap()
}

/// A random POMDP with 2-3 states, 2 actions, 2 observations and γ in [0.3, 0.7].
fn random_pomdp() -> impl Strategy<Value = Pomdp> {
    (2usize..=3).prop_flat_map(|ns| {
        let (na, nz) = (2usize, 2usize);
        (
            prop::collection::vec(rows(ns, ns), na),
            prop::collection::vec(rows(ns, nz), na),
            prop::collection::vec(-10.0f64..10.0, ns * na),
            rows(1, ns),
            0.3f64..0.7,
        )
            .prop_map(move |(t, o, r, b0, gamma)| {
                let mut builder = Pomdp::builder(
                    Space::numbered(ns),
                    Space::numbered(na),
                    Space::numbered(nz),
                )
                .discount(gamma)
                .rewards(r)
                .initial_belief(b0[0].clone());
                for a in 0..na {
                    builder = builder
                        .transition(a, matrix(&t[a]))
                        .observation(a, matrix(&o[a]));
                }
                builder.build().unwrap()
            })
    })
}

/// The optimal `horizon`-step value at `belief` (zero after the horizon),
/// by enumerating every action and observation sequence.
fn exact_value(model: &Pomdp, belief: &[f64], horizon: usize) -> f64 {
    if horizon == 0 {
        return 0.0;
    }
    let ns = model.n_states();
    (0..model.n_actions())
        .map(|a| {
            let reward: f64 = (0..ns).map(|s| belief[s] * model.reward(s, a)).sum();
            let mut predicted = vec![0.0; ns];
            model.transition(a).left_mul_into(belief, &mut predicted);
            let future: f64 = (0..model.n_observations())
                .map(|z| {
                    let joint: Vec<f64> = (0..ns)
                        .map(|s| predicted[s] * model.observation(a).get(s, z))
                        .collect();
                    let p: f64 = joint.iter().sum();
                    if p <= 0.0 {
                        return 0.0;
                    }
                    let next: Vec<f64> = joint.iter().map(|v| v / p).collect();
                    p * exact_value(model, &next, horizon - 1)
                })
                .sum();
            reward + model.discount() * future
        })
        .fold(f64::NEG_INFINITY, f64::max)
}

const HORIZON: usize = 7;

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// The infinite-horizon V* lies within γ^H max|R| / (1 − γ) of the exact
    /// H-step value; Perseus's lower bound must lie below V*, its upper
    /// bound above, and every upper bound of `bounds` above too.
    #[test]
    fn bounds_bracket_the_exact_value(model in random_pomdp()) {
        let gamma = model.discount();
        let r_max = (0..model.n_states())
            .flat_map(|s| (0..model.n_actions()).map(move |a| (s, a)))
            .map(|(s, a)| model.reward(s, a).abs())
            .fold(0.0, f64::max);
        let tail = gamma.powi(HORIZON as i32) * r_max / (1.0 - gamma);
        let b0 = model.initial_belief().to_vec();
        let exact = exact_value(&model, &b0, HORIZON);
        let (v_low, v_high) = (exact - tail - 1e-9, exact + tail + 1e-9);

        let params = PerseusParams { max_iterations: 40, belief_steps: 100, ..Default::default() };
        let (solution, info) = solve(&model, &params).unwrap();
        let last = info.last();
        prop_assert!(last.lower <= last.upper + 1e-9, "{:?}", last);
        prop_assert!(last.lower <= v_high, "LB {} above V* ≤ {}", last.lower, v_high);
        prop_assert!(last.upper >= v_low, "UB {} below V* ≥ {}", last.upper, v_low);
        // After 40 backups of a γ ≤ 0.7 model both bounds are within a few
        // tails of V*: the test can tell a loose bound from a tight one.
        prop_assert!(last.lower >= v_low - 4.0 * tail - 1e-6, "LB {} far below {}", last.lower, v_low);

        let bounds = upper_bounds(&model, &BoundsParams::default()).unwrap();
        for belief in [b0.clone(), vec![1.0 / model.n_states() as f64; model.n_states()]] {
            let (f, q, m) = (bounds.fib_value(&belief), bounds.qmdp_value(&belief), bounds.mdp_value(&belief));
            prop_assert!(f <= q + 1e-9 && q <= m + 1e-9, "FIB {} QMDP {} MDP {}", f, q, m);
            prop_assert!(solution.lower_bound(&belief) <= f + 1e-9);
            prop_assert!(solution.upper_bound(&belief) <= f + 1e-9);
        }
        prop_assert!(bounds.fib_value(&b0) >= v_low);
    }
}

//! A ring of cells, a model of any size whose beliefs stay narrow: the
//! sparse alpha vectors' test and measuring model (also included by the
//! `storage` example and the bench with `#[path]`).

use pomdp_model::{CsrMatrix, Pomdp, Space};

/// A ring of `n` cells (γ = 0.95; `n` ≥ 16): "left"/"right" move one cell
/// with probability 0.9 (else stay), "stay" stays; the agent observes
/// whether it is at cell 0 (the only rewarded cell, +1 for staying there),
/// every move costs 0.1; it starts uniformly over the first 16 cells.
pub fn ring(n: usize) -> Pomdp {
    let mv = |d: usize| {
        CsrMatrix::from_triplets(
            n,
            n,
            (0..n).flat_map(move |s| [(s, (s + d) % n, 0.9), (s, s, 0.1)]),
        )
        .unwrap()
    };
    let stay = CsrMatrix::from_triplets(n, n, (0..n).map(|s| (s, s, 1.0))).unwrap();
    let seen =
        CsrMatrix::from_triplets(n, 2, (0..n).map(|s| (s, usize::from(s == 0), 1.0))).unwrap();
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

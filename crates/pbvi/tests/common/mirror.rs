//! A small corridor with the Wean corridor's difficulty (docs/wean.md): two
//! mirror-image starts that read the same, a goal that only one of them
//! is near, an opening that breaks the symmetry, γ = 1 and an `at_goal`
//! action that ends the episode. Included by the regression test and the
//! probing example with `#[path]`.

use pomdp_model::{CsrMatrix, Pomdp, Space};

/// Cells of the corridor.
pub const N: usize = 24;
/// The goal cell.
pub const GOAL: usize = 7;
/// The opening (the side sensor fires there, whatever the heading).
pub const DOOR: usize = 14;
/// Bins of the front reading (distance to the wall ahead, 3 cells a bin).
const BINS: usize = N.div_ceil(3);

/// State `h·N + i`: cell i, facing east (h = 0) or west (h = 1). Actions
/// forward, backward (one cell with 0.8, two with 0.1, else stay; walls
/// stop), `at_goal` (+100 at the goal cell, −100 elsewhere; ends the
/// episode: its row is b₀). Moves cost 1. Observation `2·bin + opening`:
/// the front bin right with 0.7, one bin off with 0.15 each side (folded
/// at the ends), the opening seen with 0.95 at [`DOOR`] and falsely with
/// 0.05 elsewhere. b₀: cells 4-6 facing east and their mirror images
/// 17-19 facing west, so the front reading never tells the two apart and
/// only the opening does.
pub fn mirror_corridor() -> Pomdp {
    let ns = 2 * N;
    let state = |h: usize, i: usize| h * N + i;
    let mut b0 = vec![0.0; ns];
    for i in 4..=6 {
        b0[state(0, i)] = 1.0 / 6.0;
        b0[state(1, N - 1 - i)] = 1.0 / 6.0;
    }
    let step = |i: usize, east: bool, k: usize| {
        if east {
            (i + k).min(N - 1)
        } else {
            i.saturating_sub(k)
        }
    };
    let mv = |forward: bool| {
        // Summed per cell (`from_triplets` keeps the last of duplicates).
        let mut t = std::collections::BTreeMap::new();
        for h in 0..2 {
            for i in 0..N {
                let east = (h == 0) == forward;
                let s = state(h, i);
                *t.entry((s, state(h, step(i, east, 1)))).or_insert(0.0) += 0.8;
                *t.entry((s, state(h, step(i, east, 2)))).or_insert(0.0) += 0.1;
                *t.entry((s, s)).or_insert(0.0) += 0.1;
            }
        }
        CsrMatrix::from_triplets(ns, ns, t.into_iter().map(|((s, s2), p)| (s, s2, p))).unwrap()
    };
    let reset = CsrMatrix::from_triplets(
        ns,
        ns,
        (0..ns).flat_map(|s| {
            b0.iter()
                .enumerate()
                .filter(|&(_, &p)| p > 0.0)
                .map(move |(s2, &p)| (s, s2, p))
                .collect::<Vec<_>>()
        }),
    )
    .unwrap();
    let mut o = Vec::new();
    for h in 0..2 {
        for i in 0..N {
            let ahead = if h == 0 { N - 1 - i } else { i };
            let bin = ahead / 3;
            let opening = if i == DOOR { 0.95 } else { 0.05 };
            let mut bins = [0.0; BINS];
            bins[bin] += 0.7;
            bins[bin.saturating_sub(1)] += 0.15;
            bins[(bin + 1).min(BINS - 1)] += 0.15;
            for (b, &p) in bins.iter().enumerate() {
                if p > 0.0 {
                    o.push((state(h, i), 2 * b + 1, p * opening));
                    o.push((state(h, i), 2 * b, p * (1.0 - opening)));
                }
            }
        }
    }
    let observe = CsrMatrix::from_triplets(ns, 2 * BINS, o).unwrap();
    let mut rewards = vec![0.0; ns * 3];
    for h in 0..2 {
        for i in 0..N {
            let s = state(h, i);
            rewards[s * 3] = -1.0;
            rewards[s * 3 + 1] = -1.0;
            rewards[s * 3 + 2] = if i == GOAL { 100.0 } else { -100.0 };
        }
    }
    Pomdp::builder(
        Space::numbered(ns),
        Space::numbered(3),
        Space::numbered(2 * BINS),
    )
    .discount(1.0)
    .transition(0, mv(true))
    .transition(1, mv(false))
    .transition(2, reset)
    .observation(0, observe.clone())
    .observation(1, observe.clone())
    .observation(2, observe)
    .rewards(rewards)
    .initial_belief(b0)
    .build()
    .unwrap()
}

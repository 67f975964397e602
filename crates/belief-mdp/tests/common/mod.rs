//! Shared test models.
#![allow(dead_code)] // each test binary uses a different subset

pub mod split;

use belief_filter::collect_beliefs;
use belief_mdp::support::SupportKind;
use belief_mdp::{
    BeliefMdp, Checked, EvaluationParams, IdentityCompressor, MdpGreedyExplorer, Plan, PlanParams,
    solve, support_averager,
};
use pomdp_model::{CsrMatrix, Pomdp, Space};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn names(v: &[&str]) -> Space {
    Space::named(v.iter().map(|s| s.to_string()).collect())
}

/// Tiger (Kaelbling, Littman & Cassandra 1998) with discount `discount`:
/// actions listen, open-left, open-right; listening is 85% accurate.
pub fn tiger(discount: f64) -> Pomdp {
    let uniform = CsrMatrix::from_rows(2, vec![vec![(0, 0.5), (1, 0.5)]; 2]).unwrap();
    let hear = CsrMatrix::from_rows(
        2,
        vec![vec![(0, 0.85), (1, 0.15)], vec![(0, 0.15), (1, 0.85)]],
    )
    .unwrap();
    Pomdp::builder(
        names(&["tiger-left", "tiger-right"]),
        names(&["listen", "open-left", "open-right"]),
        names(&["hear-left", "hear-right"]),
    )
    .discount(discount)
    .transition(0, CsrMatrix::identity(2))
    .transition(1, uniform.clone())
    .transition(2, uniform.clone())
    .observation(0, hear)
    .observation(1, uniform.clone())
    .observation(2, uniform)
    .rewards(vec![-1.0, -100.0, 10.0, -1.0, 10.0, -100.0])
    .build()
    .unwrap()
}

/// Checked evaluation parameters: `trials` trials of at most `horizon` steps.
pub fn trials(trials: usize, horizon: usize, seed: u64) -> Checked<EvaluationParams> {
    EvaluationParams {
        trials,
        horizon,
        seed,
    }
    .check()
    .unwrap()
}

/// `f` run on a rayon pool of `threads` threads.
pub fn on_threads<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(f)
}

/// Identity coordinates of 500 beliefs collected by the default explorer.
pub fn training(model: &Pomdp) -> Vec<Vec<f64>> {
    let mut explorer = MdpGreedyExplorer::new(model, 0.5).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let set = collect_beliefs(model, &mut explorer, 500, &mut rng).unwrap();
    (0..set.len())
        .map(|j| set.belief(j)[..1].to_vec())
        .collect()
}

/// `model` planned on a support of `kind` with `points` points, placed
/// among the [`training`] coordinates: the plan and its parameters.
pub fn plan(
    model: &Pomdp,
    mdp: &BeliefMdp<'_, Pomdp, IdentityCompressor>,
    kind: SupportKind,
    points: usize,
) -> (Plan, Checked<PlanParams>) {
    let settings = PlanParams::new(kind, points).check().unwrap();
    let averager =
        support_averager(&training(model), mdp.initial_coordinates(), &settings).unwrap();
    (solve(mdp, averager, &settings).unwrap(), settings)
}

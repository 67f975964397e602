//! What the map scenarios' tests share: the workspace root, the maps a test
//! runs on (the project's fixture and, when present, the shared CARMEN
//! map), and the drawing primitives and stored-file check of the fixtures.

// Each test file includes this module and uses a part of it.
#![allow(dead_code)]

use std::path::PathBuf;

use scenarios::maps::{OccupancyMap, read_map, to_text_map};
use scenarios::nav::NavProblem;
use scenarios::navigation::{
    NavEvaluation, NavHeuristic, NavPolicy, OnlineController, SupportMetric,
    collect_training_beliefs, evaluate_compressed, evaluate_heuristic,
};
use scenarios::toy::fit_epca;

/// The workspace root.
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// `fixtures/{fixture}`, and `../shared/data/maps/{shared}` when present.
pub fn maps(fixture: &str, shared: &str) -> Vec<(String, OccupancyMap)> {
    let mut maps = vec![(
        fixture.to_string(),
        read_map(root().join("fixtures").join(fixture)).unwrap(),
    )];
    let path = root().join("../shared/data/maps").join(shared);
    if path.exists() {
        maps.push((shared.to_string(), read_map(path).unwrap()));
    } else {
        eprintln!("{shared} not found: testing the fixture map only");
    }
    maps
}

/// Panics unless every transition and observation row of `pomdp` sums to
/// one within 1e-12; `name` says which model in the message.
pub fn assert_stochastic(pomdp: &pomdp_model::Pomdp, name: &str) {
    for a in 0..pomdp.n_actions() {
        for m in [pomdp.transition(a), pomdp.observation(a)] {
            for (r, _, v) in m.rows() {
                let sum: f64 = v.iter().sum();
                assert!(
                    (sum - 1.0).abs() < 1e-12,
                    "{name}: action {a} row {r} sums to {sum}"
                );
            }
        }
    }
}

/// The E-PCA lookahead controller with `bases` bases (beliefs collected
/// with seed 21, E-PCA seed 22) and the maximum-likelihood heuristic, both
/// evaluated on the same trials (seed 23) of `policy`: (E-PCA, ML).
pub fn epca_and_ml<P: NavProblem>(
    nav: &P,
    policy: &NavPolicy,
    bases: usize,
) -> (NavEvaluation, NavEvaluation) {
    let training = collect_training_beliefs(nav, policy, 21).unwrap();
    let epca = fit_epca(&training, bases, &policy.epca, 22, None).unwrap();
    let e = evaluate_compressed(
        nav,
        "epca",
        &epca,
        SupportMetric::Beliefs,
        &training,
        &[OnlineController::Lookahead],
        policy,
        23,
    )
    .unwrap()
    .remove(0);
    let ml = evaluate_heuristic(nav, NavHeuristic::Ml, &training, policy, 23).unwrap();
    (e, ml)
}

/// A drawing of 0.1 m cells, unknown (−1) until filled.
pub struct Drawing {
    w: usize,
    h: usize,
    cells: Vec<f32>,
}

impl Drawing {
    /// `w` × `h` unknown cells.
    pub fn new(w: usize, h: usize) -> Self {
        Self {
            w,
            h,
            cells: vec![-1.0; w * h],
        }
    }

    /// Sets cells (x0..x1, y0..y1 half-open) to `v` (0 free, 1 wall).
    pub fn fill(&mut self, x0: usize, x1: usize, y0: usize, y1: usize, v: f32) {
        for y in y0..y1 {
            for x in x0..x1 {
                self.cells[y * self.w + x] = v;
            }
        }
    }

    /// A free rectangle with a one-cell wall around it (walls never overwrite free cells).
    pub fn room(&mut self, x0: usize, x1: usize, y0: usize, y1: usize) {
        for y in y0 - 1..=y1 {
            for x in x0 - 1..=x1 {
                if self.cells[y * self.w + x] != 0.0 {
                    self.cells[y * self.w + x] = 1.0;
                }
            }
        }
        self.fill(x0, x1, y0, y1, 0.0);
    }

    /// The map at 0.1 m.
    pub fn into_map(self) -> OccupancyMap {
        OccupancyMap::new(self.w, self.h, 0.1, self.cells).expect("a valid drawing")
    }
}

/// Checks that `fixtures/{name}` is `drawn` (writing it first when
/// `BELIEFCOMP_WRITE_FIXTURES` is set) and returns the stored map.
pub fn stored_fixture(name: &str, drawn: &OccupancyMap) -> OccupancyMap {
    let path = root().join("fixtures").join(name);
    if std::env::var_os("BELIEFCOMP_WRITE_FIXTURES").is_some() {
        std::fs::write(&path, to_text_map(drawn)).unwrap();
    }
    let stored = read_map(&path).unwrap();
    assert_eq!(
        &stored, drawn,
        "regenerate with BELIEFCOMP_WRITE_FIXTURES=1"
    );
    stored
}

//! Models shared by the integration tests.

use std::path::PathBuf;

use pomdp_model::{CsrMatrix, Pomdp, Space};

/// Tiger (Kaelbling, Littman & Cassandra 1998): states tiger-left,
/// tiger-right; actions listen, open-left, open-right; listening is right
/// 85% of the time; opening resets the problem.
pub fn tiger(discount: f64) -> Pomdp {
    let reset =
        CsrMatrix::from_triplets(2, 2, [(0, 0, 0.5), (0, 1, 0.5), (1, 0, 0.5), (1, 1, 0.5)])
            .unwrap();
    let hear = CsrMatrix::from_triplets(
        2,
        2,
        [(0, 0, 0.85), (0, 1, 0.15), (1, 0, 0.15), (1, 1, 0.85)],
    )
    .unwrap();
    Pomdp::builder(Space::numbered(2), Space::numbered(3), Space::numbered(2))
        .discount(discount)
        .transition(0, CsrMatrix::identity(2))
        .transition(1, reset.clone())
        .transition(2, reset.clone())
        .observation(0, hear)
        .observation(1, reset.clone())
        .observation(2, reset)
        .rewards(vec![-1.0, -100.0, 10.0, -1.0, 10.0, -100.0])
        .initial_belief(vec![0.5, 0.5])
        .build()
        .unwrap()
}

/// `../shared/data/pomdp/NAME` from the workspace root, or `None` with a
/// printed reason when it is absent.
pub fn shared_model(name: &str) -> Option<Pomdp> {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../../shared/data/pomdp")
        .join(name);
    if !path.exists() {
        eprintln!("skipping {name}: {} is absent", path.display());
        return None;
    }
    Some(pomdp_model::load(&path).unwrap())
}

//! Models shared by the integration tests.

use std::path::PathBuf;

use pomdp_model::Pomdp;

/// Tiger (Kaelbling, Littman & Cassandra 1998) with γ = 0.95, from
/// `fixtures/tiger.pomdp`: states tiger-left, tiger-right; actions listen,
/// open-left, open-right; listening is right 85% of the time; opening resets
/// the problem.
pub fn tiger() -> Pomdp {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/tiger.pomdp");
    pomdp_model::format::read_pomdp_file(path).expect("the fixture parses")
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

//! The reduced map `fixtures/people-room.map` (docs/people.md, "A reduced
//! map"): a corridor with a room beside the robot's start, the case of the
//! paper's Figure 20 where driving to the maximum-likelihood cell is bad.

use belief_mdp::EvaluationParams;
use scenarios::people::{
    MostLikely, PeopleExperiment, PeopleFinding, fully_observed_time, time_to_find,
};

fn room() -> (PeopleFinding, PeopleExperiment) {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let text = std::fs::read_to_string(root.join("fixtures/people-room.toml")).unwrap();
    let settings = PeopleExperiment::from_toml(&text).unwrap();
    let map = scenarios::maps::read_map(root.join("fixtures/people-room.map")).unwrap();
    (
        PeopleFinding::new(&map, settings.problem.clone()).unwrap(),
        settings,
    )
}

#[test]
fn the_room_map_is_a_few_hundred_cells_seen_from_some_pose() {
    let (m, _) = room();
    assert!(
        (300..=1000).contains(&m.n_cells()),
        "{} person cells",
        m.n_cells()
    );
    let unseen = (0..m.n_cells())
        .filter(|&s| m.layout().seen_from(s).is_empty())
        .count();
    assert_eq!(unseen, 0, "cells no pose sees");
}

/// The map shows the paper's case: on the fixture's own trials (its
/// number, horizon and the reproduce command's trial seed 2005 + 2) the
/// MDP heuristic's mean time to find is more than 1.5 times the fully
/// observable bound, the 95% CIs disjoint.
#[test]
fn the_mdp_heuristic_is_far_from_the_fully_observable_bound_on_the_room_map() {
    let (m, s) = room();
    let eval = EvaluationParams {
        trials: s.policy.trials,
        horizon: s.policy.horizon,
        seed: 2005 + 2,
    }
    .check()
    .unwrap();
    let bound = fully_observed_time(&m, &eval);
    let mdp = time_to_find(&m, "mdp", 0, || MostLikely::new(&m), &eval).unwrap();
    assert_eq!(mdp.found_rate, 1.0, "{mdp:?}");
    assert!(
        mdp.ci95.0 > bound.ci95.1 && mdp.mean_time > 1.5 * bound.mean_time,
        "mdp {mdp:?} vs bound {bound:?}"
    );
}

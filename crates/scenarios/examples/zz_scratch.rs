//! scratch
use belief_mdp::{EvaluationParams, evaluate};
use scenarios::people::*;
fn main() {
    let map = scenarios::maps::read_map("../shared/data/maps/thickwean.map").unwrap();
    let text = std::fs::read_to_string("fixtures/people.toml").unwrap();
    let c = PeopleConfig::from_toml(&text).unwrap();
    let t = std::time::Instant::now();
    let m = PeopleFinding::new(&map, c).unwrap();
    let l = m.layout();
    let nnz: usize = (0..l.nodes().len()).map(|u| l.visible(u).len()).sum();
    let unseen = (0..m.n_cells())
        .filter(|&s| l.seen_from(s).is_empty())
        .count();
    println!(
        "build {:?}: cells {} nodes {} nnz {} unseen {}",
        t.elapsed(),
        m.n_cells(),
        l.nodes().len(),
        nnz,
        unseen
    );
    let params = EvaluationParams {
        trials: 200,
        horizon: 600,
        seed: 7,
    }
    .check()
    .unwrap();
    let t = std::time::Instant::now();
    let ft: Vec<_> = (0..200)
        .map(|i| fully_observed_trial(&m, 7, i, 600))
        .collect();
    let found = ft.iter().flatten().count();
    println!(
        "fully {:?} found {} mean {}",
        t.elapsed(),
        found,
        ft.iter().flatten().sum::<usize>() as f64 / found as f64
    );
    for name in ["ml", "closest", "densest"] {
        let t = std::time::Instant::now();
        let e = match name {
            "ml" => evaluate(&m, || MostLikely::new(&m), &params),
            "closest" => evaluate(&m, || Closest::new(&m, 0.1), &params),
            _ => evaluate(&m, || Densest::new(&m), &params),
        }
        .unwrap();
        let found = e.trials.iter().filter(|t| t.ended).count();
        println!(
            "{name} {:?} mean {} ci {:?} found {found}",
            t.elapsed(),
            -e.mean,
            e.ci95
        );
    }
}

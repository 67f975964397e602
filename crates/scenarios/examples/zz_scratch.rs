//! scratch
use belief_mdp::support::compress_beliefs;
use belief_mdp::{BeliefMdp, EvaluationParams, VisibleBeliefMdp};
use scenarios::people::*;
use scenarios::toy::{fit_epca, fit_pca};
use std::time::Instant;
fn main() {
    let per_pose: usize = std::env::args().nth(1).map_or(30, |s| s.parse().unwrap());
    let map = scenarios::maps::read_map("../shared/data/maps/thickwean.map").unwrap();
    let text = std::fs::read_to_string("fixtures/people.toml").unwrap();
    let c = PeopleConfig::from_toml(&text).unwrap();
    let m = PeopleFinding::new(&map, c).unwrap();
    let t = Instant::now();
    let b = collect_people_beliefs(&m, 500, 100, 1).unwrap();
    println!("collect {:?} distinct {}", t.elapsed(), b.distinct());
    let t = Instant::now();
    let settings: scenarios::toy::EpcaSettings =
        toml::from_str("max_iterations = 100\ntolerance = 1e-7\nrestarts = 1").unwrap();
    let e = fit_epca(&b, 6, &settings, 2, None).unwrap();
    println!("epca {:?}", t.elapsed());
    let t = Instant::now();
    let p = fit_pca(&b, 40).unwrap();
    println!("pca {:?}", t.elapsed());
    let params = EvaluationParams {
        trials: 100,
        horizon: 400,
        seed: 7,
    }
    .check()
    .unwrap();
    for (name, which) in [("epca", 0), ("pca", 1)] {
        let t = Instant::now();
        macro_rules! go {
            ($comp:expr) => {{
                let mdp = BeliefMdp::new(&m, $comp).unwrap();
                let training = compress_beliefs($comp, &b).unwrap();
                println!("{name} compress {:?}", t.elapsed());
                let (support, plan) = plan_people(&mdp, &training, per_pose, &|_| {}).unwrap();
                println!(
                    "{name} plan {:?} build {} solve {} stop {:?} points {}",
                    t.elapsed(),
                    plan.build_seconds,
                    plan.solve_seconds,
                    plan.solution.info.stop,
                    plan.solution.values.len()
                );
                let vmdp = VisibleBeliefMdp::new(&mdp, &support).unwrap();
                let t = Instant::now();
                let row =
                    compressed_time_to_find(&vmdp, &plan.solution.values, name, &params).unwrap();
                println!("{name} eval {:?} {:?}", t.elapsed(), row);
            }};
        }
        if which == 0 { go!(&e) } else { go!(&p) }
    }
}

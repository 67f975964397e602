//! Scratch probe of the Longwood headed problem (issue 13): training-belief
//! statistics, the E-PCA plan and its trials beside ML, with times.
//! Settings from environment variables (see `env_or` calls).

use std::time::Instant;

use scenarios::longwood::LongwoodExperiment;
use scenarios::maps::read_map;
use scenarios::nav::{HeadedNavigation, NavProblem};
use scenarios::navigation::{
    Ending, NavEvaluation, NavHeuristic, OnlineController, SupportMetric, collect_training_beliefs,
    evaluate_compressed, evaluate_heuristic,
};
use scenarios::toy::fit_epca;

fn env_or<T: std::str::FromStr>(name: &str, default: T) -> T {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

fn summary(e: &NavEvaluation) -> String {
    format!(
        "{:12} {:8.1} [{:8.1}, {:8.1}] goal {:5.1}% wrong {:5.1}% undecl {:5.1}% motions {:6.1} goal-dist {:5.2} wall {:4.2} V0 {:?} secs {:?}",
        e.controller,
        e.mean_reward,
        e.ci95.0,
        e.ci95.1,
        100.0 * e.share(Ending::Goal),
        100.0 * e.share(Ending::WrongPlace),
        100.0 * e.share(Ending::Undeclared),
        e.mean_motions(),
        e.mean_goal_distance(),
        e.mean_wall_distance(),
        e.planned_value,
        e.seconds,
    )
}

/// Probe controller: random motion w.p. `explore`, `at_goal` once
/// P(goal) >= `threshold`, else the MDP action at the most likely state
/// (a random motion when that action is `at_goal`).
#[derive(Clone)]
struct MlSeeker {
    mdp: std::sync::Arc<scenarios::mdp::MdpSolution>,
    goal: Vec<bool>,
    motions: &'static [usize],
    at_goal: usize,
    explore: f64,
    threshold: f64,
}

impl belief_filter::Controller<()> for MlSeeker {
    fn act(&mut self, _: &(), belief: &[f64], rng: &mut dyn rand::RngCore) -> usize {
        use rand::Rng;
        if rng.random::<f64>() < self.explore {
            return self.motions[rng.random_range(0..self.motions.len())];
        }
        let g: f64 = belief
            .iter()
            .zip(&self.goal)
            .filter(|(_, g)| **g)
            .map(|(p, _)| p)
            .sum();
        if g >= self.threshold {
            return self.at_goal;
        }
        let s = (0..belief.len())
            .max_by(|&a, &b| belief[a].total_cmp(&belief[b]).then(b.cmp(&a)))
            .unwrap();
        let a = self.mdp.action(s);
        if a == self.at_goal {
            self.motions[rng.random_range(0..self.motions.len())]
        } else {
            a
        }
    }
}

fn main() {
    let root = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    let config: String = env_or(
        "CONFIG",
        root.join("fixtures/longwood.toml").display().to_string(),
    );
    let mut s = LongwoodExperiment::from_toml(&std::fs::read_to_string(config).unwrap()).unwrap();
    let map_path: String = env_or(
        "MAP",
        root.join("../shared/data/maps/longwood.map")
            .display()
            .to_string(),
    );
    s.model.cells.resolution = env_or("RES", s.model.cells.resolution);
    let p = &mut s.policy;
    p.beliefs = env_or("BELIEFS", p.beliefs);
    p.grid_points = env_or("GRID", p.grid_points);
    p.trials = env_or("TRIALS", p.trials);
    p.table2_trials = env_or("TRIALS", 2);
    p.horizon = env_or("HORIZON", p.horizon);
    p.collect_horizon = env_or("COLLECT_H", p.collect_horizon);
    p.explore_probability = env_or("EXPLORE", p.explore_probability);
    p.declare_threshold = env_or("DECLARE", p.declare_threshold);
    p.observation_floor = env_or("FLOOR", p.observation_floor);
    p.epca.max_iterations = env_or("EPCA_IT", p.epca.max_iterations);
    if std::env::var("CAP").as_deref() == Ok("residual") {
        p.cap = scenarios::navigation::ValueCap::Residual;
    }
    if std::env::var("CAP").as_deref() == Ok("min") {
        p.cap = scenarios::navigation::ValueCap::Min;
    }
    p.declare_ends_episode = std::env::var("ENDS").is_ok();
    p.value_floor = std::env::var("VFLOOR").is_ok();
    p.neighbours = env_or("K", p.neighbours);
    if std::env::var("COLLECTOR").as_deref() == Ok("ml") {
        p.collector_motion = scenarios::navigation::CollectorMotion::Ml;
    }
    let map = read_map(&map_path).unwrap();
    let t = Instant::now();
    let nav = HeadedNavigation::new(&map, s.model.clone()).unwrap();
    eprintln!(
        "states {} built in {:.1}s",
        nav.pomdp().n_states(),
        t.elapsed().as_secs_f64()
    );
    if std::env::var("MAPDUMP").is_ok() {
        let m = nav.map();
        for y in (0..m.height()).rev() {
            let row: String = (0..m.width())
                .map(|x| {
                    let i = nav.cells().number_of(x, y);
                    match i {
                        Some(i) if nav.is_goal_place(i) => 'G',
                        Some(_) => '.',
                        None => '#',
                    }
                })
                .collect();
            eprintln!("{y:3} {row}");
        }
        return;
    }
    let t = Instant::now();
    let training = collect_training_beliefs(&nav, &s.policy, 2007).unwrap();
    let goal_mass: Vec<f64> = (0..training.len())
        .map(|j| {
            let b = training.belief(j);
            (0..b.len())
                .filter(|&x| nav.is_goal_state(x))
                .map(|x| b[x])
                .sum()
        })
        .collect();
    let count = |th: f64| goal_mass.iter().filter(|&&m| m >= th).count();
    let dist = scenarios::nav::Distances::new(&nav);
    // Expected goal distance of each training belief, in deciles.
    let mut ed: Vec<f64> = (0..training.len())
        .map(|j| {
            let b = training.belief(j);
            (0..b.len())
                .map(|x| b[x] * dist.goal[nav.place_of(x)])
                .sum()
        })
        .collect();
    ed.sort_by(f64::total_cmp);
    eprintln!(
        "collected {} in {:.1}s; goal mass >=0.5: {}, >=0.8: {}, max {:.3}; expected goal distance quantiles {:?}",
        training.len(),
        t.elapsed().as_secs_f64(),
        count(0.5),
        count(0.8),
        goal_mass.iter().copied().fold(0.0, f64::max),
        (0..=10)
            .map(|k| (ed[(k * (ed.len() - 1)) / 10] * 10.0).round() / 10.0)
            .collect::<Vec<_>>()
    );
    let t = Instant::now();
    let epca = fit_epca(&training, s.policy.bases, &s.policy.epca, 2008, None).unwrap();
    eprintln!("epca fit {:.1}s", t.elapsed().as_secs_f64());
    let ml = evaluate_heuristic(&nav, NavHeuristic::Ml, &training, &s.policy, 2009).unwrap();
    eprintln!("{}", summary(&ml));
    let seek: Vec<f64> = if std::env::var("SKIP_SEEK").is_ok() {
        vec![]
    } else {
        vec![0.5, 0.7, 0.8, 0.9]
    };
    for th in seek {
        let proto = MlSeeker {
            mdp: scenarios::navigation::nav_mdp(&nav).unwrap(),
            goal: (0..nav.pomdp().n_states())
                .map(|x| nav.is_goal_state(x))
                .collect(),
            motions: nav.motions(),
            at_goal: nav.at_goal(),
            explore: 0.0,
            threshold: th,
        };
        let trials =
            scenarios::navigation::run_trials(&nav, || proto.clone(), s.policy.trial_params(2009))
                .unwrap();
        eprintln!(
            "{}",
            summary(&NavEvaluation::new(&format!("mlseek{th}"), None, trials))
        );
    }
    if std::env::var("TRACE").is_ok() {
        trace(&nav, &epca, &training, &s.policy);
        return;
    }
    if std::env::var("SKIP_EPCA").is_ok() {
        return;
    }
    let t = Instant::now();
    let rows = evaluate_compressed(
        &nav,
        "epca",
        &epca,
        SupportMetric::Beliefs,
        &training,
        if std::env::var("TABLE2").is_ok() {
            &[OnlineController::Table2]
        } else {
            &[OnlineController::Lookahead]
        },
        &s.policy,
        2009,
    )
    .unwrap();
    let steps: usize = rows[0].trials.iter().map(|t| t.positions.len()).sum();
    eprintln!(
        "{}\n  {} steps, {:.1}s",
        summary(&rows[0]),
        steps,
        t.elapsed().as_secs_f64()
    );
}

fn trace<C: epca::Compressor + Clone + 'static>(
    nav: &HeadedNavigation,
    compressor: &C,
    training: &belief_filter::BeliefSet,
    settings: &scenarios::navigation::NavPolicy,
) {
    use belief_filter::GenerativeModel;
    use belief_mdp::support::{SupportKind, compress_beliefs};
    use belief_mdp::*;
    let t = Instant::now();
    let mdp = BeliefMdp::new(nav.pomdp(), compressor)
        .unwrap()
        .with_observation_floor(settings.observation_floor)
        .unwrap()
        .with_ending_actions(&[nav.at_goal()])
        .unwrap();
    let coordinates = compress_beliefs(compressor, training).unwrap();
    let plan_params = PlanParams::new(SupportKind::Training, settings.grid_points)
        .check()
        .unwrap();
    let averager = support_averager(&coordinates, mdp.initial_coordinates(), &plan_params).unwrap();
    let knn = BeliefKnn::new(compressor, averager.points(), settings.neighbours).unwrap();
    let q = belief_filter::mdp::mdp_q(
        nav.pomdp(),
        nav.pomdp().discount(),
        belief_filter::mdp::Resets::EndEpisode,
        &Default::default(),
    )
    .unwrap()
    .0;
    let plan = solve_capped_with(&mdp, knn, &q, CapRule::Residual, &plan_params, &|| {}).unwrap();
    let SupportAverager::Belief(knn) = &plan.averager else {
        unreachable!()
    };
    let v = plan.values();
    let resid: Vec<f64> = (0..v.len())
        .map(|j| v[j] - q.value(knn.belief(j)))
        .collect();
    let pv = |b: &[f64]| -> f64 {
        let u = q.value(b);
        (u + knn.value_of_belief(b, &resid)).min(u)
    };
    let goal: Vec<bool> = (0..nav.pomdp().n_states())
        .map(|x| nav.is_goal_state(x))
        .collect();
    let gm = |b: &[f64]| -> f64 {
        b.iter()
            .zip(&goal)
            .filter(|(_, g)| **g)
            .map(|(p, _)| p)
            .sum()
    };
    let mut vs: Vec<f64> = v.to_vec();
    vs.sort_by(f64::total_cmp);
    eprintln!(
        "plan {:.1}s, {} points, V quantiles {:?}",
        t.elapsed().as_secs_f64(),
        v.len(),
        (0..=10)
            .map(|k| vs[k * (vs.len() - 1) / 10].round())
            .collect::<Vec<_>>()
    );
    for (j, &vj) in v.iter().enumerate() {
        let b = knn.belief(j);
        if gm(b) > 0.5 {
            eprintln!(
                "  support {j}: P(goal) {:.3} V {:.1} U {:.1}",
                gm(b),
                vj,
                q.value(b)
            );
        }
    }
    let pomdp = nav.pomdp();
    let dist = scenarios::nav::Distances::new(nav);
    let mut rng = belief_mdp::trial_rng(2009, 0);
    let ((), mut state) = pomdp.sample_initial(&mut rng);
    let mut belief = pomdp.initial_belief().to_vec();
    let gamma = pomdp.discount();
    for step in 0..settings.horizon.min(60) {
        let mut qs = Vec::new();
        for a in 0..pomdp.n_actions() {
            let tr = mdp.exact_transition(&(), &belief, a).unwrap();
            let future: f64 = tr
                .successors
                .iter()
                .map(|s| s.probability * pv(&s.coordinates))
                .sum();
            qs.push((tr.reward + gamma * future, tr.successors.len()));
        }
        let a = (0..qs.len()).fold(0, |best, a| if qs[a].0 > qs[best].0 { a } else { best });
        let here = pv(&belief);
        eprintln!(
            "step {step:3} true ({:?} h{}) goal-dist {:.1} P(goal) {:.3} V(nn) {:.1} Q {:?} -> {a}",
            nav.cell_of(state),
            nav.pose_of(state).1,
            dist.goal[nav.place_of(state)],
            gm(&belief),
            here,
            qs.iter()
                .map(|q| ((q.0 * 10.0).round() / 10.0, q.1))
                .collect::<Vec<_>>()
        );
        let outcome = pomdp.step(&(), state, a, &mut rng);
        if a == nav.at_goal() {
            break;
        }
        belief = belief_filter::filter::step(pomdp, &(), &belief, a, outcome.observation)
            .unwrap()
            .1;
        state = outcome.hidden;
    }
}

//! Figures 2 and 18: controllers on the headed Longwood problem over the
//! same seeded trials, with the true path of every trial kept, so the
//! report can measure how "coastal" each controller is (its mean distance
//! to the nearest wall) and how close it ends to the goal.

use std::sync::Arc;

use belief_filter::{BeliefSet, Controller, GenerativeModel, collect_beliefs, filter};
use belief_mdp::support::{SupportKind, compress_beliefs};
use belief_mdp::{
    BeliefMdp, CompressedController, CompressedModelController, PlanParams, solve,
    support_averager, trial_rng,
};
use epca::Compressor;
use fvi::Averager;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::ScenarioError;
use crate::heuristics::{
    Amdp, AmdpController, AmdpParams, EntropyController, ExplorationController, MlController,
};
use crate::longwood::LongwoodPolicy;
use crate::mdp::{MdpSolution, ValueIteration, solve_mdp};
use crate::nav::{HEADED_AT_GOAL, HEADED_FORWARD, HeadedNavigation, TURN_LEFT, TURN_RIGHT};
use crate::wean::Ending;

/// Training beliefs: with probability `explore_probability` a uniformly
/// random motion, otherwise the MDP action of the most likely state;
/// exact filtering, restarting from b₀ at every `at_goal`.
pub fn collect_headed_beliefs(
    nav: &HeadedNavigation,
    settings: &LongwoodPolicy,
    seed: u64,
) -> Result<BeliefSet, ScenarioError> {
    let mdp = headed_mdp(nav)?;
    let motions = vec![HEADED_FORWARD, TURN_LEFT, TURN_RIGHT];
    let mut controller = ExplorationController::new(mdp, settings.explore_probability, motions)?;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    Ok(collect_beliefs(
        nav.pomdp(),
        &mut controller,
        settings.beliefs,
        &mut rng,
    )?)
}

/// The fully observed MDP of the headed problem: its policy is the
/// shortest path to the goal (every motion costs 1), then `at_goal`.
pub fn headed_mdp(nav: &HeadedNavigation) -> Result<Arc<MdpSolution>, ScenarioError> {
    Ok(Arc::new(solve_mdp(nav.pomdp(), ValueIteration::default())?))
}

/// Distances on the headed problem's map, in metres.
#[derive(Debug, Clone)]
pub struct Distances {
    /// Per cell number: centre to the centre of the nearest cell that is
    /// not free (off-map counts as a wall), less half a cell (to its face).
    pub wall: Vec<f64>,
    /// Per cell number: centre to the goal point.
    pub goal: Vec<f64>,
}

impl Distances {
    /// Computes both for every cell of `nav`.
    pub fn new(nav: &HeadedNavigation) -> Self {
        let map = nav.map();
        let res = map.resolution();
        let (w, h) = (map.width() as i64, map.height() as i64);
        let blocked: Vec<(i64, i64)> = (-1..=h)
            .flat_map(|y| (-1..=w).map(move |x| (x, y)))
            .filter(|&(x, y)| !map.is_free(x, y))
            .collect();
        let [gx, gy] = nav.config().goal;
        let (wall, goal) = nav
            .cells()
            .cells()
            .iter()
            .map(|&(x, y)| {
                let (x, y) = (x as i64, y as i64);
                let nearest = blocked
                    .iter()
                    .map(|&(bx, by)| (((bx - x).pow(2) + (by - y).pow(2)) as f64).sqrt())
                    .fold(f64::INFINITY, f64::min);
                let (cx, cy) = map.cell_centre(x as usize, y as usize);
                (((nearest - 0.5) * res).max(0.0), (cx - gx).hypot(cy - gy))
            })
            .unzip();
        Self { wall, goal }
    }
}

/// One trial: its return, how it ended and the true path.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HeadedTrial {
    /// Total reward (γ = 1).
    pub reward: f64,
    /// How it ended.
    pub ending: Ending,
    /// The true state at every step, the start first.
    pub states: Vec<u32>,
    /// Distance (m) from the final true cell to the goal point.
    pub goal_distance: f64,
    /// Mean over the path's cells of their distance (m) to the nearest wall.
    pub wall_distance: f64,
    /// Trial 0 only (for the figures): every [`PARTICLE_EVERY`] steps and
    /// at the end, [`PARTICLES`] states drawn from the exact belief (on a
    /// random stream of their own, so the trial is the same with or without).
    pub particles: Vec<(u32, Vec<u32>)>,
}

/// Steps between the particle snapshots of trial 0.
pub const PARTICLE_EVERY: usize = 15;
/// Particles per snapshot.
pub const PARTICLES: usize = 200;

/// Every trial of one controller and its summary.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HeadedEvaluation {
    /// `epca`, `epca-table2`, `mdp`, `amdp` or `entropy`.
    pub controller: String,
    /// Bases of a compressed controller.
    pub bases: Option<usize>,
    /// The trials, in trial order.
    pub trials: Vec<HeadedTrial>,
    /// Mean reward.
    pub mean_reward: f64,
    /// Sample standard deviation of the reward.
    pub std_reward: f64,
    /// 95% confidence interval of the mean (mean ± 1.96 σ/√n).
    pub ci95: (f64, f64),
    /// Support points of the belief MDP (compressed controllers only).
    pub support_points: Option<usize>,
    /// Compressions that failed during the trials (compressed controllers only).
    pub compression_failures: Option<usize>,
}

impl HeadedEvaluation {
    fn new(controller: &str, bases: Option<usize>, trials: Vec<HeadedTrial>) -> Self {
        let n = trials.len() as f64;
        let mean = trials.iter().map(|t| t.reward).sum::<f64>() / n;
        let var = trials
            .iter()
            .map(|t| (t.reward - mean).powi(2))
            .sum::<f64>()
            / (n - 1.0).max(1.0);
        let half = 1.96 * var.sqrt() / n.sqrt();
        Self {
            controller: controller.to_string(),
            bases,
            trials,
            mean_reward: mean,
            std_reward: var.sqrt(),
            ci95: (mean - half, mean + half),
            support_points: None,
            compression_failures: None,
        }
    }

    /// The share of trials that ended this way.
    pub fn share(&self, ending: Ending) -> f64 {
        self.trials.iter().filter(|t| t.ending == ending).count() as f64 / self.trials.len() as f64
    }

    fn mean(&self, f: impl Fn(&HeadedTrial) -> f64) -> f64 {
        self.trials.iter().map(f).sum::<f64>() / self.trials.len() as f64
    }

    /// Mean number of actions before the end (the declaration counts).
    pub fn mean_motions(&self) -> f64 {
        self.mean(|t| (t.states.len() - 1) as f64)
    }

    /// Mean distance (m) from the final true cell to the goal.
    pub fn mean_goal_distance(&self) -> f64 {
        self.mean(|t| t.goal_distance)
    }

    /// Mean over trials of the mean distance (m) to the nearest wall along the path.
    pub fn mean_wall_distance(&self) -> f64 {
        self.mean(|t| t.wall_distance)
    }

    /// The `policy.csv` header: the toy's columns, the Wean corridor's, then this problem's.
    pub const CSV_HEADER: &'static str = "controller,bases,trials,mean_reward,std_reward,ci95_low,ci95_high,\
         goal_rate,wrong_place_rate,undeclared_rate,mean_motions,mean_goal_distance,mean_wall_distance";

    /// One `policy.csv` line (no newline).
    pub fn to_csv_line(&self) -> String {
        format!(
            "{},{},{},{:e},{:e},{:e},{:e},{},{},{},{},{},{}",
            self.controller,
            self.bases.map(|b| b.to_string()).unwrap_or_default(),
            self.trials.len(),
            self.mean_reward,
            self.std_reward,
            self.ci95.0,
            self.ci95.1,
            self.share(Ending::Goal),
            self.share(Ending::WrongPlace),
            self.share(Ending::Undeclared),
            self.mean_motions(),
            self.mean_goal_distance(),
            self.mean_wall_distance()
        )
    }
}

/// Runs `trials` trials with controllers from `factory`, in parallel, trial
/// i on random stream i of `seed` (the same trials for every controller):
/// the true state is drawn from b₀, then each step the controller acts on
/// the exact belief, the model is simulated and the belief filtered, until
/// `at_goal` or the horizon.
pub fn run_headed_trials<K, F>(
    nav: &HeadedNavigation,
    distances: &Distances,
    factory: F,
    trials: usize,
    horizon: usize,
    seed: u64,
) -> Result<Vec<HeadedTrial>, ScenarioError>
where
    K: Controller<()>,
    F: Fn() -> K + Sync,
{
    (0..trials)
        .into_par_iter()
        .map(|i| {
            let mut controller = factory();
            one_trial(nav, distances, &mut controller, horizon, seed, i)
        })
        .collect()
}

/// Trial `trial` of stream `seed` with `controller`.
fn one_trial(
    nav: &HeadedNavigation,
    distances: &Distances,
    controller: &mut dyn Controller<()>,
    horizon: usize,
    seed: u64,
    trial: usize,
) -> Result<HeadedTrial, ScenarioError> {
    let pomdp = nav.pomdp();
    let mut rng = trial_rng(seed, trial);
    let ((), mut state) = pomdp.sample_initial(&mut rng);
    let mut belief = pomdp.initial_belief().to_vec();
    controller.reset();
    let mut states = vec![state as u32];
    let mut particles = Vec::new();
    let mut particle_rng = trial_rng(seed ^ 0x9e37_79b9_7f4a_7c15, trial);
    let mut snapshot = |step: usize, belief: &[f64]| {
        if trial == 0 {
            particles.push((step as u32, sample_states(belief, &mut particle_rng)));
        }
    };
    let mut reward = 0.0;
    let mut ending = Ending::Undeclared;
    for step in 0..horizon {
        if step % PARTICLE_EVERY == 0 {
            snapshot(step, &belief);
        }
        let action = controller.act(&(), &belief, &mut rng);
        let outcome = pomdp.step(&(), state, action, &mut rng);
        reward += outcome.reward;
        if action == HEADED_AT_GOAL {
            ending = if nav.is_goal_state(state) {
                Ending::Goal
            } else {
                Ending::WrongPlace
            };
            states.push(state as u32);
            break;
        }
        belief = filter::step(pomdp, &(), &belief, action, outcome.observation)?.1;
        state = outcome.hidden;
        states.push(state as u32);
    }
    snapshot(states.len() - 1, &belief);
    let cell = |s: u32| nav.pose_of(s as usize).0;
    let last = cell(*states.last().unwrap_or(&0));
    let wall_distance =
        states.iter().map(|&s| distances.wall[cell(s)]).sum::<f64>() / states.len() as f64;
    Ok(HeadedTrial {
        reward,
        ending,
        states,
        goal_distance: distances.goal[last],
        wall_distance,
        particles,
    })
}

/// [`PARTICLES`] states drawn from `belief` (inverse CDF on sorted uniforms).
fn sample_states(belief: &[f64], rng: &mut ChaCha8Rng) -> Vec<u32> {
    let mut u: Vec<f64> = (0..PARTICLES).map(|_| rng.random::<f64>()).collect();
    u.sort_by(f64::total_cmp);
    let mut out = Vec::with_capacity(PARTICLES);
    let (mut cum, mut s) = (0.0, 0);
    for v in u {
        while s + 1 < belief.len() && cum + belief[s] < v {
            cum += belief[s];
            s += 1;
        }
        out.push(s as u32);
    }
    out
}

/// The heuristic controllers of Figure 18 by name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum HeadedHeuristic {
    /// The conventional planner: the MDP's shortest-path action in the most likely state.
    Mdp,
    /// The augmented MDP (Roy & Thrun 1999).
    Amdp,
    /// The entropy heuristic (Cassandra, Kaelbling & Kurien 1996).
    Entropy,
}

impl HeadedHeuristic {
    /// The name in `policy.csv`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Mdp => "mdp",
            Self::Amdp => "amdp",
            Self::Entropy => "entropy",
        }
    }
}

/// A heuristic over the seeded trials; `training` feeds the AMDP's model.
pub fn evaluate_headed_heuristic(
    nav: &HeadedNavigation,
    distances: &Distances,
    heuristic: HeadedHeuristic,
    training: &BeliefSet,
    settings: &LongwoodPolicy,
    seed: u64,
) -> Result<HeadedEvaluation, ScenarioError> {
    let mdp = headed_mdp(nav)?;
    let (t, h) = (settings.trials, settings.horizon);
    let trials = match heuristic {
        HeadedHeuristic::Mdp => run_headed_trials(
            nav,
            distances,
            || MlController::new(mdp.clone()),
            t,
            h,
            seed,
        )?,
        HeadedHeuristic::Entropy => {
            let proto =
                EntropyController::new(nav.pomdp(), mdp.clone(), settings.entropy_threshold)?
                    .sensing_actions(vec![HEADED_FORWARD, TURN_LEFT, TURN_RIGHT]);
            run_headed_trials(nav, distances, || proto.clone(), t, h, seed)?
        }
        HeadedHeuristic::Amdp => {
            let params = AmdpParams {
                entropy_bins: settings.amdp_entropy_bins,
                entropy_weight: settings.amdp_entropy_weight,
                value_iteration: ValueIteration::default(),
            };
            let amdp = Arc::new(Amdp::build(nav.pomdp(), training, mdp.clone(), params)?);
            run_headed_trials(
                nav,
                distances,
                || AmdpController::new(amdp.clone()),
                t,
                h,
                seed,
            )?
        }
    };
    Ok(HeadedEvaluation::new(heuristic.name(), None, trials))
}

/// Plans on the belief MDP seen through `compressor` with the compressed
/// training beliefs as support points (1-nearest-neighbour; at most
/// `settings.grid_points`), then runs the lookahead controller over all
/// the seeded trials and the paper's Table-2 controller over the first
/// `settings.table2_trials`.
pub fn evaluate_headed_compressed<C: Compressor>(
    nav: &HeadedNavigation,
    distances: &Distances,
    method: &str,
    compressor: &C,
    training: &BeliefSet,
    settings: &LongwoodPolicy,
    seed: u64,
) -> Result<Vec<HeadedEvaluation>, ScenarioError> {
    let mdp = BeliefMdp::new(nav.pomdp(), compressor)?;
    let coordinates = compress_beliefs(compressor, training)?;
    let plan_params = PlanParams::new(SupportKind::Training, settings.grid_points).check()?;
    let averager = support_averager(&coordinates, mdp.initial_coordinates(), &plan_params)?;
    let plan = solve(&mdp, averager, &plan_params)?;
    if plan.is_unbounded() {
        return Err(ScenarioError::Config(format!(
            "value iteration on the {method} belief MDP with {} bases diverged",
            compressor.n_bases()
        )));
    }
    let (t, h) = (settings.trials, settings.horizon);
    let bases = Some(compressor.n_bases());
    let lookahead = CompressedController::new(&mdp, &plan.averager, plan.values())?;
    let trials = run_headed_trials(nav, distances, || lookahead.clone(), t, h, seed)?;
    let mut first = HeadedEvaluation::new(method, bases, trials);
    first.compression_failures = Some(lookahead.failures().failures);
    let table2 = CompressedModelController::new(&mdp, &plan.averager, plan.values())?;
    let t2 = settings.table2_trials.min(t);
    let trials = run_headed_trials(nav, distances, || table2.clone(), t2, h, seed)?;
    let mut second = HeadedEvaluation::new(&format!("{method}-table2"), bases, trials);
    second.compression_failures = Some(table2.failures().failures);
    for e in [&mut first, &mut second] {
        e.support_points = Some(plan.averager.n_points());
    }
    Ok(vec![first, second])
}

//! `cargo xtask reproduce people`: the people-finding problem of section 7
//! (Figures 19-22) and the fit times of section 8 (Figure 23): CSVs,
//! figures and `report.md`. docs/people.md describes the problem.

mod baseline;
mod figures;
mod report;

use std::fs;
use std::time::Instant;

use anyhow::{Context, Result};
use belief_filter::{BeliefSet, Controller, GenerativeModel, filter};
use belief_mdp::{EvaluationParams, VisibleBeliefMdp, trial_rng};
use epca::{Compressor, ErrorRow, FittedModel};
use scenarios::maps::OccupancyMap;
use scenarios::people::{
    Closest, Densest, ExactLookahead, ExactSupport, MostLikely, PeopleExperiment, PeopleFinding,
    SuccessorStats, TimeToFind, collect_people_beliefs, exact_seen_support, exact_time_to_find,
    fully_observed_time, paper_time_to_find, people_belief_mdp, plan_exact, plan_on_support,
    refine_exact, search_beliefs, successor_stats, time_to_find,
};
use scenarios::toy::{error_row, fit_epca, fit_pca};
use serde::{Deserialize, Serialize};

use crate::files::{read_beliefs, write_beliefs, write_csv, write_timings_and_report};
use crate::progress;
use crate::stage::{CodeFingerprint, Stages};
use crate::wean::{MapChoice, choose_map, read_error_rows};

/// What the command line asked for: the same options as every map scenario.
pub use crate::wean::Options;

/// One row of `fit-time.csv`.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct FitTime {
    /// `epca` or `pca`.
    pub method: String,
    /// Dimension of the beliefs fitted.
    pub states: usize,
    /// Bases fitted.
    pub bases: usize,
    /// Wall-clock seconds of the fit.
    pub seconds: f64,
}

/// One step of a recorded trajectory (Figures 20-21).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Frame {
    /// The robot pose.
    pub pose: usize,
    /// The person's true hidden state (`found` once found).
    pub person: usize,
    /// The belief the controller acted on.
    pub belief: Vec<f64>,
}

/// Everything the figures and the report are drawn from.
pub struct Measured {
    /// Settings used (quick applied).
    pub settings: PeopleExperiment,
    /// `--quick`.
    pub quick: bool,
    /// Master seed.
    pub seed: u64,
    /// The map and its provenance.
    pub map_choice: MapChoice,
    /// The problem.
    pub model: PeopleFinding,
    /// The sample beliefs.
    pub beliefs: BeliefSet,
    /// `compression.csv`.
    pub compression: Vec<ErrorRow>,
    /// Figure 19: belief index, PCA and E-PCA reconstructions.
    pub example: (usize, Vec<f64>, Vec<f64>),
    /// `policy.csv`, in order.
    pub policy: Vec<TimeToFind>,
    /// `fit-time.csv`.
    pub fit_times: Vec<FitTime>,
    /// Figures 20 and 21: the MDP heuristic's and the E-PCA controller's trajectory.
    pub trajectories: (Vec<Frame>, Vec<Frame>),
    /// Support points, plan build seconds and where T̃*'s successors land, per compressed controller.
    pub plans: Vec<(String, usize, f64, SuccessorStats)>,
    /// Refined E-PCA's rounds: points before, judged pairs, largest
    /// disagreement, points added, V(b̃₀) after.
    pub refine_rounds: Vec<(usize, usize, f64, usize, f64)>,
    /// (stage, seconds, resumed).
    pub timings: Vec<(String, f64, bool)>,
    /// What the Perseus baseline reached (issue 15; `baseline.rs`).
    pub perseus: baseline::Reached,
}

/// The Refined E-PCA plan: its support (encoded points), values, rounds.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct SavedRefined {
    values: Vec<f64>,
    /// The points refinement added: (pose, b̃, exact belief).
    added: Vec<(usize, Vec<f64>, Option<Vec<f64>>)>,
    /// Per round: points before, judged pairs, largest disagreement, added, V(b̃₀).
    rounds: Vec<(usize, usize, f64, usize, f64)>,
    build_seconds: f64,
    stats: SuccessorStats,
}

/// Plan values, support (encoded points `[pose, b̃…]`) and build time of a
/// compressed controller.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct SavedPlan {
    values: Vec<f64>,
    build_seconds: f64,
    stats: SuccessorStats,
}

/// The `policy.csv` name of the paper's variant of the E-PCA controller.
pub(crate) const PAPER_ROW: &str = "epca table 2";

/// Runs (or resumes) every stage and writes every output into `opts.out`.
pub fn reproduce(opts: &Options) -> Result<()> {
    let start = Instant::now();
    let (map_choice, map) = choose_map(&opts.root, opts.map.as_ref())?;
    eprintln!(
        "people: map {} ({})",
        map_choice.path.display(),
        map_choice.source
    );
    let text = fs::read_to_string(&opts.config)
        .with_context(|| format!("cannot read the settings file {}", opts.config.display()))?;
    let full = PeopleExperiment::from_toml(&text)
        .with_context(|| format!("in {}", opts.config.display()))?;
    let settings = if opts.quick { full.quick() } else { full };
    let out = &opts.out;
    fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    let stages = Stages::new(out, CodeFingerprint::of_running_binary()?, opts.fresh);
    let mut timings = Vec::new();
    let model = PeopleFinding::new(&map, settings.problem.clone())?;
    plan_memory(&model, &settings)?;

    // Stage 1: the sample beliefs.
    let t = Instant::now();
    let b = &settings.beliefs;
    let beliefs_fp = stages.fingerprint(
        "beliefs",
        &(map_choice.hash, &settings.problem, b, opts.seed),
    )?;
    let beliefs_path = out.join("beliefs.csv");
    let resumed = stages.is_done("beliefs", &beliefs_fp, std::slice::from_ref(&beliefs_path));
    let beliefs = if resumed {
        read_beliefs(&beliefs_path)?
    } else {
        let set = collect_people_beliefs(
            &model,
            b.samples,
            b.horizon,
            b.explore_probability,
            opts.seed,
        )?;
        let names: Vec<String> = model
            .layout()
            .cells()
            .iter()
            .map(|(x, y)| format!("c{x}_{y}"))
            .chain(std::iter::once("found".to_string()))
            .collect();
        write_beliefs(&beliefs_path, &set, &names)?;
        stages.mark_done("beliefs", &beliefs_fp)?;
        set
    };
    timings.push(("beliefs".into(), t.elapsed().as_secs_f64(), resumed));

    // Stage 2: the controllers' compressors (refitted each run; seeded, deterministic).
    let t = Instant::now();
    let c = &settings.compression;
    let epca_seed = opts.seed.wrapping_add(1);
    let epca = fit_epca(&beliefs, c.epca_controller_bases, &c.epca, epca_seed, None)?;
    let pca = fit_pca(&beliefs, c.pca_controller_bases.min(beliefs.len()))?;
    timings.push((
        "controller compressors".into(),
        t.elapsed().as_secs_f64(),
        false,
    ));

    // Stage 3: compression.csv.
    let t = Instant::now();
    let fit_fp = stages.fingerprint("compression", &(&beliefs_fp, c, epca_seed))?;
    let csv = out.join("compression.csv");
    let resumed = stages.is_done("compression", &fit_fp, std::slice::from_ref(&csv));
    let compression = if resumed {
        read_error_rows(&csv)?
    } else {
        let bar = progress::bar(
            "compression",
            (c.pca_bases.len() + c.epca_bases.len()) as u64,
        );
        let mut rows = Vec::new();
        for &l in &c.pca_bases {
            bar.set_message(format!("pca, {l} bases"));
            rows.push(error_row(
                "pca",
                &fit_pca(&beliefs, l.min(beliefs.len()))?,
                &beliefs,
            )?);
            bar.inc(1);
        }
        for &l in &c.epca_bases {
            bar.set_message(format!("epca, {l} bases"));
            rows.push(error_row(
                "epca",
                &fit_epca(&beliefs, l, &c.epca, epca_seed, None)?,
                &beliefs,
            )?);
            bar.inc(1);
        }
        bar.finish_and_clear();
        write_csv(
            &csv,
            ErrorRow::CSV_HEADER,
            rows.iter().map(ErrorRow::to_csv_line),
        )?;
        stages.mark_done("compression", &fit_fp)?;
        rows
    };
    timings.push(("compression.csv".into(), t.elapsed().as_secs_f64(), resumed));
    let index = beliefs.len() / 2;
    let example = (
        index,
        crate::wean::pca_for_display(&pca.reconstruct(&training(&pca, index))?),
        epca.reconstruct(&training(&epca, index))?,
    );

    // Stage 4: the controllers of Figure 22 on the same seeded trials.
    let p = &settings.policy;
    let trials_seed = opts.seed.wrapping_add(2);
    let eval = EvaluationParams {
        trials: p.trials,
        horizon: p.horizon,
        seed: trials_seed,
    }
    .check()?;
    let eval_fp = (&beliefs_fp, p, trials_seed);
    let mut policy = Vec::new();
    let mut all_resumed = true;
    let t = Instant::now();
    let bar = progress::bar("heuristics", 4);
    let fp = stages.fingerprint("heuristics", &eval_fp)?;
    policy.extend(
        stages.cached_policy(out, "heuristics", &fp, &mut all_resumed, || {
            let mut rows = vec![fully_observed_time(&model, &eval)];
            bar.inc(1);
            rows.push(time_to_find(
                &model,
                "closest",
                0,
                || Closest::new(&model, p.closest_min_ratio),
                &eval,
            )?);
            bar.inc(1);
            rows.push(time_to_find(
                &model,
                "densest",
                0,
                || Densest::new(&model),
                &eval,
            )?);
            bar.inc(1);
            rows.push(time_to_find(
                &model,
                "mdp",
                0,
                || MostLikely::new(&model),
                &eval,
            )?);
            bar.inc(1);
            Ok(rows)
        })?,
    );
    bar.finish_and_clear();
    timings.push(("heuristics".into(), t.elapsed().as_secs_f64(), all_resumed));

    // The compressed controllers' support: search paths' beliefs at their poses.
    let t = Instant::now();
    let search_seed = opts.seed.wrapping_add(4);
    let seen_fp = stages.fingerprint(
        "search",
        &(
            map_choice.hash,
            &settings.problem,
            &p.search,
            p.closest_min_ratio,
            search_seed,
        ),
    )?;
    let seen = search_beliefs(&model, &p.search, p.closest_min_ratio, search_seed)?;
    timings.push(("search beliefs".into(), t.elapsed().as_secs_f64(), false));
    eprintln!("people: {} search beliefs", seen.len());

    let mut plans = Vec::new();
    let mut epca_trajectory = Vec::new();
    let traj_trial = 0;
    macro_rules! compressed {
        ($name:expr, $comp:expr, $per_pose:expr, $fp:expr) => {{
            let comp = $comp;
            let name: &str = $name;
            let per_pose: usize = $per_pose;
            let mdp = people_belief_mdp(&model, comp)?;
            let t = Instant::now();
            let plan_fp = stages.fingerprint(
                &format!("{name}-plan"),
                &($fp, &seen_fp, per_pose, p.backups),
            )?;
            let mut support = exact_seen_support(&mdp, &seen, per_pose)?;
            if p.search.by_reconstruction {
                support = support.with_reconstructions(&|x| mdp.reconstruct(x))?;
            }
            support = if p.search.least_view {
                support.with_least_view(&mdp, p.search.view_neighbours)?
            } else {
                support.with_view_features(&mdp, p.search.view_neighbours)?
            };
            let mut resumed = true;
            let mut plan_holder = None;
            let saved: SavedPlan = stages.cached_policy(
                out,
                &format!("{name}-plan"),
                &plan_fp,
                &mut resumed,
                || {
                    let n = belief_mdp::Averager::n_points(&support.support) as u64;
                    let bar = progress::bar(&format!("{name} plan"), n);
                    let plan =
                        plan_exact(&mdp, &support, p.backups, &|d| bar.set_position(d as u64))?;
                    bar.finish_and_clear();
                    let saved = SavedPlan {
                        values: plan.solution.values.clone(),
                        build_seconds: plan.build_seconds,
                        stats: successor_stats(&support.support, &plan, mdp.initial_coordinates()),
                    };
                    plan_holder = Some(plan);
                    Ok(saved)
                },
            )?;
            timings.push((
                format!("{name}: support, belief MDP build and value iteration"),
                t.elapsed().as_secs_f64(),
                resumed,
            ));
            plans.push((
                name.to_string(),
                saved.values.len(),
                saved.build_seconds,
                saved.stats,
            ));
            anyhow::ensure!(
                saved.values.len() == belief_mdp::Averager::n_points(&support.support),
                "{name}: saved plan does not fit its support"
            );
            let t = Instant::now();
            let fp = stages.fingerprint(name, &(&plan_fp, &eval_fp))?;
            let mut resumed = true;
            let row = stages.cached_policy(out, name, &fp, &mut resumed, || {
                let bar = progress::bar(name, 1);
                let row =
                    exact_time_to_find(&mdp, &support, &saved.values, p.lookahead, name, &eval)?;
                bar.finish_and_clear();
                Ok(row)
            })?;
            timings.push((
                format!("{name}: {} trials", p.trials),
                t.elapsed().as_secs_f64(),
                resumed,
            ));
            policy.push(row);
            if name == "epca" {
                let mut k =
                    ExactLookahead::new(&mdp, &support, &saved.values)?.with_depth(p.lookahead);
                epca_trajectory = record(&model, &mut k, trials_seed, traj_trial, p.horizon)?;
                if std::env::var("PEOPLE_DIAG").is_ok() {
                    diag_path(&model, &mdp, &support, &saved.values, p.horizon)?;
                }
            }
            (support, plan_holder, plan_fp)
        }};
    }
    compressed!(
        "pca",
        &pca,
        p.search.pca_per_pose,
        (&beliefs_fp, c.pca_controller_bases)
    );
    let (epca_support, epca_plan, epca_fp) = compressed!(
        "epca",
        &epca,
        p.search.per_pose,
        (&beliefs_fp, c.epca_controller_bases, &c.epca, epca_seed)
    );

    // Refined E-PCA: the E-PCA support refined by transition disagreement.
    let t = Instant::now();
    let mdp = people_belief_mdp(&model, &epca)?;
    let refine_seed = opts.seed.wrapping_add(3);
    let refine_fp = stages.fingerprint(
        "refined-plan",
        &(&epca_fp, &p.refine, refine_seed, p.backups),
    )?;
    let mut resumed = true;
    let base_points = belief_mdp::Averager::n_points(&epca_support.support);
    let refined: SavedRefined =
        stages.cached_policy(out, "refined-plan", &refine_fp, &mut resumed, || {
            let plan = match epca_plan {
                Some(plan) => plan,
                None => {
                    let bar = progress::bar("epca plan (for refinement)", 1);
                    let plan = plan_exact(&mdp, &epca_support, p.backups, &|_| {})?;
                    bar.finish_and_clear();
                    plan
                }
            };
            let bar = progress::bar("refinement rounds", p.refine.rounds as u64);
            let (support, plan, rounds) = refine_exact(
                &mdp,
                epca_support.clone(),
                plan,
                p.backups,
                &p.refine,
                refine_seed,
                &|_| {},
            )?;
            bar.finish_and_clear();
            Ok(SavedRefined {
                values: plan.solution.values.clone(),
                // The points added to the E-PCA support (new points come last in their pose).
                added: support
                    .points()
                    .into_iter()
                    .filter(|(pose, x, _)| {
                        epca_support
                            .support
                            .encode(pose, x)
                            .map(|e| {
                                let i =
                                    belief_mdp::Averager::nearest_point(&epca_support.support, &e);
                                belief_mdp::Averager::point(&epca_support.support, i)
                                    != e.as_slice()
                            })
                            .unwrap_or(true)
                    })
                    .collect(),
                rounds,
                build_seconds: plan.build_seconds,
                stats: successor_stats(&support.support, &plan, mdp.initial_coordinates()),
            })
        })?;
    timings.push((
        "refined epca: refinement, belief MDP rebuilds and value iteration".into(),
        t.elapsed().as_secs_f64(),
        resumed,
    ));
    plans.push((
        "refined epca".to_string(),
        refined.values.len(),
        refined.build_seconds,
        refined.stats,
    ));
    let mut points = epca_support.points();
    points.extend(refined.added.iter().cloned());
    let b0 = model.initial().1;
    let mut support = ExactSupport::new(
        model.layout().nodes().len(),
        points,
        (mdp.initial_coordinates(), &b0),
    )?;
    if p.search.by_reconstruction {
        support = support.with_reconstructions(&|x| mdp.reconstruct(x))?;
    }
    support = if p.search.least_view {
        support.with_least_view(&mdp, p.search.view_neighbours)?
    } else {
        support.with_view_features(&mdp, p.search.view_neighbours)?
    };
    anyhow::ensure!(
        refined.values.len() == belief_mdp::Averager::n_points(&support.support)
            && base_points <= refined.values.len(),
        "refined epca: saved plan does not fit its support"
    );
    if std::env::var("PEOPLE_DIAG").is_ok() {
        diag_path(&model, &mdp, &support, &refined.values, p.horizon)?;
    }
    let t = Instant::now();
    let fp = stages.fingerprint("refined", &(&refine_fp, &eval_fp))?;
    let mut resumed = true;
    let row = stages.cached_policy(out, "refined", &fp, &mut resumed, || {
        let bar = progress::bar("refined epca", 1);
        let row = exact_time_to_find(
            &mdp,
            &support,
            &refined.values,
            p.lookahead,
            "refined epca",
            &eval,
        )?;
        bar.finish_and_clear();
        Ok(row)
    })?;
    timings.push((
        format!("refined epca: {} trials", p.trials),
        t.elapsed().as_secs_f64(),
        resumed,
    ));
    policy.push(row);

    // The paper's variant of the E-PCA row (Table 2: the belief of a support
    // point recovered from its coordinates, eq. 28) on the same support.
    let t = Instant::now();
    let t2_fp = stages.fingerprint("epca-table2-plan", &(&epca_fp, p.backups))?;
    let mut resumed = true;
    let t2: SavedPlan =
        stages.cached_policy(out, "epca-table2-plan", &t2_fp, &mut resumed, || {
            let n = belief_mdp::Averager::n_points(&epca_support.support) as u64;
            let bar = progress::bar("epca (table 2) plan", n);
            let plan = plan_on_support(&mdp, &epca_support.support, p.backups, &|d| {
                bar.set_position(d as u64)
            })?;
            bar.finish_and_clear();
            Ok(SavedPlan {
                values: plan.solution.values.clone(),
                build_seconds: plan.build_seconds,
                stats: successor_stats(&epca_support.support, &plan, mdp.initial_coordinates()),
            })
        })?;
    timings.push((
        "epca table 2: belief MDP build and value iteration".into(),
        t.elapsed().as_secs_f64(),
        resumed,
    ));
    plans.push((
        PAPER_ROW.to_string(),
        t2.values.len(),
        t2.build_seconds,
        t2.stats,
    ));
    anyhow::ensure!(
        t2.values.len() == belief_mdp::Averager::n_points(&epca_support.support),
        "epca table 2: saved plan does not fit its support"
    );
    let vmdp = VisibleBeliefMdp::new(&mdp, &epca_support.support)?;
    let t = Instant::now();
    let fp = stages.fingerprint("epca-table2", &(&t2_fp, &eval_fp))?;
    let mut resumed = true;
    let row = stages.cached_policy(out, "epca-table2", &fp, &mut resumed, || {
        let bar = progress::bar(PAPER_ROW, 1);
        let row = paper_time_to_find(&vmdp, &t2.values, PAPER_ROW, &eval)?;
        bar.finish_and_clear();
        Ok(row)
    })?;
    timings.push((
        format!("{PAPER_ROW}: {} trials", p.trials),
        t.elapsed().as_secs_f64(),
        resumed,
    ));
    policy.push(row);
    let refine_rounds = refined.rounds.clone();
    write_csv(
        &out.join("policy.csv"),
        "controller,bases,trials,mean_time,std_time,ci95_low,ci95_high,found_rate",
        policy.iter().map(|r| {
            format!(
                "{},{},{},{},{},{},{},{}",
                r.controller,
                r.bases,
                r.trials,
                r.mean_time,
                r.std_time,
                r.ci95.0,
                r.ci95.1,
                r.found_rate
            )
        }),
    )?;
    let ml_trajectory = record(
        &model,
        &mut MostLikely::new(&model),
        trials_seed,
        traj_trial,
        p.horizon,
    )?;

    // The Perseus baseline (issue 15): xtask/src/people/baseline.rs.
    let t = Instant::now();
    let budget = baseline::Budget::for_run(opts.quick);
    let fp = stages.fingerprint("perseus", &(&settings.problem, budget, opts.seed))?;
    let mut resumed = true;
    let perseus = stages.cached_policy(out, "perseus", &fp, &mut resumed, || {
        baseline::run(&model, budget, opts.seed)
    })?;
    baseline::write(out, &perseus)?;
    timings.push(("perseus".into(), t.elapsed().as_secs_f64(), resumed));
    timings.push(("perseus: flat model".into(), perseus.build_seconds, resumed));

    // Stage 5: Figure 23's fit times.
    let t = Instant::now();
    let f = &settings.fit_time;
    let fp = stages.fingerprint("fit-time", &(&beliefs_fp, f, &c.epca, epca_seed))?;
    let mut resumed = true;
    let fit_times: Vec<FitTime> =
        stages.cached_policy(out, "fit-time", &fp, &mut resumed, || {
            fit_time_rows(&model, &beliefs, f, &c.epca, epca_seed)
        })?;
    write_csv(
        &out.join("fit-time.csv"),
        "method,states,bases,seconds",
        fit_times
            .iter()
            .map(|r| format!("{},{},{},{}", r.method, r.states, r.bases, r.seconds)),
    )?;
    timings.push((
        "fit times (Figure 23)".into(),
        t.elapsed().as_secs_f64(),
        resumed,
    ));

    let mut measured = Measured {
        settings: settings.clone(),
        quick: opts.quick,
        seed: opts.seed,
        map_choice,
        model,
        beliefs,
        compression,
        example,
        policy,
        fit_times,
        trajectories: (ml_trajectory, epca_trajectory),
        plans,
        refine_rounds,
        timings,
        perseus,
    };
    let t = Instant::now();
    figures::draw_all(&measured, &map, out)?;
    measured
        .timings
        .push(("figures".into(), t.elapsed().as_secs_f64(), false));
    measured
        .timings
        .push(("total".into(), start.elapsed().as_secs_f64(), false));
    write_timings_and_report(out, &measured.timings, &report::render(&measured))?;
    eprintln!(
        "people: wrote {} in {:.1} s",
        out.display(),
        start.elapsed().as_secs_f64()
    );
    Ok(())
}

/// Development diagnostic (`PEOPLE_DIAG` set): the controller's path while
/// the person is not seen, its action values and the exact chance of
/// finding per step, on stderr.
fn diag_path<C: Compressor>(
    model: &PeopleFinding,
    mdp: &belief_mdp::BeliefMdp<'_, PeopleFinding, C>,
    support: &ExactSupport,
    values: &[f64],
    horizon: usize,
) -> Result<()> {
    let mut k = ExactLookahead::new(mdp, support, values)?;
    let (mut pose, mut belief) = model.initial();
    let mut survive = 1.0;
    let mut expected = 0.0;
    let mut rng = trial_rng(0, 0);
    for t in 0..horizon {
        let q: Vec<String> = k
            .action_values(pose, &belief)
            .into_iter()
            .map(|v| v.map_or("err".into(), |v| format!("{v:.1}")))
            .collect();
        let a = k.act(&pose, &belief, &mut rng);
        let tr = mdp.transition(&pose, &belief, None, a)?;
        expected += survive;
        survive *= 1.0 - tr.terminal_probability;
        eprintln!(
            "diag t {t} pose {pose} a {a} q {q:?} p_find {:.4} survive {survive:.3}",
            tr.terminal_probability
        );
        match filter::step(model, &pose, &belief, a, scenarios::people::NOT_SEEN) {
            Ok((v, b)) => (pose, belief) = (v, b),
            Err(_) => break,
        }
    }
    eprintln!("diag expected steps within the horizon {expected:.1}");
    Ok(())
}

/// The training coordinates of belief `j`.
fn training<M: FittedModel>(model: &M, j: usize) -> Vec<f64> {
    let l = model.n_bases();
    model.training_coordinates()[j * l..(j + 1) * l].to_vec()
}

/// The plan is checked against the memory it needs before anything is
/// allocated: the support points' transition rows (one successor per
/// action, one weight each: 1-NN) and the exact belief each keeps (E-PCA,
/// refined E-PCA and PCA at once, at most), the search paths' beliefs, the
/// sample beliefs, and the fits' dense matrices.
fn plan_memory(model: &PeopleFinding, s: &PeopleExperiment) -> Result<()> {
    let n = model.n_cells() as u128 + 1;
    let q = &s.policy.search;
    let poses = model.layout().nodes().len() as u128;
    let points = poses * (q.per_pose as u128 + 1)
        + s.policy.refine.max_new_points as u128 * s.policy.refine.rounds as u128;
    let samples = s.beliefs.samples as u128;
    let tabular =
        belief_mdp::estimated_bytes(n as usize, 4, 1, points as usize, 1, s.beliefs.samples);
    let exact = 8 * n * (2 * points + poses * (q.pca_per_pose as u128 + 1));
    let search = 8 * n * 3 * q.episodes as u128 * q.horizon as u128;
    let whole = 20_230u128.max(n);
    let fits = 8 * samples * whole * 4 + 8 * whole * 48;
    let total = tabular + exact + search + fits;
    const LIMIT: u128 = 16 << 30;
    anyhow::ensure!(
        total < LIMIT,
        "the plan needs about {} MiB, more than the 16 GiB allowed",
        total >> 20
    );
    eprintln!(
        "people: {} person cells, {} poses, {} support points per compressed controller; about {} MiB planned",
        n - 1,
        model.layout().nodes().len(),
        points,
        total >> 20
    );
    Ok(())
}

/// One trial of `controller` with the evaluation's random numbers, every step recorded.
fn record<K: Controller<usize>>(
    model: &PeopleFinding,
    controller: &mut K,
    seed: u64,
    trial: usize,
    horizon: usize,
) -> Result<Vec<Frame>> {
    let mut rng = trial_rng(seed, trial);
    let (mut pose, mut person) = model.sample_initial(&mut rng);
    let mut belief = model.initial().1;
    controller.reset();
    let mut frames = Vec::new();
    for _ in 0..horizon {
        frames.push(Frame {
            pose,
            person,
            belief: belief.clone(),
        });
        let action = controller.act(&pose, &belief, &mut rng);
        let o = model.step(&pose, person, action, &mut rng);
        if o.hidden == model.found() {
            frames.push(Frame {
                pose: o.visible,
                person: model.found(),
                belief: belief.clone(),
            });
            break;
        }
        let (v, b) = filter::step(model, &pose, &belief, action, o.observation)?;
        pose = v;
        belief = b;
        person = o.hidden;
    }
    Ok(frames)
}

/// The beliefs laid on the whole person grid (every cell, 20,230 on Wean
/// Hall), summed over k × k blocks, for each k; E-PCA and PCA timed on each.
fn fit_time_rows(
    model: &PeopleFinding,
    beliefs: &BeliefSet,
    f: &scenarios::people::FitTimeSettings,
    epca: &scenarios::toy::EpcaSettings,
    seed: u64,
) -> Result<Vec<FitTime>> {
    let grid = model.layout().grid();
    let bar = progress::bar("fit times", 2 * f.blocks.len() as u64);
    let mut rows = Vec::new();
    for &k in &f.blocks {
        let (w, h) = (grid.width() / k, grid.height() / k);
        let mut set = BeliefSet::new(w * h);
        let mut column = vec![0.0; w * h];
        for j in 0..beliefs.len() {
            column.fill(0.0);
            for (s, &p) in beliefs.belief(j)[..model.n_cells()].iter().enumerate() {
                let (x, y) = model.layout().cell(s);
                if x / k < w && y / k < h {
                    column[(y / k) * w + x / k] += p;
                }
            }
            let total: f64 = column.iter().sum();
            column.iter_mut().for_each(|v| *v /= total);
            set.push(&column);
        }
        bar.set_message(format!("epca, {} states", w * h));
        let t = Instant::now();
        fit_epca(&set, f.epca_bases, epca, seed, None)?;
        rows.push(FitTime {
            method: "epca".into(),
            states: w * h,
            bases: f.epca_bases,
            seconds: t.elapsed().as_secs_f64(),
        });
        bar.inc(1);
        bar.set_message(format!("pca, {} states", w * h));
        let t = Instant::now();
        fit_pca(&set, f.pca_bases.min(set.len()))?;
        rows.push(FitTime {
            method: "pca".into(),
            states: w * h,
            bases: f.pca_bases.min(set.len()),
            seconds: t.elapsed().as_secs_f64(),
        });
        bar.inc(1);
    }
    bar.finish_and_clear();
    Ok(rows)
}

/// The map drawn under the figures.
pub(crate) fn person_map(model: &PeopleFinding) -> &OccupancyMap {
    model.layout().grid()
}

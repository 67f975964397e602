//! `cargo xtask reproduce toy`: Figures 8-11 (compression of the 200-state
//! beliefs) and 15 (policies on the 40-state problem), their CSVs, the
//! models as `.pomdp` files, and `report.md`.

mod baseline;
mod figures;
mod report;

use std::fs;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result};
use belief_filter::BeliefSet;
use epca::{EpcaModel, ErrorRow, Exponential, FittedModel, PcaModel};
use pomdp_model::format::to_pomdp_string;
use scenarios::toy::{
    Heuristic, PolicyRow, PolicySettings, Support, collect_toy_beliefs, error_row,
    evaluate_compressed, evaluate_heuristic, fit_epca, fit_pca,
};

pub use baseline::PerseusSummary;
use scenarios::{Toy, ToyExperiment};
use serde::{Deserialize, Serialize};

use crate::files::{
    read_beliefs, save_atomic, write_atomic, write_beliefs, write_csv, write_timings_and_report,
};
use crate::progress;
use crate::stage::{CodeFingerprint, Stages};

/// What the command line asked for.
#[derive(Debug, Clone)]
pub struct Options {
    /// Output folder.
    pub out: PathBuf,
    /// The settings file.
    pub config: PathBuf,
    /// Master seed.
    pub seed: u64,
    /// CI size.
    pub quick: bool,
    /// Recompute every stage, ignoring saved results.
    pub fresh: bool,
}

/// The seeds of the random stages, all derived from the master seed.
#[derive(Debug, Clone, Copy, Serialize)]
struct Seeds {
    beliefs: u64,
    epca: u64,
    policy_beliefs: u64,
    policy_epca: u64,
    trials: u64,
    selection: u64,
    sensitivity: u64,
    large_trials: u64,
    perseus: u64,
}

impl Seeds {
    fn from_master(seed: u64) -> Self {
        Self {
            beliefs: seed,
            epca: seed.wrapping_add(1),
            policy_beliefs: seed.wrapping_add(2),
            policy_epca: seed.wrapping_add(3),
            trials: seed.wrapping_add(4),
            selection: seed.wrapping_add(5),
            sensitivity: seed.wrapping_add(6),
            large_trials: seed.wrapping_add(7),
            perseus: seed.wrapping_add(8),
        }
    }
}

/// A saved policy evaluation (one `policy.csv` row and what the report adds).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct PolicyResult {
    /// The row.
    pub row: PolicyRow,
    /// Support points of the belief MDP (compressed controllers only).
    pub support_points: Option<usize>,
    /// Planned value at b̃₀ (compressed controllers only).
    pub initial_value: Option<f64>,
    /// Mean KL(b ‖ r) of the compressor on its training beliefs (compressed
    /// controllers only).
    pub training_kl: Option<f64>,
    /// Wall-clock seconds of planning alone (compressed controllers and
    /// Perseus).
    #[serde(default)]
    pub plan_seconds: Option<f64>,
    /// The bounds Perseus reached (the `perseus` rows only).
    #[serde(default)]
    pub perseus: Option<PerseusSummary>,
}

impl PolicyResult {
    /// A heuristic controller's result: its row and nothing a planner adds.
    fn heuristic(row: PolicyRow) -> Self {
        Self {
            row,
            support_points: None,
            initial_value: None,
            training_kl: None,
            plan_seconds: None,
            perseus: None,
        }
    }
}

/// Everything the figures and the report are drawn from.
pub struct Measured {
    /// The settings actually used (quick applied).
    pub settings: ToyExperiment,
    /// Whether this was a `--quick` run.
    pub quick: bool,
    /// The master seed.
    pub seed: u64,
    /// The 200-state problem.
    pub big: Toy,
    /// Its sample beliefs.
    pub beliefs: BeliefSet,
    /// PCA fits, bases 1..=max.
    pub pca: Vec<PcaModel>,
    /// E-PCA fits, bases 1..=max.
    pub epca: Vec<EpcaModel<Exponential>>,
    /// `compression.csv`.
    pub compression: Vec<ErrorRow>,
    /// `policy.csv`, in order.
    pub policy: Vec<PolicyResult>,
    /// `policy-grid.csv`.
    pub policy_grid: Vec<PolicyResult>,
    /// `policy-support.csv`: E-PCA's best bases with fewer support points,
    /// on the selection trials.
    pub support_sizes: Vec<PolicyResult>,
    /// `policy-large.csv`: E-PCA and Perseus on the 200-state problem at
    /// equal planning time.
    pub large: Vec<PolicyResult>,
    /// `policy-sensitivity.csv`: the main rows with the alternative
    /// `sense_reward`.
    pub sensitivity: Vec<PolicyResult>,
    /// (stage, seconds, resumed) in order, for `timings.csv` (never in a
    /// result file: two runs with one seed write identical results).
    pub timings: Vec<(String, f64, bool)>,
}

/// Runs (or resumes) every stage and writes all outputs into `opts.out`.
pub fn reproduce(opts: &Options) -> Result<()> {
    let start = Instant::now();
    crate::plot::check_font()?;
    let text = fs::read_to_string(&opts.config)
        .with_context(|| format!("cannot read the settings file {}", opts.config.display()))?;
    let full =
        ToyExperiment::from_toml(&text).with_context(|| format!("in {}", opts.config.display()))?;
    let settings = if opts.quick { full.quick() } else { full };
    let out = &opts.out;
    fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    let stages = Stages::new(out, CodeFingerprint::of_running_binary()?, opts.fresh);
    let seeds = Seeds::from_master(opts.seed);
    let mut timings = Vec::new();

    let big = Toy::new(settings.compression.model.clone())?;
    let small = Toy::new(settings.policy.model.clone())?;
    write_atomic(
        &out.join("toy.pomdp"),
        to_pomdp_string(big.pomdp())?.as_bytes(),
    )?;
    write_atomic(
        &out.join("toy-policy.pomdp"),
        to_pomdp_string(small.pomdp())?.as_bytes(),
    )?;

    // Stage 1: the 200-state sample beliefs (Figure 8).
    let c = &settings.compression;
    let beliefs_fp = stages.fingerprint("beliefs", &(&c.model, &c.collection, seeds.beliefs))?;
    let beliefs = cached_beliefs(
        &stages,
        "beliefs",
        &beliefs_fp,
        &out.join("beliefs.csv"),
        &big,
        &mut timings,
        || Ok(collect_toy_beliefs(&big, &c.collection, seeds.beliefs)?),
    )?;

    // Stage 2: PCA and E-PCA fits for bases 1..=max (Figures 9-11).
    let t = Instant::now();
    let bar = progress::bar("fitting", 2 * c.max_bases as u64);
    let mut resumed = true;
    let mut pca = Vec::new();
    let mut epca = Vec::new();
    for l in 1..=c.max_bases {
        bar.set_message(format!("pca, {l} bases"));
        let fp = stages.fingerprint("pca", &(&beliefs_fp, l))?;
        pca.push(cached_model(
            &stages,
            &out.join(format!("models/pca-{l:02}.bin")),
            &format!("pca-{l:02}"),
            &fp,
            (l, beliefs.n_states()),
            &mut resumed,
            |p| Ok(PcaModel::load_file(p)?),
            |m, p| Ok(m.save_file(p)?),
            || Ok(fit_pca(&beliefs, l)?),
        )?);
        bar.inc(1);
    }
    let mut previous_fp = String::new();
    let mut epca_fps = Vec::new();
    for l in 1..=c.max_bases {
        bar.set_message(format!("epca, {l} bases"));
        // A warm-started fit depends on the previous one, so on its stamp.
        let fp =
            stages.fingerprint("epca", &(&beliefs_fp, l, &c.epca, seeds.epca, &previous_fp))?;
        let warm = epca.last().filter(|_| c.epca.warm_start && l > 1);
        let model = cached_model(
            &stages,
            &out.join(format!("models/epca-{l:02}.bin")),
            &format!("epca-{l:02}"),
            &fp,
            (l, beliefs.n_states()),
            &mut resumed,
            |p| Ok(EpcaModel::<Exponential>::load_file(p)?),
            |m, p| Ok(m.save_file(p)?),
            || Ok(fit_epca(&beliefs, l, &c.epca, seeds.epca, warm)?),
        )?;
        epca.push(model);
        epca_fps.push(fp.clone());
        if c.epca.warm_start {
            previous_fp = fp;
        }
        bar.inc(1);
    }
    bar.finish_and_clear();
    timings.push((
        "PCA and E-PCA fits".into(),
        t.elapsed().as_secs_f64(),
        resumed,
    ));

    let mut compression = Vec::new();
    for m in &pca {
        compression.push(error_row("pca", m, &beliefs)?);
    }
    for m in &epca {
        compression.push(error_row("epca", m, &beliefs)?);
    }
    write_csv(
        &out.join("compression.csv"),
        ErrorRow::CSV_HEADER,
        compression.iter().map(ErrorRow::to_csv_line),
    )?;

    // Stage 3: the policy experiment (Figure 15).
    let p = &settings.policy;
    let pbeliefs_fp = stages.fingerprint(
        "policy-beliefs",
        &(&p.model, &p.collection, seeds.policy_beliefs),
    )?;
    let training = cached_beliefs(
        &stages,
        "policy-beliefs",
        &pbeliefs_fp,
        &out.join("policy-beliefs.csv"),
        &small,
        &mut timings,
        || {
            Ok(collect_toy_beliefs(
                &small,
                &p.collection,
                seeds.policy_beliefs,
            )?)
        },
    )?;
    let t = Instant::now();
    let mut resumed = true;
    let n_controllers = 2 * p.bases.len() + 5 + p.grid_comparison_bases.len();
    let bar = progress::bar("policies", n_controllers as u64);
    let mut policy = Vec::new();
    let mut policy_grid = Vec::new();
    let eval_inputs = (
        &pbeliefs_fp,
        &p.support,
        p.grid_points,
        p.trials,
        p.selection_trials,
        p.horizon,
        seeds.trials,
        seeds.selection,
    );
    for (method, bases, support) in p
        .bases
        .iter()
        .flat_map(|&l| [("epca", l, p.support), ("pca", l, p.support)])
        .chain(
            p.grid_comparison_bases
                .iter()
                .map(|&l| ("epca", l, Support::Grid)),
        )
    {
        let grid = support != p.support;
        let name = format!("{method}-{bases:02}{}", if grid { "-grid" } else { "" });
        bar.set_message(name.clone());
        let fp = stages.fingerprint(
            &name,
            &(&eval_inputs, &p.epca, seeds.policy_epca, support, bases),
        )?;
        let t_one = Instant::now();
        let mut this_resumed = true;
        let results = stages.cached_policy(out, &name, &fp, &mut this_resumed, || {
            let scoring = Scoring {
                problem: &small,
                training: &training,
                support,
                p,
                seeds,
                select: true,
            };
            scoring.fit_and_score(method, bases)
        })?;
        resumed &= this_resumed;
        timings.push((
            format!("policy {name}"),
            t_one.elapsed().as_secs_f64(),
            this_resumed,
        ));
        if grid {
            policy_grid.extend(results)
        } else {
            policy.extend(results)
        }
        bar.inc(1);
    }
    for heuristic in [
        Heuristic::Ml,
        Heuristic::Amdp,
        Heuristic::Entropy,
        Heuristic::Qmdp,
    ] {
        let name = heuristic.name();
        bar.set_message(name);
        let heuristic_inputs = (
            p.amdp_entropy_bins,
            p.amdp_samples,
            p.amdp_entropy_weight,
            p.entropy_threshold,
        );
        let fp = stages.fingerprint(name, &(&eval_inputs, heuristic_inputs))?;
        let t_one = Instant::now();
        let mut this_resumed = true;
        policy.extend(stages.cached_policy(out, name, &fp, &mut this_resumed, || {
            let row = evaluate_heuristic(&small, heuristic, p, seeds.trials)?;
            Ok(vec![PolicyResult::heuristic(row)])
        })?);
        resumed &= this_resumed;
        timings.push((
            format!("policy {name}"),
            t_one.elapsed().as_secs_f64(),
            this_resumed,
        ));
        bar.inc(1);
    }
    // The point-based baseline on the same model and trials.
    bar.set_message("perseus");
    let b = &settings.baseline;
    let budget = (
        b.max_iterations,
        b.time_limit,
        b.belief_steps,
        seeds.perseus,
    );
    let fp = stages.fingerprint("perseus", &(&eval_inputs, budget))?;
    policy.extend(stages.cached_policy(out, "perseus", &fp, &mut resumed, || {
        let (iterations, limit, steps, seed) = budget;
        let trials = (p.trials, p.horizon, seeds.trials);
        Ok(vec![baseline::perseus(
            &small, iterations, limit, steps, seed, trials,
        )?])
    })?);
    bar.inc(1);
    bar.finish_and_clear();
    timings.push((
        "policy planning and evaluation".into(),
        t.elapsed().as_secs_f64(),
        resumed,
    ));
    write_csv(
        &out.join("policy.csv"),
        PolicyRow::CSV_HEADER,
        policy.iter().map(|r| r.row.to_csv_line()),
    )?;
    write_csv(
        &out.join("policy-grid.csv"),
        PolicyRow::CSV_HEADER,
        policy_grid.iter().map(|r| r.row.to_csv_line()),
    )?;

    // Stage 4: where E-PCA loses against the baseline, the 200-state
    // comparison at equal planning time, and the sense_reward sensitivity.
    let t = Instant::now();
    let mut resumed = true;
    let best_bases = |name: &str| {
        let rows: Vec<&PolicyResult> = policy.iter().filter(|r| r.row.controller == name).collect();
        report::best(&rows).and_then(|r| r.row.bases)
    };
    let (best_epca, best_pca) = (best_bases("epca"), best_bases("pca"));
    let mut support_sizes = Vec::new();
    if let Some(bases) = best_epca {
        for &size in &b.support_sizes {
            let name = format!("epca-{bases:02}-support-{size}");
            let fp = stages.fingerprint(
                &name,
                &(&eval_inputs, &p.epca, seeds.policy_epca, bases, size),
            )?;
            support_sizes.extend(stages.cached_policy(out, &name, &fp, &mut resumed, || {
                let mut ps = p.clone();
                ps.grid_points = size;
                ps.trials = p.selection_trials;
                let seeds = Seeds {
                    trials: seeds.selection,
                    ..seeds
                };
                let scoring = Scoring {
                    problem: &small,
                    training: &training,
                    support: p.support,
                    p: &ps,
                    seeds,
                    select: false,
                };
                scoring.fit_and_score("epca", bases)
            })?);
        }
    }
    let mut large = Vec::new();
    let lb = b.large_bases;
    if epca.len() >= lb {
        let mut ps = p.clone();
        ps.model = c.model.clone();
        ps.trials = b.large_trials;
        let inputs = (
            &epca_fps[lb - 1],
            &ps,
            Support::Training,
            seeds.large_trials,
        );
        let fp = stages.fingerprint("large-epca", &inputs)?;
        let rows = stages.cached_policy(out, "large-epca", &fp, &mut resumed, || {
            // Refitted (the same seed and warm start, so the same model) to
            // count the fit in E-PCA's planning time.
            let t = Instant::now();
            let warm = epca.get(lb.wrapping_sub(2)).filter(|_| c.epca.warm_start);
            let refit = fit_epca(&beliefs, lb, &c.epca, seeds.epca, warm)?;
            let fit_seconds = t.elapsed().as_secs_f64();
            let seeds = Seeds {
                trials: seeds.large_trials,
                ..seeds
            };
            let scoring = Scoring {
                problem: &big,
                training: &beliefs,
                support: Support::Training,
                p: &ps,
                seeds,
                select: false,
            };
            let mut rows = scoring.score("epca", &refit)?;
            for r in &mut rows {
                r.plan_seconds = r.plan_seconds.map(|p| p + fit_seconds);
            }
            Ok(rows)
        })?;
        let budget = rows[0].plan_seconds.unwrap_or(0.0);
        let fp = stages.fingerprint(
            "large-perseus",
            &(&fp, budget, b.belief_steps, seeds.perseus),
        )?;
        let perseus = stages.cached_policy(out, "large-perseus", &fp, &mut resumed, || {
            let trials = (ps.trials, ps.horizon, seeds.large_trials);
            Ok(vec![baseline::perseus(
                &big,
                usize::MAX,
                budget,
                b.belief_steps,
                seeds.perseus,
                trials,
            )?])
        })?;
        large.extend(rows);
        large.extend(perseus);
    }
    let alternative = Toy::new(settings.sensitivity_model())?;
    let mut ps = p.clone();
    ps.model = settings.sensitivity_model();
    ps.trials = settings.sensitivity.trials;
    let sens_inputs = (&pbeliefs_fp, &ps, seeds.sensitivity);
    let mut sensitivity = Vec::new();
    let sens_seeds = Seeds {
        trials: seeds.sensitivity,
        ..seeds
    };
    for (method, bases) in [("epca", best_epca), ("pca", best_pca)] {
        let Some(bases) = bases else { continue };
        let name = format!("sensitivity-{method}-{bases:02}");
        let fp = stages.fingerprint(&name, &(&sens_inputs, &p.epca, seeds.policy_epca, bases))?;
        sensitivity.extend(stages.cached_policy(out, &name, &fp, &mut resumed, || {
            let scoring = Scoring {
                problem: &alternative,
                training: &training,
                support: p.support,
                p: &ps,
                seeds: sens_seeds,
                select: false,
            };
            scoring.fit_and_score(method, bases)
        })?);
    }
    for heuristic in [
        Heuristic::Ml,
        Heuristic::Amdp,
        Heuristic::Entropy,
        Heuristic::Qmdp,
    ] {
        let name = format!("sensitivity-{}", heuristic.name());
        let fp = stages.fingerprint(&name, &sens_inputs)?;
        sensitivity.extend(stages.cached_policy(out, &name, &fp, &mut resumed, || {
            let row = evaluate_heuristic(&alternative, heuristic, &ps, seeds.sensitivity)?;
            Ok(vec![PolicyResult::heuristic(row)])
        })?);
    }
    let fp = stages.fingerprint("sensitivity-perseus", &(&sens_inputs, budget))?;
    sensitivity.extend(stages.cached_policy(
        out,
        "sensitivity-perseus",
        &fp,
        &mut resumed,
        || {
            let (iterations, limit, steps, seed) = budget;
            let trials = (ps.trials, ps.horizon, seeds.sensitivity);
            Ok(vec![baseline::perseus(
                &alternative,
                iterations,
                limit,
                steps,
                seed,
                trials,
            )?])
        },
    )?);
    timings.push((
        "baseline comparisons and sense_reward sensitivity".into(),
        t.elapsed().as_secs_f64(),
        resumed,
    ));
    for (file, rows) in [
        ("policy-support.csv", &support_sizes),
        ("policy-large.csv", &large),
        ("policy-sensitivity.csv", &sensitivity),
    ] {
        write_csv(
            &out.join(file),
            PolicyRow::CSV_HEADER,
            rows.iter().map(|r| r.row.to_csv_line()),
        )?;
    }

    let mut measured = Measured {
        settings: settings.clone(),
        quick: opts.quick,
        seed: opts.seed,
        big,
        beliefs,
        pca,
        epca,
        compression,
        policy,
        policy_grid,
        support_sizes,
        large,
        sensitivity,
        timings,
    };
    let t = Instant::now();
    figures::draw_all(&measured, out)?;
    measured
        .timings
        .push(("figures".into(), t.elapsed().as_secs_f64(), false));
    measured
        .timings
        .push(("total".into(), start.elapsed().as_secs_f64(), false));
    write_timings_and_report(out, &measured.timings, &report::render(&measured)?)?;
    eprintln!(
        "toy: wrote {} in {:.1} s",
        out.display(),
        start.elapsed().as_secs_f64()
    );
    Ok(())
}

/// Loads `path` if the stage is done with this fingerprint; otherwise runs
/// `collect`, writes the CSV and stamps the stage.
fn cached_beliefs(
    stages: &Stages,
    stage: &str,
    fingerprint: &str,
    path: &Path,
    toy: &Toy,
    timings: &mut Vec<(String, f64, bool)>,
    collect: impl FnOnce() -> Result<BeliefSet>,
) -> Result<BeliefSet> {
    let t = Instant::now();
    if stages.is_done(stage, fingerprint, &[path.to_path_buf()]) {
        let states = toy.pomdp().n_states();
        let read = read_beliefs(path).and_then(|set| {
            anyhow::ensure!(
                set.n_states() == states,
                "beliefs over {} states, the model has {states}",
                set.n_states()
            );
            Ok(set)
        });
        match read {
            Ok(set) => {
                timings.push((
                    format!("{stage} (read back)"),
                    t.elapsed().as_secs_f64(),
                    true,
                ));
                return Ok(set);
            }
            Err(e) => eprintln!(
                "warning: {} does not load ({e:#}): recomputing it",
                path.display()
            ),
        }
    }
    let set = collect()?;
    let names: Vec<String> = (0..set.n_states())
        .map(|s| toy.pomdp().states().describe(s))
        .collect();
    write_beliefs(path, &set, &names)?;
    stages.mark_done(stage, fingerprint)?;
    timings.push((stage.to_string(), t.elapsed().as_secs_f64(), false));
    Ok(set)
}

/// A fitted model saved at `path`: loaded when its stage is done (and it
/// loads, with `bases` bases over `dim` states), otherwise fitted, saved
/// atomically and stamped; a saved model that fails to load or has other
/// sizes is named in a warning and refitted. Clears `resumed` when it fits.
#[allow(clippy::too_many_arguments)]
fn cached_model<M: FittedModel>(
    stages: &Stages,
    path: &Path,
    stage: &str,
    fingerprint: &str,
    (bases, dim): (usize, usize),
    resumed: &mut bool,
    load: impl FnOnce(&Path) -> Result<M>,
    save: impl FnOnce(&M, &Path) -> Result<()>,
    fit: impl FnOnce() -> Result<M>,
) -> Result<M> {
    if stages.is_done(stage, fingerprint, &[path.to_path_buf()]) {
        let loaded = load(path).and_then(|m| {
            anyhow::ensure!(
                m.n_bases() == bases && m.dim() == dim,
                "{} bases over {} states, the stage fits {bases} over {dim}",
                m.n_bases(),
                m.dim()
            );
            Ok(m)
        });
        match loaded {
            Ok(model) => return Ok(model),
            Err(e) => eprintln!(
                "warning: {} does not load ({e:#}): recomputing it",
                path.display()
            ),
        }
    }
    *resumed = false;
    let model = fit()?;
    save_atomic(path, |tmp| save(&model, tmp))?;
    stages.mark_done(stage, fingerprint)?;
    Ok(model)
}

/// Where and how a compressed controller is scored: on `problem`, planned
/// through a compressor fitted to `training`, with the support, settings
/// and seeds given, and on the selection trials too when `select`.
#[derive(Clone, Copy)]
struct Scoring<'a> {
    problem: &'a Toy,
    training: &'a BeliefSet,
    support: Support,
    p: &'a PolicySettings,
    seeds: Seeds,
    select: bool,
}

impl Scoring<'_> {
    /// Fits the compressor of `method` (`"epca"`: E-PCA with `p.epca` and
    /// `seeds.policy_epca`, from a random start; `"pca"`: PCA) with `bases`
    /// bases to the training beliefs, then [`Scoring::score`]: the one
    /// place the E-PCA and PCA controllers differ.
    fn fit_and_score(self, method: &str, bases: usize) -> Result<Vec<PolicyResult>> {
        let (training, epca) = (self.training, &self.p.epca);
        match method {
            "epca" => self.score(
                method,
                &fit_epca(training, bases, epca, self.seeds.policy_epca, None)?,
            ),
            "pca" => self.score(method, &fit_pca(training, bases)?),
            other => anyhow::bail!("no compressor is called {other:?} (epca or pca)"),
        }
    }

    /// Plans on the belief MDP seen through `compressor` and scores both of
    /// its controllers (the paper's, then the lookahead) on the trials of
    /// `seeds.trials`, and on the selection trials when `select`.
    fn score<C: FittedModel>(self, method: &str, compressor: &C) -> Result<Vec<PolicyResult>> {
        let kl = error_row(method, compressor, self.training)?.mean_kl;
        let c = evaluate_compressed(
            self.problem,
            method,
            compressor,
            self.training,
            self.support,
            self.p,
            self.seeds.trials,
            self.select.then_some(self.seeds.selection),
        )?;
        Ok([c.paper, c.lookahead]
            .into_iter()
            .map(|row| PolicyResult {
                row,
                support_points: Some(c.support_points),
                initial_value: Some(c.initial_value),
                training_kl: Some(kl),
                plan_seconds: Some(c.plan_seconds),
                perseus: None,
            })
            .collect())
    }
}

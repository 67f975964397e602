//! The reproduction pipeline the map scenarios share (`cargo xtask
//! reproduce wean|longwood`): the map, the cell-grid beliefs and their PCA
//! and E-PCA fits (Figures 12, 13), the policy problem's training beliefs,
//! compressed controllers, heuristics and the Perseus baseline (Figures
//! 16-18), the CSVs, both models as `.pomdp` files, then the scenario's
//! own figures and report. A [`Scenario`] says what differs.

mod baseline;
pub mod figures;
pub mod report;

use std::fs;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result};
use belief_filter::BeliefSet;
use epca::{Compressor, ErrorRow, FittedModel};
use pomdp_model::format::to_pomdp_string;
use scenarios::maps::{OccupancyMap, read_map};
use scenarios::nav::{GridNavigation, NavProblem};
use scenarios::navigation::{
    MapExperiment, Method, ModelConfig, NavEvaluation, NavPolicy, OnlineController, SupportMetric,
    collect_training_beliefs, evaluate_compressed, evaluate_heuristic,
};
use scenarios::toy::{error_row, fit_epca, fit_pca};
use scenarios::wean::collect_grid_beliefs;
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

use crate::files::{
    read_beliefs, write_atomic, write_beliefs, write_csv, write_timings_and_report,
};
use crate::progress;
use crate::stage::{CodeFingerprint, Stages};

/// An E-PCA fit of beliefs (the exponential family, eq. 11).
pub type EpcaFit = epca::EpcaModel<epca::Exponential>;

/// What the command line asked for (shared by every map scenario: wean,
/// longwood, people).
#[derive(Debug, Clone)]
pub struct Options {
    /// Output folder.
    pub out: PathBuf,
    /// The settings file.
    pub config: PathBuf,
    /// A map file (`None`: the scenario's shared map if present, else its fixture).
    pub map: Option<PathBuf>,
    /// The workspace root (for the default maps).
    pub root: PathBuf,
    /// Master seed.
    pub seed: u64,
    /// CI size.
    pub quick: bool,
    /// Recompute every stage.
    pub fresh: bool,
}

/// What a map scenario adds to the shared pipeline.
pub trait Scenario: Sized {
    /// The policy problem's model constants.
    type Config: ModelConfig;
    /// What the compression stage computes besides the errors and the
    /// example (Longwood's Figure 4), saved with the stage.
    type Extra: Serialize + DeserializeOwned;
    /// `wean`, `longwood`: the progress and file prefix.
    const NAME: &'static str;
    /// The shared CARMEN map, under `../shared/data/maps/`.
    const SHARED_MAP: &'static str;
    /// The project's own map, under `fixtures/`.
    const FIXTURE_MAP: &'static str;
    /// The figure number of the compression example (`fig12`, `fig13`).
    const EXAMPLE_FIGURE: &'static str;
    /// Bases of the example's reconstruction.
    const EXAMPLE_BASES: usize;

    /// The sample belief the example shows.
    fn example_index(grid: &GridNavigation, beliefs: &BeliefSet) -> usize;
    /// The extra result, from the E-PCA fit with [`Self::EXAMPLE_BASES`] bases.
    fn extra(
        grid: &GridNavigation,
        beliefs: &BeliefSet,
        model: &EpcaFit,
        seed: u64,
    ) -> Result<Self::Extra>;
    /// Draws every figure into `out`.
    fn draw(m: &Measured<Self>, out: &Path) -> Result<()>;
    /// The report text.
    fn report(m: &Measured<Self>) -> String;
}

/// The seeds of the random stages, all derived from the master seed.
#[derive(Debug, Clone, Copy, Serialize)]
struct Seeds {
    beliefs: u64,
    epca: u64,
    policy_beliefs: u64,
    policy_epca: u64,
    trials: u64,
    perseus: u64,
    extra: u64,
}

impl Seeds {
    fn from_master(seed: u64) -> Self {
        Self {
            beliefs: seed,
            epca: seed.wrapping_add(1),
            policy_beliefs: seed.wrapping_add(2),
            policy_epca: seed.wrapping_add(3),
            trials: seed.wrapping_add(4),
            perseus: seed.wrapping_add(5),
            extra: seed.wrapping_add(6),
        }
    }
}

/// The map used and why.
#[derive(Debug, Clone, Serialize)]
pub struct MapChoice {
    /// Its path.
    pub path: PathBuf,
    /// "--map", "shared" or "fixture".
    pub source: &'static str,
    /// FNV-1a hash of its bytes (stage stamps depend on it).
    pub hash: u64,
}

/// The map named by `--map`, else `../shared/data/maps/{shared}`, else
/// `fixtures/{fixture}`.
pub(crate) fn choose_map(
    root: &Path,
    map: Option<&PathBuf>,
    shared: &str,
    fixture: &str,
) -> Result<(MapChoice, OccupancyMap)> {
    let shared = root.join("../shared/data/maps").join(shared);
    let (path, source) = match map {
        Some(p) => (p.clone(), "--map"),
        None if shared.exists() => (shared, "shared"),
        None => (root.join("fixtures").join(fixture), "fixture"),
    };
    let bytes =
        fs::read(&path).with_context(|| format!("cannot read the map {}", path.display()))?;
    let hash = bytes.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    });
    let map = read_map(&path).with_context(|| format!("in the map {}", path.display()))?;
    Ok((MapChoice { path, source, hash }, map))
}

/// The compression experiment's sample belief and its reconstructions.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Example {
    /// Index of the belief in `beliefs.csv`.
    pub index: usize,
    /// Bases of the reconstruction.
    pub bases: usize,
    /// The E-PCA reconstruction.
    pub epca: Vec<f64>,
    /// The PCA reconstruction with as many bases (shifted non-negative, renormalised).
    pub pca: Vec<f64>,
}

/// Everything the figures and the report are drawn from.
pub struct Measured<S: Scenario> {
    /// The settings actually used (quick applied).
    pub settings: MapExperiment<S::Config>,
    /// Whether this was a `--quick` run.
    pub quick: bool,
    /// The master seed.
    pub seed: u64,
    /// The map and its provenance.
    pub map_choice: MapChoice,
    /// The map as read.
    pub map: OccupancyMap,
    /// The cell-grid problem of the compression experiment.
    pub grid: GridNavigation,
    /// Its sample beliefs.
    pub beliefs: BeliefSet,
    /// `compression.csv`.
    pub compression: Vec<ErrorRow>,
    /// The compression experiment's sample belief.
    pub example: Example,
    /// The scenario's extra result.
    pub extra: S::Extra,
    /// The policy problem.
    pub model: <S::Config as ModelConfig>::Problem,
    /// Mean KL of each compressed controller's compressor on its training beliefs.
    pub training_kl: Vec<(Method, f64)>,
    /// P(at the goal) of each training belief: a plan declares only from
    /// support points confident of the goal.
    pub training_goal_mass: Vec<f64>,
    /// The evaluations, in `policy.csv` order.
    pub policy: Vec<NavEvaluation>,
    /// (stage, seconds, resumed) in order.
    pub timings: Vec<(String, f64, bool)>,
}

impl<S: Scenario> Measured<S> {
    /// The evaluation named `name`.
    pub fn find(&self, name: &str) -> Option<&NavEvaluation> {
        self.policy.iter().find(|e| e.controller == name)
    }

    /// Mean KL of `method` with `bases` bases in `compression.csv`.
    pub fn kl_at(&self, method: &str, bases: usize) -> Option<f64> {
        self.compression
            .iter()
            .find(|r| r.method == method && r.bases == bases)
            .map(|r| r.mean_kl)
    }

    /// Mean KL of the policy's `method` compressor on its training beliefs.
    pub fn training_kl(&self, method: Method) -> Option<f64> {
        self.training_kl
            .iter()
            .find(|(m, _)| *m == method)
            .map(|&(_, kl)| kl)
    }
}

/// Runs (or resumes) every stage and writes all outputs into `opts.out`.
pub fn reproduce<S: Scenario>(opts: &Options) -> Result<()> {
    let start = Instant::now();
    let name = S::NAME;
    let (map_choice, map) =
        choose_map(&opts.root, opts.map.as_ref(), S::SHARED_MAP, S::FIXTURE_MAP)?;
    eprintln!(
        "{name}: map {} ({}; {} x {} cells of {} m)",
        map_choice.path.display(),
        match map_choice.source {
            "--map" => "given by --map".to_string(),
            "shared" => format!("the shared CARMEN {}", S::SHARED_MAP),
            _ => format!(
                "the project's fixture {}; ../shared/data/maps/{} not found",
                S::FIXTURE_MAP,
                S::SHARED_MAP
            ),
        },
        map.width(),
        map.height(),
        map.resolution()
    );
    let text = fs::read_to_string(&opts.config)
        .with_context(|| format!("cannot read the settings file {}", opts.config.display()))?;
    let full = MapExperiment::<S::Config>::from_toml(&text)
        .with_context(|| format!("in {}", opts.config.display()))?;
    let settings = if opts.quick { full.quick() } else { full };
    let out = &opts.out;
    fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    let stages = Stages::new(out, CodeFingerprint::of_running_binary()?, opts.fresh);
    let seeds = Seeds::from_master(opts.seed);
    let mut timings = Vec::new();

    let grid = GridNavigation::new(&map, settings.grid.clone())?;
    let model = settings.model.build(&map)?;
    write_atomic(
        &out.join(format!("{name}-grid.pomdp")),
        to_pomdp_string(grid.pomdp())?.as_bytes(),
    )?;
    write_atomic(
        &out.join(format!("{name}-{}.pomdp", policy_model_name(&settings))),
        to_pomdp_string(model.pomdp())?.as_bytes(),
    )?;

    // Stage 1: the cell-grid sample beliefs (Figures 12, 13).
    let c = &settings.compression;
    let beliefs_fp = stages.fingerprint(
        "beliefs",
        &(map_choice.hash, &settings.grid, c, seeds.beliefs),
    )?;
    let beliefs = cached_beliefs(
        &stages,
        "beliefs",
        &beliefs_fp,
        &out.join("beliefs.csv"),
        grid.pomdp(),
        &mut timings,
        || Ok(collect_grid_beliefs(&grid, c, seeds.beliefs)?),
    )?;

    // Stage 2: PCA and E-PCA for 1..=max bases, the example and the extra.
    let t = Instant::now();
    let fit_fp = stages.fingerprint(
        "compression",
        &(&beliefs_fp, &c.epca, c.max_bases, seeds.epca, seeds.extra),
    )?;
    let csv = out.join("compression.csv");
    let example_path = out.join(format!("{}-example.json", S::EXAMPLE_FIGURE));
    let extra_path = out.join("compression-extra.json");
    let outputs = [csv.clone(), example_path.clone(), extra_path.clone()];
    let resumed = stages.is_done("compression", &fit_fp, &outputs);
    let (compression, example, extra) = if resumed {
        (
            read_error_rows(&csv)?,
            serde_json::from_str(&fs::read_to_string(&example_path)?)?,
            serde_json::from_str(&fs::read_to_string(&extra_path)?)?,
        )
    } else {
        let (rows, example, extra) = fit_all::<S>(&grid, &beliefs, c, seeds)?;
        write_csv(
            &csv,
            ErrorRow::CSV_HEADER,
            rows.iter().map(ErrorRow::to_csv_line),
        )?;
        write_atomic(&example_path, serde_json::to_string(&example)?.as_bytes())?;
        write_atomic(&extra_path, serde_json::to_string(&extra)?.as_bytes())?;
        stages.mark_done("compression", &fit_fp)?;
        (rows, example, extra)
    };
    timings.push((
        "PCA and E-PCA fits".into(),
        t.elapsed().as_secs_f64(),
        resumed,
    ));

    // Stage 3: the policies.
    let p = &settings.policy;
    let pbeliefs_fp = stages.fingerprint(
        "policy-beliefs",
        &(
            map_choice.hash,
            &settings.model,
            p.beliefs,
            p.explore_probability,
            p.declare_threshold,
            p.collect_horizon,
            p.collector_motion,
            seeds.policy_beliefs,
        ),
    )?;
    let training = cached_beliefs(
        &stages,
        "policy-beliefs",
        &pbeliefs_fp,
        &out.join("policy-beliefs.csv"),
        model.pomdp(),
        &mut timings,
        || Ok(collect_training_beliefs(&model, p, seeds.policy_beliefs)?),
    )?;
    let t = Instant::now();
    let bar = progress::bar(
        "policies",
        (p.methods.len() + p.heuristics.len() + 1) as u64,
    );
    let eval_inputs = (
        &pbeliefs_fp,
        p.grid_points,
        p.observation_floor,
        p.cap,
        p.declare_ends_episode,
        p.value_floor,
        p.neighbours,
        p.trials,
        p.table2_trials,
        p.horizon,
        seeds.trials,
    );
    let mut policy = Vec::new();
    let mut training_kl = Vec::new();
    let mut all_resumed = true;
    for &method in &p.methods {
        let label = method.name();
        bar.set_message(format!("{label}: fit, plan and trials"));
        let fp = stages.fingerprint(label, &(&eval_inputs, &p.epca, seeds.policy_epca, p.bases))?;
        let ctx = PolicyStage {
            model: &model,
            training: &training,
            settings: p,
            stages: &stages,
            out,
            seed: seeds.trials,
        };
        let (kl, rows) = match method {
            Method::Epca => ctx.compressed(
                &fit_epca(&training, p.bases, &p.epca, seeds.policy_epca, None)?,
                method,
                SupportMetric::Beliefs,
                &fp,
                &mut all_resumed,
            )?,
            Method::Pca => ctx.compressed(
                &fit_pca(&training, p.bases)?,
                method,
                SupportMetric::Coordinates,
                &fp,
                &mut all_resumed,
            )?,
        };
        training_kl.push((method, kl));
        policy.extend(rows);
        bar.inc(1);
    }
    for &heuristic in &p.heuristics {
        let label = heuristic.name();
        bar.set_message(label);
        let fp = stages.fingerprint(label, &(&eval_inputs, heuristic))?;
        policy.push(stages.cached_policy(out, label, &fp, &mut all_resumed, || {
            Ok(evaluate_heuristic(
                &model,
                heuristic,
                &training,
                p,
                seeds.trials,
            )?)
        })?);
        bar.inc(1);
    }
    bar.set_message("perseus");
    let b = &settings.baseline;
    let fp = stages.fingerprint(
        "perseus",
        &(
            &eval_inputs,
            b,
            seeds.perseus,
            &p.epca,
            p.bases,
            seeds.policy_epca,
        ),
    )?;
    policy.push(
        stages.cached_policy(out, "perseus", &fp, &mut all_resumed, || {
            // The `epca` row's fit (same beliefs, settings and seed), for
            // the seeding episodes of its controller.
            let fit = fit_epca(&training, p.bases, &p.epca, seeds.policy_epca, None)?;
            baseline::perseus(
                &model,
                b,
                &training,
                p,
                &fit,
                seeds.perseus,
                p.trial_params(seeds.trials),
            )
        })?,
    );
    bar.finish_and_clear();
    timings.push((
        "policy planning and evaluation".into(),
        t.elapsed().as_secs_f64(),
        all_resumed,
    ));
    write_csv(
        &out.join("policy.csv"),
        NavEvaluation::CSV_HEADER,
        policy.iter().map(NavEvaluation::to_csv_line),
    )?;

    let training_goal_mass = (0..training.len())
        .map(|j| {
            let b = training.belief(j);
            (0..b.len())
                .filter(|&s| model.is_goal_state(s))
                .map(|s| b[s])
                .sum()
        })
        .collect();
    let mut measured = Measured::<S> {
        settings: settings.clone(),
        quick: opts.quick,
        seed: opts.seed,
        map_choice,
        map,
        grid,
        beliefs,
        compression,
        example,
        extra,
        model,
        training_kl,
        training_goal_mass,
        policy,
        timings,
    };
    let t = Instant::now();
    S::draw(&measured, out)?;
    measured
        .timings
        .push(("figures".into(), t.elapsed().as_secs_f64(), false));
    measured
        .timings
        .push(("total".into(), start.elapsed().as_secs_f64(), false));
    for e in &measured.policy {
        if let Some((plan, trials)) = e.seconds {
            let t = &mut measured.timings;
            t.push((format!("{} planning", e.controller), plan, false));
            t.push((format!("{} trials", e.controller), trials, false));
        }
    }
    write_timings_and_report(out, &measured.timings, &S::report(&measured))?;
    eprintln!(
        "{name}: wrote {} in {:.1} s",
        out.display(),
        start.elapsed().as_secs_f64()
    );
    Ok(())
}

/// What a compressed controller's rows need.
struct PolicyStage<'a, P> {
    model: &'a P,
    training: &'a BeliefSet,
    settings: &'a NavPolicy,
    stages: &'a Stages,
    out: &'a Path,
    seed: u64,
}

impl<P: NavProblem> PolicyStage<'_, P> {
    /// The fit's mean KL on the training beliefs, and its two controllers'
    /// rows (the stage `method`, resumed when done with `fingerprint`).
    fn compressed<C: Compressor + FittedModel + Clone + 'static>(
        &self,
        fit: &C,
        method: Method,
        metric: SupportMetric,
        fingerprint: &str,
        resumed: &mut bool,
    ) -> Result<(f64, Vec<NavEvaluation>)> {
        let label = method.name();
        let kl = error_row(label, fit, self.training)?.mean_kl;
        let both = [OnlineController::Lookahead, OnlineController::Table2];
        let rows = self
            .stages
            .cached_policy(self.out, label, fingerprint, resumed, || {
                Ok(evaluate_compressed(
                    self.model,
                    label,
                    fit,
                    metric,
                    self.training,
                    &both,
                    self.settings,
                    self.seed,
                )?)
            })?;
        Ok((kl, rows))
    }
}

/// `corridor` or `headed`: the second `.pomdp` file's suffix, the
/// settings table's name.
fn policy_model_name<M: ModelConfig>(_: &MapExperiment<M>) -> &'static str {
    M::TABLE
}

/// PCA and E-PCA for 1..=max bases (E-PCA warm-started from the previous
/// fit when the settings say so), the example's reconstructions and the
/// scenario's extra result at [`Scenario::EXAMPLE_BASES`].
fn fit_all<S: Scenario>(
    grid: &GridNavigation,
    beliefs: &BeliefSet,
    c: &scenarios::navigation::MapCompression,
    seeds: Seeds,
) -> Result<(Vec<ErrorRow>, Example, S::Extra)> {
    let bar = progress::bar("fitting", 2 * c.max_bases as u64);
    let mut pca_rows = Vec::new();
    let mut epca_rows = Vec::new();
    let example_bases = S::EXAMPLE_BASES.min(c.max_bases);
    let index = S::example_index(grid, beliefs);
    let mut example = Example {
        index,
        bases: example_bases,
        epca: Vec::new(),
        pca: Vec::new(),
    };
    let mut extra = None;
    let mut previous: Option<EpcaFit> = None;
    for l in 1..=c.max_bases {
        bar.set_message(format!("pca, {l} bases"));
        let model = fit_pca(beliefs, l)?;
        pca_rows.push(error_row("pca", &model, beliefs)?);
        if l == example_bases {
            example.pca = pca_for_display(&model.reconstruct(column(&model, index))?);
        }
        bar.inc(1);
        bar.set_message(format!("epca, {l} bases"));
        let warm = previous.as_ref().filter(|_| c.epca.warm_start);
        let model = fit_epca(beliefs, l, &c.epca, seeds.epca, warm)?;
        epca_rows.push(error_row("epca", &model, beliefs)?);
        if l == example_bases {
            example.epca = model.reconstruct(column(&model, index))?;
            extra = Some(S::extra(grid, beliefs, &model, seeds.extra)?);
        }
        previous = Some(model);
        bar.inc(1);
    }
    bar.finish_and_clear();
    let extra = extra.context("the compression stage needs max_bases >= 1")?;
    let rows = pca_rows.into_iter().chain(epca_rows).collect();
    Ok((rows, example, extra))
}

/// The training coordinates of belief `j`.
fn column<M: FittedModel>(model: &M, j: usize) -> &[f64] {
    let l = model.n_bases();
    &model.training_coordinates()[j * l..(j + 1) * l]
}

/// A PCA reconstruction made displayable as the KL of footnote 4 sees it:
/// shifted non-negative, floored at 1e-12, renormalised.
pub(crate) fn pca_for_display(r: &[f64]) -> Vec<f64> {
    let min = r.iter().copied().fold(0.0, f64::min);
    let shifted: Vec<f64> = r.iter().map(|v| (v - min).max(1e-12)).collect();
    let total: f64 = shifted.iter().sum();
    shifted.iter().map(|v| v / total).collect()
}

pub(crate) fn read_error_rows(path: &Path) -> Result<Vec<ErrorRow>> {
    let text = fs::read_to_string(path)?;
    text.lines()
        .skip(1)
        .map(|line| {
            let f: Vec<&str> = line.split(',').collect();
            anyhow::ensure!(f.len() == 6, "{}: bad row {line:?}", path.display());
            Ok(ErrorRow {
                method: f[0].to_string(),
                bases: f[1].parse()?,
                mean_kl: f[2].parse()?,
                std_kl: f[3].parse()?,
                mean_l2: f[4].parse()?,
                std_l2: f[5].parse()?,
            })
        })
        .collect()
}

/// Loads `path` if the stage is done with this fingerprint; otherwise runs
/// `collect`, writes the CSV and stamps the stage.
pub(crate) fn cached_beliefs(
    stages: &Stages,
    stage: &str,
    fingerprint: &str,
    path: &Path,
    pomdp: &pomdp_model::Pomdp,
    timings: &mut Vec<(String, f64, bool)>,
    collect: impl FnOnce() -> Result<BeliefSet>,
) -> Result<BeliefSet> {
    let t = Instant::now();
    if stages.is_done(stage, fingerprint, &[path.to_path_buf()]) {
        let set = read_beliefs(path)?;
        timings.push((
            format!("{stage} (read back)"),
            t.elapsed().as_secs_f64(),
            true,
        ));
        return Ok(set);
    }
    let set = collect()?;
    let names: Vec<String> = (0..set.n_states())
        .map(|s| pomdp.states().describe(s))
        .collect();
    write_beliefs(path, &set, &names)?;
    stages.mark_done(stage, fingerprint)?;
    timings.push((stage.to_string(), t.elapsed().as_secs_f64(), false));
    Ok(set)
}

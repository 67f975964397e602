//! `cargo xtask reproduce wean`: Figure 12 (compression of 799-state
//! beliefs on the Wean Hall map) and Figures 16-17 (policies on the
//! corridor), their CSVs, both models as `.pomdp` files, and `report.md`.

mod baseline;
mod figures;
mod report;

use std::fs;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result};
use belief_filter::BeliefSet;
use epca::{Compressor, ErrorRow, FittedModel};
use pomdp_model::format::to_pomdp_string;
use scenarios::maps::{OccupancyMap, read_map};
use scenarios::nav::{CorridorNavigation, GridNavigation};
use scenarios::toy::{error_row, fit_epca, fit_pca};
use scenarios::wean::{
    CorridorEvaluation, OnlineController, SupportMetric, WeanExperiment, collect_corridor_beliefs,
    collect_grid_beliefs, evaluate_corridor_compressed, evaluate_corridor_heuristic,
};
use serde::{Deserialize, Serialize};

use crate::files::{read_beliefs, write_atomic, write_beliefs, write_csv, write_timings};
use crate::progress;
use crate::stage::{CodeFingerprint, Stages};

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

/// The seeds of the random stages, all derived from the master seed.
#[derive(Debug, Clone, Copy, Serialize)]
struct Seeds {
    beliefs: u64,
    epca: u64,
    policy_beliefs: u64,
    policy_epca: u64,
    trials: u64,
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
            perseus: seed.wrapping_add(5),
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

/// The map named by `--map`, else the shared thickwean.map, else the fixture.
pub(crate) fn choose_map(root: &Path, map: Option<&PathBuf>) -> Result<(MapChoice, OccupancyMap)> {
    let shared = root.join("../shared/data/maps/thickwean.map");
    let (path, source) = match map {
        Some(p) => (p.clone(), "--map"),
        None if shared.exists() => (shared, "shared"),
        None => (root.join("fixtures/wean-like.map"), "fixture"),
    };
    let bytes =
        fs::read(&path).with_context(|| format!("cannot read the map {}", path.display()))?;
    let hash = bytes.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    });
    let map = read_map(&path).with_context(|| format!("in the map {}", path.display()))?;
    Ok((MapChoice { path, source, hash }, map))
}

/// The sample belief of Figure 12 and its reconstructions.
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
pub struct Measured {
    /// The settings actually used (quick applied).
    pub settings: WeanExperiment,
    /// Whether this was a `--quick` run.
    pub quick: bool,
    /// The master seed.
    pub seed: u64,
    /// The map and its provenance.
    pub map_choice: MapChoice,
    /// The map as read.
    pub map: OccupancyMap,
    /// The 799-state problem.
    pub grid: GridNavigation,
    /// Its sample beliefs.
    pub beliefs: BeliefSet,
    /// `compression.csv`.
    pub compression: Vec<ErrorRow>,
    /// Figure 12's sample belief.
    pub example: Example,
    /// The corridor problem.
    pub corridor: CorridorNavigation,
    /// Mean KL of the 5-basis compressors on the corridor training beliefs (E-PCA, PCA).
    pub corridor_kl: (f64, f64),
    /// The evaluations, in `policy.csv` order.
    pub policy: Vec<CorridorEvaluation>,
    /// (stage, seconds, resumed) in order.
    pub timings: Vec<(String, f64, bool)>,
}

/// Runs (or resumes) every stage and writes all outputs into `opts.out`.
pub fn reproduce(opts: &Options) -> Result<()> {
    let start = Instant::now();
    let (map_choice, map) = choose_map(&opts.root, opts.map.as_ref())?;
    eprintln!(
        "wean: map {} ({}; {} x {} cells of {} m)",
        map_choice.path.display(),
        match map_choice.source {
            "--map" => "given by --map",
            "shared" => "the shared CARMEN thickwean.map",
            _ => "the project's Wean-like fixture; ../shared/data/maps/thickwean.map not found",
        },
        map.width(),
        map.height(),
        map.resolution()
    );
    let text = fs::read_to_string(&opts.config)
        .with_context(|| format!("cannot read the settings file {}", opts.config.display()))?;
    let full = WeanExperiment::from_toml(&text)
        .with_context(|| format!("in {}", opts.config.display()))?;
    let settings = if opts.quick { full.quick() } else { full };
    let out = &opts.out;
    fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    let stages = Stages::new(out, CodeFingerprint::of_running_binary()?, opts.fresh);
    let seeds = Seeds::from_master(opts.seed);
    let mut timings = Vec::new();

    let grid = GridNavigation::new(&map, settings.grid.clone())?;
    let corridor = CorridorNavigation::new(&map, settings.corridor.clone())?;
    write_atomic(
        &out.join("wean-grid.pomdp"),
        to_pomdp_string(grid.pomdp())?.as_bytes(),
    )?;
    write_atomic(
        &out.join("wean-corridor.pomdp"),
        to_pomdp_string(corridor.pomdp())?.as_bytes(),
    )?;

    // Stage 1: the 799-state sample beliefs (Figure 12).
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

    // Stage 2: PCA and E-PCA for 1..=max bases, their errors and the example.
    let t = Instant::now();
    let fit_fp = stages.fingerprint(
        "compression",
        &(&beliefs_fp, &c.epca, c.max_bases, seeds.epca),
    )?;
    let csv = out.join("compression.csv");
    let example_path = out.join("fig12-example.json");
    let resumed = stages.is_done("compression", &fit_fp, &[csv.clone(), example_path.clone()]);
    let (compression, example) = if resumed {
        (
            read_error_rows(&csv)?,
            serde_json::from_str(&fs::read_to_string(&example_path)?)?,
        )
    } else {
        let bar = progress::bar("fitting", 2 * c.max_bases as u64);
        let mut pca_rows = Vec::new();
        let mut epca_rows = Vec::new();
        let example_bases = 5.min(c.max_bases);
        let index = figures::example_index(&beliefs);
        let mut example = Example {
            index,
            bases: example_bases,
            epca: Vec::new(),
            pca: Vec::new(),
        };
        for l in 1..=c.max_bases {
            bar.set_message(format!("pca, {l} bases"));
            let model = fit_pca(&beliefs, l)?;
            pca_rows.push(error_row("pca", &model, &beliefs)?);
            if l == example_bases {
                example.pca = pca_for_display(&model.reconstruct(column(&model, index))?);
            }
            bar.inc(1);
            bar.set_message(format!("epca, {l} bases"));
            let model = fit_epca(&beliefs, l, &c.epca, seeds.epca, None)?;
            epca_rows.push(error_row("epca", &model, &beliefs)?);
            if l == example_bases {
                example.epca = model.reconstruct(column(&model, index))?;
            }
            bar.inc(1);
        }
        bar.finish_and_clear();
        let rows: Vec<ErrorRow> = pca_rows.into_iter().chain(epca_rows).collect();
        write_csv(
            &csv,
            ErrorRow::CSV_HEADER,
            rows.iter().map(ErrorRow::to_csv_line),
        )?;
        write_atomic(&example_path, serde_json::to_string(&example)?.as_bytes())?;
        stages.mark_done("compression", &fit_fp)?;
        (rows, example)
    };
    timings.push((
        "PCA and E-PCA fits".into(),
        t.elapsed().as_secs_f64(),
        resumed,
    ));

    // Stage 3: the corridor policies (Figures 16-17).
    let p = &settings.policy;
    let pbeliefs_fp = stages.fingerprint(
        "policy-beliefs",
        &(
            map_choice.hash,
            &settings.corridor,
            p.beliefs,
            p.explore_probability,
            p.declare_threshold,
            p.collect_horizon,
            seeds.policy_beliefs,
        ),
    )?;
    let training = cached_beliefs(
        &stages,
        "policy-beliefs",
        &pbeliefs_fp,
        &out.join("policy-beliefs.csv"),
        corridor.pomdp(),
        &mut timings,
        || {
            Ok(collect_corridor_beliefs(
                &corridor,
                p,
                seeds.policy_beliefs,
            )?)
        },
    )?;
    let t = Instant::now();
    let bar = progress::bar("policies", 4);
    let eval_inputs = (
        &pbeliefs_fp,
        p.grid_points,
        p.observation_floor,
        p.trials,
        p.horizon,
        seeds.trials,
    );
    let mut policy = Vec::new();
    let mut all_resumed = true;
    let both = [OnlineController::Lookahead, OnlineController::Table2];
    bar.set_message("epca");
    let epca_model = fit_epca(&training, p.bases, &p.epca, seeds.policy_epca, None)?;
    let epca_kl = error_row("epca", &epca_model, &training)?.mean_kl;
    let fp = stages.fingerprint("epca", &(&eval_inputs, &p.epca, seeds.policy_epca, p.bases))?;
    policy.extend(
        stages.cached_policy(out, "epca", &fp, &mut all_resumed, || {
            Ok(evaluate_corridor_compressed(
                &corridor,
                "epca",
                &epca_model,
                SupportMetric::Beliefs,
                &training,
                &both,
                p,
                seeds.trials,
            )?)
        })?,
    );
    bar.inc(1);
    bar.set_message("pca");
    let pca_model = fit_pca(&training, p.bases)?;
    let pca_kl = error_row("pca", &pca_model, &training)?.mean_kl;
    let fp = stages.fingerprint("pca", &(&eval_inputs, p.bases))?;
    policy.extend(stages.cached_policy(out, "pca", &fp, &mut all_resumed, || {
        Ok(evaluate_corridor_compressed(
            &corridor,
            "pca",
            &pca_model,
            SupportMetric::Coordinates,
            &training,
            &both,
            p,
            seeds.trials,
        )?)
    })?);
    bar.inc(1);
    bar.set_message("ml, qmdp");
    let fp = stages.fingerprint("heuristics", &eval_inputs)?;
    policy.extend(
        stages.cached_policy(out, "heuristics", &fp, &mut all_resumed, || {
            Ok(vec![
                evaluate_corridor_heuristic(&corridor, "ml", p, seeds.trials)?,
                evaluate_corridor_heuristic(&corridor, "qmdp", p, seeds.trials)?,
            ])
        })?,
    );
    bar.set_message("perseus");
    let b = &settings.baseline;
    let fp = stages.fingerprint("perseus", &(&eval_inputs, b, seeds.perseus))?;
    policy.extend(
        stages.cached_policy(out, "perseus", &fp, &mut all_resumed, || {
            let trials = (p.trials, p.horizon, seeds.trials);
            Ok(vec![baseline::perseus(
                &corridor,
                b,
                &training,
                seeds.perseus,
                trials,
            )?])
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
        CorridorEvaluation::CSV_HEADER,
        policy.iter().map(CorridorEvaluation::to_csv_line),
    )?;

    let mut measured = Measured {
        settings: settings.clone(),
        quick: opts.quick,
        seed: opts.seed,
        map_choice,
        map,
        grid,
        beliefs,
        compression,
        example,
        corridor,
        corridor_kl: (epca_kl, pca_kl),
        policy,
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
    if let Some((plan, trials)) = measured
        .policy
        .iter()
        .find(|e| e.controller == "perseus")
        .and_then(|e| e.seconds)
    {
        let t = &mut measured.timings;
        t.push(("perseus planning".into(), plan, false));
        t.push(("perseus trials".into(), trials, false));
    }
    write_timings(&out.join("timings.csv"), &measured.timings)?;
    write_atomic(&out.join("report.md"), report::render(&measured).as_bytes())?;
    eprintln!(
        "wean: wrote {} in {:.1} s",
        out.display(),
        start.elapsed().as_secs_f64()
    );
    Ok(())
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

//! `cargo xtask reproduce longwood`: Figure 13 (compression of 8,025-state
//! beliefs on the Longwood map), Figure 4 (a compact and a spread belief
//! and their reconstruction errors) and Figures 2 and 18 (policies on the
//! headed problem from the bottom right to the top left), their CSVs, both
//! models as `.pomdp` files, and `report.md`.

mod beliefs;
mod figures;
mod report;

use std::fs;
use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, Result};
use belief_filter::BeliefSet;
use epca::{Compressor, ErrorRow, FittedModel};
use pomdp_model::format::to_pomdp_string;
use scenarios::longwood::{
    Distances, HeadedEvaluation, HeadedHeuristic, LongwoodExperiment, collect_headed_beliefs,
    evaluate_headed_compressed, evaluate_headed_heuristic,
};
use scenarios::maps::{OccupancyMap, read_map};
use scenarios::nav::{GridNavigation, HeadedNavigation};
use scenarios::toy::{error_row, fit_epca, fit_pca};
use scenarios::wean::collect_grid_beliefs;
use serde::{Deserialize, Serialize};

use crate::files::{write_atomic, write_csv, write_timings};
use crate::progress;
use crate::stage::{CodeFingerprint, Stages};
use crate::wean::{cached_beliefs, read_error_rows};

pub use beliefs::Figure4;

/// What the command line asked for: the same options as every map scenario.
pub use crate::wean::Options;

/// The seeds of the random stages, all derived from the master seed.
#[derive(Debug, Clone, Copy, Serialize)]
struct Seeds {
    beliefs: u64,
    epca: u64,
    figure4: u64,
    policy_beliefs: u64,
    policy_epca: u64,
    trials: u64,
}

impl Seeds {
    fn from_master(seed: u64) -> Self {
        Self {
            beliefs: seed,
            epca: seed.wrapping_add(1),
            figure4: seed.wrapping_add(5),
            policy_beliefs: seed.wrapping_add(2),
            policy_epca: seed.wrapping_add(3),
            trials: seed.wrapping_add(4),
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

/// The map named by `--map`, else the shared longwood.map, else the fixture.
fn choose_map(opts: &Options) -> Result<(MapChoice, OccupancyMap)> {
    let shared = opts.root.join("../shared/data/maps/longwood.map");
    let (path, source) = match &opts.map {
        Some(p) => (p.clone(), "--map"),
        None if shared.exists() => (shared, "shared"),
        None => (opts.root.join("fixtures/longwood-like.map"), "fixture"),
    };
    let bytes =
        fs::read(&path).with_context(|| format!("cannot read the map {}", path.display()))?;
    let hash = bytes.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    });
    let map = read_map(&path).with_context(|| format!("in the map {}", path.display()))?;
    Ok((MapChoice { path, source, hash }, map))
}

/// Figure 13's sample belief and its 6-basis reconstructions.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Example {
    /// Index of the belief in `beliefs.csv`.
    pub index: usize,
    /// Bases of the reconstruction.
    pub bases: usize,
    /// The E-PCA reconstruction.
    pub epca: Vec<f64>,
}

/// Everything the figures and the report are drawn from.
pub struct Measured {
    /// The settings actually used (quick applied).
    pub settings: LongwoodExperiment,
    /// Whether this was a `--quick` run.
    pub quick: bool,
    /// The master seed.
    pub seed: u64,
    /// The map and its provenance.
    pub map_choice: MapChoice,
    /// The 107 × 75 problem of Figure 13.
    pub grid: GridNavigation,
    /// Its sample beliefs.
    pub beliefs: BeliefSet,
    /// `compression.csv`.
    pub compression: Vec<ErrorRow>,
    /// Figure 13's sample belief.
    pub example: Example,
    /// Figure 4's two beliefs.
    pub figure4: Figure4,
    /// The headed problem of Figures 2 and 18.
    pub headed: HeadedNavigation,
    /// Mean KL of the E-PCA compressor of the policy on its training beliefs.
    pub policy_kl: f64,
    /// The evaluations, in `policy.csv` order.
    pub policy: Vec<HeadedEvaluation>,
    /// (stage, seconds, resumed) in order.
    pub timings: Vec<(String, f64, bool)>,
}

/// Runs (or resumes) every stage and writes all outputs into `opts.out`.
pub fn reproduce(opts: &Options) -> Result<()> {
    let start = Instant::now();
    let (map_choice, map) = choose_map(opts)?;
    eprintln!(
        "longwood: map {} ({}; {} x {} cells of {} m)",
        map_choice.path.display(),
        match map_choice.source {
            "--map" => "given by --map",
            "shared" => "the shared CARMEN longwood.map",
            _ => "the project's Longwood-like fixture; ../shared/data/maps/longwood.map not found",
        },
        map.width(),
        map.height(),
        map.resolution()
    );
    let text = fs::read_to_string(&opts.config)
        .with_context(|| format!("cannot read the settings file {}", opts.config.display()))?;
    let full = LongwoodExperiment::from_toml(&text)
        .with_context(|| format!("in {}", opts.config.display()))?;
    let settings = if opts.quick { full.quick() } else { full };
    let out = &opts.out;
    fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    let stages = Stages::new(out, CodeFingerprint::of_running_binary()?, opts.fresh);
    let seeds = Seeds::from_master(opts.seed);
    let mut timings = Vec::new();

    let grid = GridNavigation::new(&map, settings.grid.clone())?;
    let headed = HeadedNavigation::new(&map, settings.headed.clone())?;
    write_atomic(
        &out.join("longwood-grid.pomdp"),
        to_pomdp_string(grid.pomdp())?.as_bytes(),
    )?;
    write_atomic(
        &out.join("longwood-headed.pomdp"),
        to_pomdp_string(headed.pomdp())?.as_bytes(),
    )?;

    // Stage 1: the 8,025-state sample beliefs (Figure 13).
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

    // Stage 2: PCA and E-PCA for 1..=max bases, the example and Figure 4.
    let t = Instant::now();
    let fit_fp = stages.fingerprint(
        "compression",
        &(&beliefs_fp, &c.epca, c.max_bases, seeds.epca, seeds.figure4),
    )?;
    let csv = out.join("compression.csv");
    let example_path = out.join("fig13-example.json");
    let fig4_path = out.join("fig04-beliefs.json");
    let outputs = [csv.clone(), example_path.clone(), fig4_path.clone()];
    let resumed = stages.is_done("compression", &fit_fp, &outputs);
    let (compression, example, figure4) = if resumed {
        (
            read_error_rows(&csv)?,
            serde_json::from_str(&fs::read_to_string(&example_path)?)?,
            serde_json::from_str(&fs::read_to_string(&fig4_path)?)?,
        )
    } else {
        let bar = progress::bar("fitting", 2 * c.max_bases as u64);
        let mut pca_rows = Vec::new();
        let mut epca_rows = Vec::new();
        let example_bases = 6.min(c.max_bases);
        let index = beliefs::example_index(&grid, &beliefs);
        let mut example = Example {
            index,
            bases: example_bases,
            epca: Vec::new(),
        };
        let mut figure4 = None;
        let mut previous = None;
        for l in 1..=c.max_bases {
            bar.set_message(format!("pca, {l} bases"));
            let model = fit_pca(&beliefs, l)?;
            pca_rows.push(error_row("pca", &model, &beliefs)?);
            bar.inc(1);
            bar.set_message(format!("epca, {l} bases"));
            let warm = if c.epca.warm_start {
                previous.as_ref()
            } else {
                None
            };
            let model = fit_epca(&beliefs, l, &c.epca, seeds.epca, warm)?;
            epca_rows.push(error_row("epca", &model, &beliefs)?);
            if l == example_bases {
                example.epca = model.reconstruct(column(&model, index))?;
                figure4 = Some(beliefs::figure4(&grid, &beliefs, &model, seeds.figure4)?);
            }
            previous = Some(model);
            bar.inc(1);
        }
        bar.finish_and_clear();
        let figure4 = figure4.context("Figure 4 needs max_bases >= 1")?;
        let rows: Vec<ErrorRow> = pca_rows.into_iter().chain(epca_rows).collect();
        write_csv(
            &csv,
            ErrorRow::CSV_HEADER,
            rows.iter().map(ErrorRow::to_csv_line),
        )?;
        write_atomic(&example_path, serde_json::to_string(&example)?.as_bytes())?;
        write_atomic(&fig4_path, serde_json::to_string(&figure4)?.as_bytes())?;
        stages.mark_done("compression", &fit_fp)?;
        (rows, example, figure4)
    };
    timings.push((
        "PCA and E-PCA fits, Figure 4".into(),
        t.elapsed().as_secs_f64(),
        resumed,
    ));

    // Stage 3: the headed policies (Figures 2 and 18).
    let p = &settings.policy;
    let distances = Distances::new(&headed);
    let pbeliefs_fp = stages.fingerprint(
        "policy-beliefs",
        &(
            map_choice.hash,
            &settings.headed,
            p.beliefs,
            p.explore_probability,
            seeds.policy_beliefs,
        ),
    )?;
    let training = cached_beliefs(
        &stages,
        "policy-beliefs",
        &pbeliefs_fp,
        &out.join("policy-beliefs.csv"),
        headed.pomdp(),
        &mut timings,
        || Ok(collect_headed_beliefs(&headed, p, seeds.policy_beliefs)?),
    )?;
    let t = Instant::now();
    let bar = progress::bar("policies", 4);
    let eval_inputs = (&pbeliefs_fp, p.trials, p.horizon, seeds.trials);
    let mut policy = Vec::new();
    let mut all_resumed = true;
    bar.set_message("epca: fit");
    let epca_model = fit_epca(&training, p.bases, &p.epca, seeds.policy_epca, None)?;
    let policy_kl = error_row("epca", &epca_model, &training)?.mean_kl;
    bar.set_message("epca: plan and trials");
    let fp = stages.fingerprint(
        "epca",
        &(
            &eval_inputs,
            &p.epca,
            seeds.policy_epca,
            p.bases,
            p.grid_points,
            p.table2_trials,
        ),
    )?;
    policy.extend(
        stages.cached_policy(out, "epca", &fp, &mut all_resumed, || {
            Ok(evaluate_headed_compressed(
                &headed,
                &distances,
                "epca",
                &epca_model,
                &training,
                p,
                seeds.trials,
            )?)
        })?,
    );
    bar.inc(1);
    for (heuristic, inputs) in [
        (HeadedHeuristic::Mdp, 0.0),
        (
            HeadedHeuristic::Amdp,
            p.amdp_entropy_weight + p.amdp_entropy_bins as f64,
        ),
        (HeadedHeuristic::Entropy, p.entropy_threshold),
    ] {
        bar.set_message(heuristic.name());
        let fp = stages.fingerprint(heuristic.name(), &(&eval_inputs, inputs))?;
        policy.push(
            stages.cached_policy(out, heuristic.name(), &fp, &mut all_resumed, || {
                Ok(evaluate_headed_heuristic(
                    &headed,
                    &distances,
                    heuristic,
                    &training,
                    p,
                    seeds.trials,
                )?)
            })?,
        );
        bar.inc(1);
    }
    bar.finish_and_clear();
    timings.push((
        "policy planning and evaluation".into(),
        t.elapsed().as_secs_f64(),
        all_resumed,
    ));
    write_csv(
        &out.join("policy.csv"),
        HeadedEvaluation::CSV_HEADER,
        policy.iter().map(HeadedEvaluation::to_csv_line),
    )?;

    let mut measured = Measured {
        settings: settings.clone(),
        quick: opts.quick,
        seed: opts.seed,
        map_choice,
        grid,
        beliefs,
        compression,
        example,
        figure4,
        headed,
        policy_kl,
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
    write_timings(&out.join("timings.csv"), &measured.timings)?;
    write_atomic(&out.join("report.md"), report::render(&measured).as_bytes())?;
    eprintln!(
        "longwood: wrote {} in {:.1} s",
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

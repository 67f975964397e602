//! `cargo xtask reproduce toy|wean [--quick] [--fresh] [--out DIR] [--seed S] [--config FILE]
//! [--map PATH]` (`--map`: wean only):
//! regenerates the paper's experiments, figures and report;
//! `cargo xtask fuzz [TARGET] [--time S]` runs the fuzz targets;
//! `cargo xtask scale --states N --beliefs B --bases L --sweeps K [--json]`
//! times E-PCA on synthetic beliefs (docs/performance.md).

mod benchmarks;
mod files;
mod fuzz;
mod longwood;
mod mapnav;
mod people;
mod plot;
mod progress;
mod scale;
mod stage;
mod toy;
mod wean;

use std::path::PathBuf;

use anyhow::{Result, bail};
use clap::{Parser, Subcommand, ValueEnum};

/// Reproduction tasks for beliefcomp.
#[derive(Debug, Parser)]
#[command(
    name = "xtask",
    about = "Reproduces the experiments of Roy, Gordon & Thrun (2005)"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Runs one scenario end to end: data, figures (PNG + SVG), CSVs and report.md.
    Reproduce(ReproduceArgs),
    /// Runs the cargo-fuzz targets of fuzz/ (nightly toolchain; see docs/reliability.md).
    Fuzz(fuzz::FuzzArgs),
    /// Fits E-PCA to synthetic sparse beliefs on a square grid of N states and
    /// reports time, peak memory and mean KL (issue 14; Figure 23's curve with --blocks).
    Scale(scale::ScaleArgs),
    /// Runs `beliefcomp solve` on the standard files and writes docs/benchmarks.md.
    Benchmarks {
        /// Folder of the .pomdp files.
        #[arg(long, default_value = "../shared/data/pomdp")]
        data: PathBuf,
    },
}

/// The scenarios of the paper.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum Scenario {
    /// Two circular corridors (Figures 8-11 and 15).
    Toy,
    /// Wean Hall (Figures 12, 16, 17).
    Wean,
    /// Longwood (Figures 2, 4, 13, 18).
    Longwood,
    /// People finding (Figures 19-23).
    People,
}

/// Options of `reproduce`.
#[derive(Debug, clap::Args)]
struct ReproduceArgs {
    /// Which scenario.
    scenario: Scenario,
    /// Run the same code path at CI size (fewer beliefs, bases and trials).
    #[arg(long)]
    quick: bool,
    /// Output folder (default: results/SCENARIO in the workspace).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Master seed; every random stage derives its seed from it.
    #[arg(long, default_value_t = 2005)]
    seed: u64,
    /// Settings file (default: fixtures/SCENARIO.toml in the workspace).
    #[arg(long)]
    config: Option<PathBuf>,
    /// Map file, CARMEN or the project's text format (wean and people; default:
    /// ../shared/data/maps/thickwean.map when present, else fixtures/wean-like.map).
    #[arg(long)]
    map: Option<PathBuf>,
    /// Recompute every stage. Without it, a stage is reused only when its
    /// settings, seed and the code (a hash of this binary) are unchanged.
    #[arg(long)]
    fresh: bool,
}

/// The workspace root (the parent of this crate's folder).
fn workspace_root() -> PathBuf {
    let manifest = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    manifest.parent().map(PathBuf::from).unwrap_or(manifest)
}

fn main() -> Result<()> {
    let cli = Cli::parse();
    match cli.command {
        Command::Fuzz(args) => fuzz::run(&workspace_root(), &args),
        Command::Scale(args) => scale::run(&args),
        Command::Benchmarks { data } => {
            let root = workspace_root();
            benchmarks::run(&root, &root.join(data), &benchmarks::default_out(&root))
        }
        Command::Reproduce(args) => {
            let root = workspace_root();
            let name = match args.scenario {
                Scenario::Toy => "toy",
                Scenario::Wean => "wean",
                Scenario::Longwood => "longwood",
                Scenario::People => "people",
            };
            let out = args.out.unwrap_or_else(|| root.join("results").join(name));
            let config = args
                .config
                .unwrap_or_else(|| root.join("fixtures").join(format!("{name}.toml")));
            match args.scenario {
                Scenario::Toy => {
                    if args.map.is_some() {
                        bail!("--map applies to the map scenarios (wean, longwood, people) only");
                    }
                    toy::reproduce(&toy::Options {
                        out,
                        config,
                        seed: args.seed,
                        quick: args.quick,
                        fresh: args.fresh,
                    })
                }
                Scenario::Wean => wean::reproduce(&wean::Options {
                    out,
                    config,
                    map: args.map,
                    root,
                    seed: args.seed,
                    quick: args.quick,
                    fresh: args.fresh,
                }),
                Scenario::Longwood => longwood::reproduce(&longwood::Options {
                    out,
                    config,
                    map: args.map,
                    root,
                    seed: args.seed,
                    quick: args.quick,
                    fresh: args.fresh,
                }),
                Scenario::People => people::reproduce(&people::Options {
                    out,
                    config,
                    map: args.map,
                    root,
                    seed: args.seed,
                    quick: args.quick,
                    fresh: args.fresh,
                }),
            }
        }
    }
}

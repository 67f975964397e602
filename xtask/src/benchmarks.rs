//! `cargo xtask benchmarks`: runs `beliefcomp solve` with its defaults on the
//! standard files and writes `docs/benchmarks.md` (budget, bases, support,
//! values, targets and run time per file). The table is produced here and
//! nowhere else.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::Arc;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use belief_mdp::{EvaluationParams, evaluate};
use scenarios::heuristics::QmdpController;
use scenarios::mdp::{ValueIteration, solve_mdp};

use crate::files::write_atomic;

/// What a file's result is held to (the quality targets).
#[derive(Debug, Clone, Copy)]
enum Target {
    /// Within this fraction of the known optimal value.
    Within { optimum: f64, fraction: f64 },
    /// At least the QMDP controller's return (same trials and seed).
    AtLeastQmdp,
    /// No target.
    None,
}

/// One line of the benchmark.
struct Case {
    file: &'static str,
    extra: &'static [&'static str],
    trials: usize,
    target: Target,
}

const CASES: &[Case] = &[
    Case {
        file: "tiger.95.POMDP",
        extra: &[],
        trials: 1000,
        target: Target::Within {
            optimum: 19.37,
            fraction: 0.05,
        },
    },
    Case {
        file: "shuttle.95.POMDP",
        extra: &[],
        trials: 500,
        target: Target::Within {
            optimum: 32.89,
            fraction: 0.05,
        },
    },
    Case {
        file: "4x4.95.POMDP",
        extra: &[],
        trials: 500,
        target: Target::Within {
            optimum: 3.73,
            fraction: 0.05,
        },
    },
    Case {
        file: "cheese.95.POMDP",
        extra: &[],
        trials: 500,
        target: Target::Within {
            optimum: 3.49,
            fraction: 0.05,
        },
    },
    Case {
        file: "4x3.95.POMDP",
        extra: &[],
        trials: 500,
        target: Target::Within {
            optimum: 1.89,
            fraction: 0.05,
        },
    },
    Case {
        file: "network.POMDP",
        extra: &[],
        trials: 500,
        target: Target::Within {
            optimum: 293.0,
            fraction: 0.05,
        },
    },
    Case {
        file: "tiger-grid.POMDP",
        extra: &[],
        trials: 100,
        target: Target::Within {
            optimum: 2.30,
            fraction: 0.15,
        },
    },
    // Continuing, as the file is written (its goal resets to the start
    // distribution and the observation after the reset is filtered): the
    // semantics of the published ≈ 1.02 (docs/solve-audit.md).
    Case {
        file: "Hallway.pomdp",
        extra: &[],
        trials: 100,
        target: Target::Within {
            optimum: 1.02,
            fraction: 0.15,
        },
    },
    Case {
        file: "Hallway2.pomdp",
        extra: &[],
        trials: 50,
        target: Target::None,
    },
    Case {
        file: "TagAvoid.pomdp",
        extra: &[],
        trials: 200,
        target: Target::AtLeastQmdp,
    },
    Case {
        file: "RockSample_4_4.pomdp",
        extra: &[],
        trials: 100,
        target: Target::AtLeastQmdp,
    },
];

/// The measured line.
struct Row {
    case: &'static Case,
    json: serde_json::Value,
    seconds: f64,
    qmdp: Option<(f64, f64)>,
}

/// Runs every case whose file is present under `data` and writes `out`.
pub fn run(root: &Path, data: &Path, out: &Path) -> Result<()> {
    let status = Command::new(env!("CARGO"))
        .args(["build", "--release", "-p", "beliefcomp"])
        .current_dir(root)
        .status()
        .context("cannot run cargo build")?;
    if !status.success() {
        bail!("building beliefcomp failed");
    }
    let binary = root.join("target/release/beliefcomp");
    let mut rows = Vec::new();
    let mut skipped = Vec::new();
    for case in CASES {
        let path = data.join(case.file);
        if !path.exists() {
            skipped.push(case.file);
            continue;
        }
        eprintln!("benchmarks: {} ...", case.file);
        let start = Instant::now();
        let output = Command::new(&binary)
            .arg("solve")
            .arg(&path)
            .args(case.extra)
            .args(["--trials", &case.trials.to_string(), "--json"])
            .output()
            .with_context(|| format!("cannot run {}", binary.display()))?;
        let seconds = start.elapsed().as_secs_f64();
        if !output.status.success() {
            bail!(
                "beliefcomp solve {} failed: {}",
                case.file,
                String::from_utf8_lossy(&output.stderr)
            );
        }
        let json: serde_json::Value = serde_json::from_slice(&output.stdout)
            .with_context(|| format!("solve {} printed no JSON", case.file))?;
        let qmdp = match case.target {
            Target::AtLeastQmdp => Some(qmdp_return(&path, case.trials, &json)?),
            _ => None,
        };
        rows.push(Row {
            case,
            json,
            seconds,
            qmdp,
        });
    }
    // The folder as given relative to the workspace (../shared/data/pomdp),
    // never this checkout's absolute path.
    let shown = data.strip_prefix(root).unwrap_or(data);
    write_atomic(out, render(&rows, &skipped, shown).as_bytes())?;
    eprintln!("benchmarks: wrote {}", out.display());
    Ok(())
}

/// The QMDP controller's mean return and 95% half-width over the same trials.
fn qmdp_return(path: &Path, trials: usize, json: &serde_json::Value) -> Result<(f64, f64)> {
    let model = pomdp_model::load(path)?;
    let mdp = Arc::new(solve_mdp(&model, ValueIteration::default())?);
    let horizon = json["horizon"].as_u64().context("horizon")? as usize;
    let params = EvaluationParams {
        trials,
        horizon,
        seed: 0,
    }
    .check()?;
    let eval = evaluate(&model, || QmdpController::new(Arc::clone(&mdp)), &params)?;
    Ok((eval.mean, (eval.ci95.1 - eval.ci95.0) / 2.0))
}

fn num(json: &serde_json::Value, key: &str) -> f64 {
    json[key].as_f64().unwrap_or(f64::NAN)
}

fn render(rows: &[Row], skipped: &[&str], data: &Path) -> String {
    let mut md = String::new();
    let _ = writeln!(md, "# Benchmarks of `beliefcomp solve` with its defaults\n");
    let _ = writeln!(
        md,
        "Written by `cargo xtask benchmarks` (xtask/src/benchmarks.rs); do not edit by hand. \
         Each line is one run of `beliefcomp solve FILE [options] --trials N --json` on the file \
         in `{}`: every other setting is the default (500 beliefs collected, seed 0, bases chosen \
         by held-out KL, training-belief support with 1-nearest-neighbour between beliefs up to \
         1,000 states, lookahead controller with each posterior's value capped by the fast \
         informed bound, `--cap true`). The return is the discounted return from b₀ \
         averaged over N trials of the tool's own evaluation (at most the default horizon, \
         γ^H ≤ 1e-4: 180 steps for γ = 0.95); with γ < 1 a trial goes on through the file's \
         resets (the reset row leads to b₀ and the observation that follows is filtered). \
         Bounds are upper bounds on any policy's value at \
         b₀ (pbvi's bounds module). \"planned vs return\" says whether the planned V(b̃₀) lies \
         above (optimistic), below (pessimistic) or inside the return's 95% interval. Run time is the wall-clock time of the whole `solve` run \
         on a shared machine (see the load below), so it is an upper bound.\n",
        data.display()
    );
    let _ = writeln!(
        md,
        "Defaults chosen after seeing benchmark results: the belief metric up to 1,000 states \
         (after Tag's numbers) and the cap by the fast informed bound (after tiger-grid's, \
         Tag's and Hallway's); `--metric kl` stays an option (better on tiger-grid and Tag, \
         worse on Hallway and RockSample). The measurements behind each choice are in \
         docs/solve-audit.md.\n"
    );
    let _ = writeln!(
        md,
        "| file | \\|S\\| | options | trials | bases | support points | planned V(b̃₀) | FIB bound | QMDP bound | return (95% CI) | planned vs return | target | met | failures | run time (s) |"
    );
    let _ = writeln!(
        md,
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"
    );
    for row in rows {
        let j = &row.json;
        let mean = num(j, "mean_reward");
        let half = (num(j, "ci95_high") - num(j, "ci95_low")) / 2.0;
        let (target, met) = match (row.case.target, row.qmdp) {
            (Target::Within { optimum, fraction }, _) => (
                format!("within {:.0}% of {optimum}", fraction * 100.0),
                if mean >= (1.0 - fraction) * optimum {
                    "yes"
                } else {
                    "no"
                }
                .to_string(),
            ),
            (Target::AtLeastQmdp, Some((q, h))) => (
                format!("≥ QMDP's return {q:.3} ± {h:.3}"),
                if mean >= q { "yes" } else { "no" }.to_string(),
            ),
            _ => ("—".to_string(), "—".to_string()),
        };
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} | {} ({}) | {:.4} | {:.4} | {:.4} | {:.4} ± {:.4} | {} | {} | {} | {} / {} fallbacks | {:.1} |",
            row.case.file,
            j["states"],
            if row.case.extra.is_empty() {
                "—".to_string()
            } else {
                row.case.extra.join(" ")
            },
            row.case.trials,
            j["bases"],
            j["support_points"],
            j["averager"].as_str().unwrap_or("?"),
            num(j, "value_initial"),
            num(j, "fib_bound"),
            num(j, "qmdp_bound"),
            mean,
            half,
            agreement(j),
            target,
            met,
            j["controller_failures"],
            j["fallback_steps"],
            row.seconds,
        );
    }
    if !skipped.is_empty() {
        let _ = writeln!(md, "\nSkipped (file not present): {}.", skipped.join(", "));
    }
    let total: f64 = rows.iter().map(|r| r.seconds).sum();
    let _ = writeln!(md, "\nTotal run time {total:.0} s.");
    let _ = writeln!(md, "\nMachine: {}.", machine());
    md
}

/// Where the planned V(b̃₀) lies against the achieved return's 95% interval.
fn agreement(json: &serde_json::Value) -> &'static str {
    match (
        json["planned_above_achieved"].as_bool(),
        json["planned_below_achieved"].as_bool(),
    ) {
        (Some(true), _) => "optimistic",
        (_, Some(true)) => "pessimistic",
        (Some(false), Some(false)) => "inside",
        _ => "?",
    }
}

fn machine() -> String {
    let cores = std::thread::available_parallelism().map_or(0, |n| n.get());
    let load = std::fs::read_to_string("/proc/loadavg")
        .ok()
        .and_then(|s| s.split_whitespace().next().map(String::from))
        .unwrap_or_else(|| "unknown".into());
    let model = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|m| m.trim().to_string())
        })
        .unwrap_or_else(|| "unknown CPU".into());
    format!("{model}, {cores} cores, 1-minute load average {load} when the table was written")
}

/// The default output file.
pub fn default_out(root: &Path) -> PathBuf {
    root.join("docs").join("benchmarks.md")
}

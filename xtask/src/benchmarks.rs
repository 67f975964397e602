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
    /// The run is stopped after this many seconds (its row says so).
    limit: u64,
    target: Target,
}

const CASES: &[Case] = &[
    Case {
        file: "tiger.95.POMDP",
        extra: &[],
        limit: TIME_LIMIT_SECONDS,
        trials: 1000,
        target: Target::Within {
            optimum: 19.37,
            fraction: 0.05,
        },
    },
    Case {
        file: "shuttle.95.POMDP",
        extra: &[],
        limit: TIME_LIMIT_SECONDS,
        trials: 500,
        target: Target::Within {
            optimum: 32.89,
            fraction: 0.05,
        },
    },
    Case {
        file: "4x4.95.POMDP",
        extra: &[],
        limit: TIME_LIMIT_SECONDS,
        trials: 500,
        target: Target::Within {
            optimum: 3.73,
            fraction: 0.05,
        },
    },
    Case {
        file: "cheese.95.POMDP",
        extra: &[],
        limit: TIME_LIMIT_SECONDS,
        trials: 500,
        target: Target::Within {
            optimum: 3.49,
            fraction: 0.05,
        },
    },
    Case {
        file: "4x3.95.POMDP",
        extra: &[],
        limit: TIME_LIMIT_SECONDS,
        trials: 500,
        target: Target::Within {
            optimum: 1.89,
            fraction: 0.05,
        },
    },
    Case {
        file: "network.POMDP",
        extra: &[],
        limit: TIME_LIMIT_SECONDS,
        trials: 500,
        target: Target::Within {
            optimum: 293.0,
            fraction: 0.05,
        },
    },
    Case {
        file: "tiger-grid.POMDP",
        extra: &[],
        limit: TIME_LIMIT_SECONDS,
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
        limit: TIME_LIMIT_SECONDS,
        trials: 100,
        target: Target::Within {
            optimum: 1.02,
            fraction: 0.15,
        },
    },
    Case {
        file: "Hallway2.pomdp",
        extra: &[],
        limit: TIME_LIMIT_SECONDS,
        trials: 50,
        target: Target::None,
    },
    Case {
        file: "TagAvoid.pomdp",
        extra: &[],
        limit: TIME_LIMIT_SECONDS,
        trials: 200,
        target: Target::AtLeastQmdp,
    },
    Case {
        file: "RockSample_4_4.pomdp",
        extra: &[],
        limit: TIME_LIMIT_SECONDS,
        trials: 100,
        target: Target::AtLeastQmdp,
    },
    Case {
        file: "RockSample_5_5.pomdp",
        extra: &[],
        limit: TIME_LIMIT_SECONDS,
        trials: 100,
        target: Target::AtLeastQmdp,
    },
    Case {
        file: "RockSample_5_7.pomdp.gz",
        extra: &[],
        limit: TIME_LIMIT_SECONDS,
        trials: 100,
        target: Target::AtLeastQmdp,
    },
    Case {
        file: "RockSample_7_8.pomdp.gz",
        extra: &[],
        // 12,545 states: the bound on the whole table's time.
        limit: 600,
        trials: 50,
        target: Target::AtLeastQmdp,
    },
    // Tiger with γ = 0.75 (the AAAI paper's version); no published value
    // at this discount to hold it to.
    Case {
        file: "tiger.aaai.POMDP",
        extra: &[],
        limit: TIME_LIMIT_SECONDS,
        trials: 1000,
        target: Target::None,
    },
];

/// The seed of the reported runs. The defaults were chosen on runs with
/// seed 0 (docs/solve-audit.md), so the table uses other beliefs, fits and
/// trials than the ones the choices were made on.
const SEED: u64 = 1;

/// A run of `solve` taking longer than this (unless its case says
/// otherwise) is stopped and its row says so.
const TIME_LIMIT_SECONDS: u64 = 1200;

/// How a run of `solve` ended.
enum Outcome {
    /// Its JSON.
    Solved(serde_json::Value),
    /// It exited with an error: the first line of its message.
    Failed(String),
    /// It was stopped at its case's limit.
    TimedOut,
}

/// The measured line.
struct Row {
    case: &'static Case,
    outcome: Outcome,
    seconds: f64,
    qmdp: Option<(f64, f64)>,
}

/// Runs every case whose file is present under `data` and writes `out`.
pub fn run(root: &Path, data: &Path, out: &Path) -> Result<()> {
    // The workspace build (a per-package build would rebuild the
    // dependencies with other features); a no-op after `cargo build
    // --workspace --release --bins --examples`.
    let status = Command::new(env!("CARGO"))
        .args(["build", "--workspace", "--release", "--bins", "--examples"])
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
        let outcome = solve(&binary, &path, case)?;
        let seconds = start.elapsed().as_secs_f64();
        let qmdp = match (&outcome, case.target) {
            (Outcome::Solved(json), Target::AtLeastQmdp) => {
                Some(qmdp_return(&path, case.trials, json)?)
            }
            _ => None,
        };
        rows.push(Row {
            case,
            outcome,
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

/// Runs `beliefcomp solve` on one case (output to files, so that a long run
/// cannot fill a pipe), stopping it at the case's limit.
fn solve(binary: &Path, path: &Path, case: &Case) -> Result<Outcome> {
    let dir = tempfile::tempdir()?;
    let stdout = std::fs::File::create(dir.path().join("stdout"))?;
    let stderr = std::fs::File::create(dir.path().join("stderr"))?;
    let mut child = Command::new(binary)
        .arg("solve")
        .arg(path)
        .args(case.extra)
        .args(["--trials", &case.trials.to_string()])
        .args(["--seed", &SEED.to_string(), "--json", "--quiet"])
        .stdout(stdout)
        .stderr(stderr)
        .spawn()
        .with_context(|| format!("cannot run {}", binary.display()))?;
    let start = Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait()? {
            break status;
        }
        if start.elapsed().as_secs() >= case.limit {
            child.kill()?;
            child.wait()?;
            return Ok(Outcome::TimedOut);
        }
        std::thread::sleep(std::time::Duration::from_millis(200));
    };
    if !status.success() {
        let message = std::fs::read_to_string(dir.path().join("stderr"))?;
        let first = message
            .lines()
            .find(|l| l.starts_with("Error") || l.starts_with("error"))
            .or_else(|| message.lines().last())
            .unwrap_or("no message")
            .to_string();
        return Ok(Outcome::Failed(first));
    }
    let text = std::fs::read(dir.path().join("stdout"))?;
    // Each run's whole JSON (timings of every stage, the bases selection)
    // beside the table's inputs, for the audit.
    let keep = binary
        .parent()
        .map(|d| d.join("benchmarks"))
        .context("the binary's folder")?;
    std::fs::create_dir_all(&keep)?;
    std::fs::write(keep.join(format!("{}.json", case.file)), &text)?;
    let json = serde_json::from_slice(&text)
        .with_context(|| format!("solve {} printed no JSON", case.file))?;
    Ok(Outcome::Solved(json))
}

/// The QMDP controller's mean return and 95% half-width over the same trials.
fn qmdp_return(path: &Path, trials: usize, json: &serde_json::Value) -> Result<(f64, f64)> {
    let model = pomdp_model::load(path)?;
    let mdp = Arc::new(solve_mdp(&model, ValueIteration::default())?);
    let horizon = json["horizon"].as_u64().context("horizon")? as usize;
    let params = EvaluationParams {
        trials,
        horizon,
        seed: SEED,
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
         Each line is one run of `beliefcomp solve FILE [options] --trials N --seed {SEED} --json` \
         on the file in `{}`: every other setting is the default (500 beliefs collected, bases \
         chosen by held-out KL, training-belief support with 1-nearest-neighbour between beliefs, \
         lookahead controller, each posterior's value capped by the fast informed bound U in the \
         plan's value iteration and in the controller, `--cap true`, with the residual rule \
         `--cap-rule residual`: a posterior b' is worth min(U(b') + V(r) − U(r), U(b')) for r \
         its nearest support belief). The return is the discounted return \
         from b₀ averaged over N trials of the tool's own evaluation (at most the default \
         horizon, γ^H ≤ 1e-4: 180 steps for γ = 0.95); with γ < 1 a trial goes on through the \
         file's resets (the reset row leads to b₀ and the observation that follows is \
         filtered). Bounds are upper bounds on any policy's value at b₀ (pbvi's bounds module). \
         A run is stopped after {TIME_LIMIT_SECONDS} s (RockSample(7,8), 12,545 states, after \
         600 s: the bound on the table's time); a run that fails or is stopped has a row that \
         says so. Run time is the wall-clock time of the whole `solve` run on a shared \
         machine (see the load below), so it is an upper bound.\n",
        data.display()
    );
    let _ = writeln!(
        md,
        "**The planned V(b̃₀) is not a bound and not a prediction of the return.** It is the \
         value of the compressed belief MDP at b̃₀: a posterior there takes its value from its \
         nearest support belief (with the residual rule, that belief's gap below the bound), \
         so the plan can promise more than its controller gets. With the cap it is at most the fast informed bound at b̃₀'s \
         support belief (without, `--cap false`, it can exceed every bound). \
         \"planned vs return\" says whether it lies above (optimistic), below (pessimistic) or \
         inside the return's 95% interval; the return is the result.\n"
    );
    let _ = writeln!(
        md,
        "Defaults chosen after seeing benchmark results, all on runs with other seeds than this \
         table's (seed 0, and seeds 0 and 2 for the residual rule; so not on the trials, beliefs \
         or fits of this table, seed {SEED}): the belief metric (up to 1,000 \
         states after Tag's numbers, at every size after RockSample(5,7)'s), the cap by the fast informed bound (after tiger-grid's, \
         Tag's and Hallway's), the cap inside the plan's value iteration (after Hallway2's \
         return fell with the cap in the controller alone) and the residual rule (after \
         Hallway's and Tag's returns at seeds 0 and 2); `--metric kl` stays an option \
         (better on tiger-grid and Tag, worse on Hallway and RockSample). The measurements \
         behind each choice are in docs/solve-audit.md.\n"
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
        let options = if row.case.extra.is_empty() {
            "—".to_string()
        } else {
            row.case.extra.join(" ")
        };
        let target = target_text(row.case.target, row.qmdp);
        let j = match &row.outcome {
            Outcome::Solved(j) => j,
            Outcome::Failed(message) => {
                let _ = writeln!(
                    md,
                    "| {} | — | {options} | {} | — | — | — | — | — | **failed**: {} | — | {target} | no | — | {:.1} |",
                    row.case.file,
                    row.case.trials,
                    message.replace('|', "\\|"),
                    row.seconds,
                );
                continue;
            }
            Outcome::TimedOut => {
                let _ = writeln!(
                    md,
                    "| {} | — | {options} | {} | — | — | — | — | — | **stopped** after {} s | — | {target} | no | — | {:.1} |",
                    row.case.file, row.case.trials, row.case.limit, row.seconds,
                );
                continue;
            }
        };
        let mean = num(j, "mean_reward");
        let half = (num(j, "ci95_high") - num(j, "ci95_low")) / 2.0;
        let met = match (row.case.target, row.qmdp) {
            (Target::Within { optimum, fraction }, _) => yes(mean >= (1.0 - fraction) * optimum),
            (Target::AtLeastQmdp, Some((q, _))) => yes(mean >= q),
            _ => "—",
        };
        let _ = writeln!(
            md,
            "| {} | {} | {options} | {} | {} | {} ({}) | {:.4} | {:.4} | {:.4} | {:.4} ± {:.4} | {} | {target} | {met} | {} / {} fallbacks | {:.1} |",
            row.case.file,
            j["states"],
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

fn yes(met: bool) -> &'static str {
    if met { "yes" } else { "no" }
}

/// The target column: what the return is held to.
fn target_text(target: Target, qmdp: Option<(f64, f64)>) -> String {
    match (target, qmdp) {
        (Target::Within { optimum, fraction }, _) => {
            format!("within {:.0}% of {optimum}", fraction * 100.0)
        }
        (Target::AtLeastQmdp, Some((q, h))) => format!("≥ QMDP's return {q:.3} ± {h:.3}"),
        (Target::AtLeastQmdp, None) => "≥ QMDP's return".to_string(),
        (Target::None, _) => "—".to_string(),
    }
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

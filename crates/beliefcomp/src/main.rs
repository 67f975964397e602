//! The `beliefcomp` command line: check, convert, compress and solve POMDPs
//! in Cassandra's `.pomdp` format (or saved models) and belief data in CSV.

#![recursion_limit = "256"]

mod bases;
mod check;
mod checks;
mod compress;
mod convert;
mod distributed;
mod evaluate;
mod memory;
mod perseus;
mod progress;
mod saved_plan;
mod solve;
mod table;
mod trials;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// Planning under uncertainty by belief compression (Roy, Gordon & Thrun 2005).
#[derive(Parser, Debug)]
#[command(name = "beliefcomp", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Parse and validate a .pomdp / .pomdp.gz file or a saved model, and summarise it.
    Check(check::CheckArgs),
    /// Convert between the .pomdp format and the saved-model format.
    Convert(convert::ConvertArgs),
    /// Compress distributions from a CSV file with PCA or E-PCA.
    Compress(compress::CompressArgs),
    /// Write distributions from a CSV file as shards for `compress --distributed`.
    Shard(distributed::ShardArgs),
    /// Collect beliefs, compress, build the belief MDP, solve it and evaluate the policy.
    Solve(solve::SolveArgs),
    /// Re-evaluate a plan saved by `solve --save-plan` on a model.
    Evaluate(evaluate::EvaluateArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match &cli.command {
        Command::Check(args) => check::run(args),
        Command::Convert(args) => convert::run(args),
        Command::Compress(args) => compress::run(args),
        Command::Shard(args) => distributed::shard(args),
        Command::Solve(args) => solve::run(args),
        Command::Evaluate(args) => evaluate::run(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(err) => {
            eprintln!("error: {err:#}");
            ExitCode::FAILURE
        }
    }
}

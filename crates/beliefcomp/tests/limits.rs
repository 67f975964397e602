//! `--max-memory-gb` on every command that reads a model, and the option
//! values of `solve` that used to hang (issue 16): each is refused quickly
//! with a message naming the option.

use std::path::PathBuf;
use std::process::Output;
use std::time::{Duration, Instant};

mod common;
use common::TIGER;

/// Runs beliefcomp and checks that it took under 20 s (a hang fails
/// instead of blocking the suite for ever only in the sense that the
/// assertion reports it; every case here used to run for hours).
fn beliefcomp(args: &[&str]) -> (Output, Duration) {
    let start = Instant::now();
    let out = common::beliefcomp(args);
    (out, start.elapsed())
}

fn refused(args: &[&str], expected: &str) {
    let (out, took) = beliefcomp(args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{args:?} should fail");
    assert!(err.contains(expected), "{args:?}: {err}");
    assert!(!err.contains("panicked"), "{args:?}: {err}");
    assert!(took < Duration::from_secs(20), "{args:?} took {took:?}");
}

/// A 150-byte file declaring 10⁸ states.
fn huge_declared() -> PathBuf {
    let header = "discount: 0.95\nvalues: reward\nstates: 100000000\nactions: 2\nobservations: 2\n";
    common::scratch_file("huge.pomdp", header)
}

#[test]
fn a_bad_max_memory_is_refused_by_every_command() {
    for gb in ["NaN", "-1", "0", "inf"] {
        let option = format!("--max-memory-gb={gb}");
        let expected = "a finite number of GiB above zero is needed";
        refused(&["check", TIGER, &option], expected);
        refused(
            &["convert", TIGER, "/tmp/never-written.bcpomdp", &option],
            expected,
        );
        refused(&["solve", TIGER, "--compressor", "none", &option], expected);
        refused(&["solve", TIGER, "--solver", "perseus", &option], expected);
    }
}

#[test]
fn the_readers_apply_max_memory() {
    let huge = huge_declared();
    let huge = huge.to_str().unwrap();
    // The default 4 GiB refuses the 10⁸ states at once ...
    refused(&["check", huge], "would need about");
    // ... and a small cap refuses even Tiger (about a kilobyte) in every command.
    let tiny = "--max-memory-gb=0.0000001";
    for args in [
        vec!["check", TIGER, tiny],
        vec!["convert", TIGER, "/tmp/never-written.bcpomdp", tiny],
        vec!["solve", TIGER, "--compressor", "none", tiny],
    ] {
        refused(&args, "above the reader's limit");
    }
    refused(
        &["solve", TIGER, "--compressor", "none", tiny],
        "read with --max-memory-gb 0.0000001",
    );
    let (out, _) = beliefcomp(&["check", TIGER, "--max-memory-gb", "0.01"]);
    common::succeeded(&out);
}

#[test]
fn solve_options_that_used_to_hang_are_refused() {
    let max = usize::MAX.to_string();
    // The grid's per-axis loop wrapped, and points + 1 skipped the estimate.
    for support in ["grid", "training", "both"] {
        let args = ["solve", TIGER, "--compressor", "none", "--support", support];
        refused(&[&args[..], &["--points", &max]].concat(), "too large");
    }
    // A horizon no simulation can finish.
    refused(
        &["solve", TIGER, "--compressor", "none", "--horizon", &max],
        "simulated steps at most, above the limit",
    );
    refused(
        &[
            "solve",
            TIGER,
            "--compressor",
            "none",
            "--refine",
            "2",
            "--horizon",
            "1000000000",
        ],
        "simulated steps at most",
    );
}

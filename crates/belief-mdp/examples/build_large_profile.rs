//! The `build_large` bench's workload as a one-shot command (issue 14,
//! section 3), for CPU times on a shared machine and for profiles:
//!
//! ```text
//! build_large_profile [POINTS]
//! ```
//!
//! Builds the bench's 20,230-state model, its 6-basis fit and 2,000
//! support points (`benches/support/build_large.rs`), then builds T̃* once
//! over the first POINTS support points (all 2,000 by default) and prints
//! the CPU seconds (user + system of the process, all threads, from
//! `/proc/self/stat`) and wall seconds of the setup and of the build.

use std::error::Error;
use std::hint::black_box;
use std::time::Instant;

use belief_mdp::BeliefMdp;
use fvi::{BuildParams, build_tabular_part};

#[path = "../benches/support/build_large.rs"]
mod setup;

fn main() -> Result<(), Box<dyn Error>> {
    let points: usize = std::env::args()
        .nth(1)
        .map_or(Ok(setup::POINTS), |s| s.parse())?;
    if points == 0 || points > setup::POINTS {
        return Err(format!("POINTS must be 1 to {}", setup::POINTS).into());
    }
    let (c0, w0) = (cpu_seconds(), Instant::now());
    let model = setup::grid_model();
    let (epca, averager) = setup::fit_and_support(&model);
    let mdp = BeliefMdp::new(&model, &epca)?;
    let (c1, w1) = (cpu_seconds(), Instant::now());
    let part = build_tabular_part(&mdp, &averager, &BuildParams::default(), 0..points, &|_| {})?;
    black_box(part);
    let (c2, w2) = (cpu_seconds(), Instant::now());
    println!(
        "T* over {points} of {} support points, 8 actions, {} states: setup {:.2} CPU-s \
         ({:.2} s wall), build {:.2} CPU-s ({:.2} s wall, {} rayon threads)",
        setup::POINTS,
        model.n_states(),
        c1 - c0,
        (w1 - w0).as_secs_f64(),
        c2 - c1,
        (w2 - w1).as_secs_f64(),
        rayon::current_num_threads()
    );
    Ok(())
}

/// User + system CPU seconds of this process so far (/proc/self/stat).
fn cpu_seconds() -> f64 {
    let stat = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    let fields: Vec<&str> = stat
        .rsplit_once(')')
        .map_or("", |(_, rest)| rest)
        .split_whitespace()
        .collect();
    let ticks = |i: usize| {
        fields
            .get(i)
            .and_then(|v| v.parse::<f64>().ok())
            .unwrap_or(0.0)
    };
    // Fields 14 and 15 of stat (utime, stime), counted after the ")".
    (ticks(11) + ticks(12)) / 100.0
}

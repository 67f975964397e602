//! `beliefcomp solve FILE` with its defaults runs on every standard file
//! (at a reduced budget: 100 beliefs, 2 trials of 20 steps) and reports
//! finite values and its bounds. Run in release mode; a file that is not
//! present is skipped with a message.

use std::path::PathBuf;
use std::process::Command;

fn run(file: &str) {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../../shared/data/pomdp")
        .join(file);
    if !path.exists() {
        println!("skipped: {} is not available", path.display());
        return;
    }
    let out = Command::new(env!("CARGO_BIN_EXE_beliefcomp"))
        .arg("solve")
        .arg(&path)
        .args([
            "--samples",
            "100",
            "--trials",
            "2",
            "--horizon",
            "20",
            "--json",
        ])
        .output()
        .expect("the beliefcomp binary runs");
    assert!(
        out.status.success(),
        "{file}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).expect("one JSON object");
    let states = json["states"].as_u64().unwrap();
    let bases = json["bases"].as_u64().unwrap();
    assert!(
        bases >= 1 && bases < states,
        "{file}: {bases} bases for {states} states"
    );
    for key in [
        "value_initial",
        "mean_reward",
        "fib_bound",
        "qmdp_bound",
        "mdp_bound",
    ] {
        assert!(
            json[key].as_f64().is_some_and(f64::is_finite),
            "{file}: {key} = {}",
            json[key]
        );
    }
    assert_eq!(
        json["non_finite"].as_array().map(Vec::len),
        Some(0),
        "{file}"
    );
}

macro_rules! files {
    ($($name:ident => $file:expr),* $(,)?) => {
        $(
            #[test]
            fn $name() {
                run($file);
            }
        )*
    };
}

files! {
    tiger => "tiger.95.POMDP",
    tiger_aaai => "tiger.aaai.POMDP",
    shuttle => "shuttle.95.POMDP",
    four_by_three => "4x3.95.POMDP",
    four_by_four => "4x4.95.POMDP",
    cheese => "cheese.95.POMDP",
    network => "network.POMDP",
    tiger_grid => "tiger-grid.POMDP",
    hallway => "Hallway.pomdp",
    hallway2 => "Hallway2.pomdp",
    tag => "TagAvoid.pomdp",
    rocksample_4_4 => "RockSample_4_4.pomdp",
    rocksample_5_5 => "RockSample_5_5.pomdp",
    rocksample_5_7 => "RockSample_5_7.pomdp.gz",
}

/// 12,545 states: 39.6 s at this budget (22 Dec 2026, 2 cores at load ~6,
/// `cargo test --release -p beliefcomp --test defaults -- --ignored`),
/// more than all the other files together.
#[test]
#[ignore = "RockSample(7,8) has 12,545 states (about 40 s): run with --ignored"]
fn rocksample_7_8() {
    run("RockSample_7_8.pomdp.gz");
}

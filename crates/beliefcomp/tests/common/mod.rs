//! What the command-line tests share: the Tiger fixture, running the
//! binary and scratch files.
#![allow(dead_code)] // each test binary uses a different subset

use std::path::PathBuf;
use std::process::{Command, Output};

/// `fixtures/tiger.pomdp` (Tiger, γ = 0.95).
pub const TIGER: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../fixtures/tiger.pomdp");

/// Runs `beliefcomp ARGS…`.
pub fn beliefcomp(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_beliefcomp"))
        .args(args)
        .output()
        .expect("the beliefcomp binary runs")
}

/// Success, stdout and stderr of a run.
pub fn outcome(out: &Output) -> (bool, String, String) {
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// An empty scratch folder of this test process for `tag`.
pub fn scratch(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("beliefcomp-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A file `name` holding `contents`, alone in a scratch folder.
pub fn scratch_file(name: &str, contents: impl AsRef<[u8]>) -> PathBuf {
    let path = scratch(name).join(name);
    std::fs::write(&path, contents).unwrap();
    path
}

/// The stdout of a run that must have succeeded (else its stderr is shown).
pub fn succeeded(out: &Output) -> String {
    let (ok, stdout, stderr) = outcome(out);
    assert!(ok, "{stderr}");
    stdout
}

/// The stderr of a run that must have failed.
pub fn failed(out: &Output) -> String {
    let (ok, _, stderr) = outcome(out);
    assert!(!ok, "the run should fail");
    stderr
}

/// The one JSON object printed by a run that must have succeeded.
pub fn json(out: &Output) -> serde_json::Value {
    serde_json::from_str(&succeeded(out)).expect("one JSON object")
}

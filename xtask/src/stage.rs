//! Resumable stages: a stage whose stamp matches the current settings and
//! whose outputs all exist is skipped.

use std::fs;
use std::path::{Path, PathBuf};

use anyhow::Result;
use serde::Serialize;

use crate::files::write_atomic;

/// Bumped when a stage's output format or meaning changes, so older stamps
/// no longer match.
const STAMP_VERSION: u32 = 2;

/// The stamps of one output folder, kept in `<out>/.stages/<stage>.json`.
#[derive(Debug, Clone)]
pub struct Stages {
    dir: PathBuf,
}

impl Stages {
    /// The stamps under `out`.
    pub fn new(out: &Path) -> Self {
        Self {
            dir: out.join(".stages"),
        }
    }

    fn path(&self, stage: &str) -> PathBuf {
        self.dir.join(format!("{stage}.json"))
    }

    /// The stamp that identifies a stage's inputs: its name, the stamp
    /// version and everything it depends on, as JSON.
    pub fn fingerprint<T: Serialize>(stage: &str, inputs: &T) -> Result<String> {
        Ok(serde_json::to_string_pretty(&serde_json::json!({
            "stage": stage,
            "version": STAMP_VERSION,
            "inputs": inputs,
        }))?)
    }

    /// Whether `stage` already ran with exactly this fingerprint and every
    /// one of its `outputs` still exists.
    pub fn is_done(&self, stage: &str, fingerprint: &str, outputs: &[PathBuf]) -> bool {
        fs::read_to_string(self.path(stage)).is_ok_and(|s| s == fingerprint)
            && outputs.iter().all(|p| p.exists())
    }

    /// Records that `stage` finished with this fingerprint (after its
    /// outputs were written).
    pub fn mark_done(&self, stage: &str, fingerprint: &str) -> Result<()> {
        write_atomic(&self.path(stage), fingerprint.as_bytes())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_stage_is_done_only_with_the_same_inputs_and_its_outputs() {
        let dir = std::env::temp_dir().join(format!("xtask-stage-{}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        let stages = Stages::new(&dir);
        let out = dir.join("out.csv");
        let fp = Stages::fingerprint("beliefs", &(500, 7u64)).unwrap();
        assert!(!stages.is_done("beliefs", &fp, std::slice::from_ref(&out)));
        fs::create_dir_all(&dir).unwrap();
        fs::write(&out, "x").unwrap();
        stages.mark_done("beliefs", &fp).unwrap();
        assert!(stages.is_done("beliefs", &fp, std::slice::from_ref(&out)));
        let other_seed = Stages::fingerprint("beliefs", &(500, 8u64)).unwrap();
        assert!(!stages.is_done("beliefs", &other_seed, std::slice::from_ref(&out)));
        fs::remove_file(&out).unwrap();
        assert!(!stages.is_done("beliefs", &fp, &[out]));
        fs::remove_dir_all(&dir).unwrap();
    }
}

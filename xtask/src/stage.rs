//! Resumable stages: a stage whose stamp matches its current inputs and
//! whose outputs all exist is skipped.
//!
//! A stamp (fingerprint) is the stage's name, its settings and seed, and the
//! [`CodeFingerprint`] of the program that computes it: the crate version
//! and a hash of the running binary, which changes whenever any source that
//! is compiled into it (the xtask and every library crate) changes. So a
//! rebuilt xtask never reuses results of older code, and `--fresh` ignores
//! every stamp.

use std::fs;
use std::hash::{Hash, Hasher};
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use serde::Serialize;
use serde::de::DeserializeOwned;

use crate::files::write_atomic;

/// What identifies the code that computes the stages.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct CodeFingerprint {
    /// The xtask's crate version (the workspace version).
    pub version: String,
    /// A 64-bit hash of the running executable, in hex.
    pub binary: String,
}

impl CodeFingerprint {
    /// The fingerprint of the running program: its version and a hash of
    /// its executable file (read once, ~20 ms for the release binary).
    pub fn of_running_binary() -> Result<Self> {
        let exe = std::env::current_exe().context("cannot locate the running xtask binary")?;
        let bytes = fs::read(&exe)
            .with_context(|| format!("cannot read {} to fingerprint it", exe.display()))?;
        Ok(Self::of_bytes(&bytes))
    }

    /// The fingerprint of a program whose executable is `bytes`.
    pub fn of_bytes(bytes: &[u8]) -> Self {
        // std's SipHash with its fixed default keys: deterministic for a
        // given toolchain, which is all a stamp needs (a new toolchain
        // rebuilds the binary, which changes the hash anyway).
        let mut hasher = std::hash::DefaultHasher::new();
        bytes.hash(&mut hasher);
        Self {
            version: env!("CARGO_PKG_VERSION").to_string(),
            binary: format!("{:016x}", hasher.finish()),
        }
    }
}

/// The stamps of one output folder, kept in `<out>/.stages/<stage>.json`.
#[derive(Debug, Clone)]
pub struct Stages {
    dir: PathBuf,
    code: CodeFingerprint,
    fresh: bool,
}

impl Stages {
    /// The stamps under `out`, for stages computed by `code`. With `fresh`,
    /// no stage counts as done (everything is recomputed and restamped).
    pub fn new(out: &Path, code: CodeFingerprint, fresh: bool) -> Self {
        Self {
            dir: out.join(".stages"),
            code,
            fresh,
        }
    }

    fn path(&self, stage: &str) -> PathBuf {
        self.dir.join(format!("{stage}.json"))
    }

    /// The stamp that identifies a stage's inputs: its name, the code
    /// fingerprint and everything it depends on (settings, seeds, the stamps
    /// of the stages it reads), as JSON.
    pub fn fingerprint<T: Serialize>(&self, stage: &str, inputs: &T) -> Result<String> {
        Ok(serde_json::to_string_pretty(&serde_json::json!({
            "stage": stage,
            "code": self.code,
            "inputs": inputs,
        }))?)
    }

    /// Whether `stage` already ran with exactly this fingerprint and every
    /// one of its `outputs` still exists (never, with `fresh`).
    pub fn is_done(&self, stage: &str, fingerprint: &str, outputs: &[PathBuf]) -> bool {
        !self.fresh
            && fs::read_to_string(self.path(stage)).is_ok_and(|s| s == fingerprint)
            && outputs.iter().all(|p| p.exists())
    }

    /// Records that `stage` finished with this fingerprint (after its
    /// outputs were written).
    pub fn mark_done(&self, stage: &str, fingerprint: &str) -> Result<()> {
        write_atomic(&self.path(stage), fingerprint.as_bytes())
    }

    /// The result of the stage `policy-<name>`, saved as JSON in
    /// `out/policy/<name>.json`: read back when the stage is done with this
    /// fingerprint, otherwise computed by `run`, written atomically and
    /// stamped (and `resumed` set to false).
    pub fn cached_policy<T: Serialize + DeserializeOwned>(
        &self,
        out: &Path,
        name: &str,
        fingerprint: &str,
        resumed: &mut bool,
        run: impl FnOnce() -> Result<T>,
    ) -> Result<T> {
        let path = out.join("policy").join(format!("{name}.json"));
        let stage = format!("policy-{name}");
        if self.is_done(&stage, fingerprint, std::slice::from_ref(&path)) {
            let text = fs::read_to_string(&path)?;
            return serde_json::from_str(&text)
                .with_context(|| format!("cannot parse {}", path.display()));
        }
        *resumed = false;
        let result = run()?;
        write_atomic(&path, serde_json::to_string(&result)?.as_bytes())?;
        self.mark_done(&stage, fingerprint)?;
        Ok(result)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("xtask-stage-{name}-{}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn a_stage_reruns_when_any_input_changes() {
        let dir = scratch("inputs");
        let out = dir.join("out.csv");
        let code = CodeFingerprint::of_bytes(b"binary one");
        let stages = Stages::new(&dir, code.clone(), false);
        let settings = (500usize, 0.5f64);
        let fp = stages.fingerprint("beliefs", &(settings, 7u64)).unwrap();
        assert!(!stages.is_done("beliefs", &fp, std::slice::from_ref(&out)));
        fs::write(&out, "x").unwrap();
        stages.mark_done("beliefs", &fp).unwrap();
        assert!(stages.is_done("beliefs", &fp, std::slice::from_ref(&out)));

        // Another seed, other settings, other code: each reruns.
        let seed = stages.fingerprint("beliefs", &(settings, 8u64)).unwrap();
        let other_settings = stages
            .fingerprint("beliefs", &((501usize, 0.5f64), 7u64))
            .unwrap();
        let rebuilt = Stages::new(&dir, CodeFingerprint::of_bytes(b"binary two"), false);
        let new_code = rebuilt.fingerprint("beliefs", &(settings, 7u64)).unwrap();
        for changed in [&seed, &other_settings, &new_code] {
            assert_ne!(changed, &fp);
            assert!(!stages.is_done("beliefs", changed, std::slice::from_ref(&out)));
        }
        // A missing output reruns too; --fresh reruns everything.
        assert!(!Stages::new(&dir, code, true).is_done("beliefs", &fp, std::slice::from_ref(&out)));
        fs::remove_file(&out).unwrap();
        assert!(!stages.is_done("beliefs", &fp, &[out]));
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn the_code_fingerprint_follows_the_binary() {
        let a = CodeFingerprint::of_bytes(b"one");
        assert_eq!(a, CodeFingerprint::of_bytes(b"one"));
        assert_ne!(a.binary, CodeFingerprint::of_bytes(b"onf").binary);
        assert_eq!(a.version, env!("CARGO_PKG_VERSION"));
        let running = CodeFingerprint::of_running_binary().unwrap();
        assert_eq!(running.binary.len(), 16);
    }
}

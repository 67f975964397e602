//! Resumable stages: a stage whose stamp matches its current inputs and
//! whose outputs all exist unchanged is skipped.
//!
//! A stage's stamp, `<out>/.stages/<stage>.json`, holds its fingerprint and
//! a hash of every output it covers, taken from the files on disk when the
//! stage finished. It is written (atomically) after those outputs, so a
//! kill at any moment leaves either the old stamp, whose hashes the new
//! outputs fail, or the new one: an output is never paired with another
//! run's stamp. On resume an output whose hash differs is recomputed with a
//! warning naming it; callers also recompute, with a warning, an output
//! that fails to load or disagrees with its settings.
//!
//! A stamp (fingerprint) is the stage's name, its settings and seed, and the
//! [`CodeFingerprint`] of the program that computes it: the crate version
//! and a hash of the running binary, which changes whenever any source that
//! is compiled into it (the xtask and every library crate) changes. So a
//! rebuilt xtask never reuses results of older code, and `--fresh` ignores
//! every stamp.

use std::collections::BTreeMap;
use std::fs;
use std::hash::{Hash, Hasher};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use anyhow::{Context, Result};
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

use crate::files::{hash_file, remove_temporaries, write_atomic};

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

/// What a stamp file holds.
#[derive(Debug, Serialize, Deserialize)]
struct Stamp {
    /// [`Stages::fingerprint`] of the run that wrote it.
    fingerprint: String,
    /// Each output (relative to the output folder) and [`hash_file`] of it.
    outputs: BTreeMap<String, String>,
}

/// The stamps of one output folder, kept in `<out>/.stages/<stage>.json`.
#[derive(Debug)]
pub struct Stages {
    out: PathBuf,
    dir: PathBuf,
    code: CodeFingerprint,
    fresh: bool,
    /// The outputs each stage was last asked about ([`Self::is_done`]): the
    /// files its [`Self::mark_done`] stamp covers.
    outputs: Mutex<BTreeMap<String, Vec<PathBuf>>>,
}

impl Stages {
    /// The stamps under `out`, for stages computed by `code`. With `fresh`,
    /// no stage counts as done (everything is recomputed and restamped).
    /// Temporary files a killed run left under `out` are removed.
    pub fn new(out: &Path, code: CodeFingerprint, fresh: bool) -> Self {
        match remove_temporaries(out) {
            Ok(0) => {}
            Ok(n) => eprintln!("removed {n} temporary files left by an interrupted run"),
            Err(e) => eprintln!("warning: {e:#}"),
        }
        Self {
            out: out.to_path_buf(),
            dir: out.join(".stages"),
            code,
            fresh,
            outputs: Mutex::new(BTreeMap::new()),
        }
    }

    fn path(&self, stage: &str) -> PathBuf {
        self.dir.join(format!("{stage}.json"))
    }

    /// How an output is named in a stamp: relative to the output folder.
    fn key(&self, output: &Path) -> String {
        output
            .strip_prefix(&self.out)
            .unwrap_or(output)
            .to_string_lossy()
            .replace('\\', "/")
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
    /// one of its `outputs` still exists with the hash the stamp recorded
    /// (never, with `fresh`). An output that exists but differs is named in
    /// a warning. `outputs` are also the files the stage's next
    /// [`Self::mark_done`] covers.
    pub fn is_done(&self, stage: &str, fingerprint: &str, outputs: &[PathBuf]) -> bool {
        self.outputs
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
            .insert(stage.to_string(), outputs.to_vec());
        if self.fresh {
            return false;
        }
        let Some(stamp) = fs::read_to_string(self.path(stage))
            .ok()
            .and_then(|s| serde_json::from_str::<Stamp>(&s).ok())
        else {
            return false;
        };
        if stamp.fingerprint != fingerprint {
            return false;
        }
        outputs.iter().all(|p| {
            if !p.exists() {
                return false;
            }
            let recorded = stamp.outputs.get(&self.key(p));
            let same = recorded.is_some_and(|h| hash_file(p).is_ok_and(|now| &now == h));
            if !same {
                eprintln!(
                    "warning: {} is not the file stage {stage} wrote (its hash differs from the \
                     stamp's): recomputing it",
                    p.display()
                );
            }
            same
        })
    }

    /// Records that `stage` finished with this fingerprint: hashes the
    /// outputs of its last [`Self::is_done`] call, as they are on disk now
    /// (after they were written), and writes the stamp atomically.
    pub fn mark_done(&self, stage: &str, fingerprint: &str) -> Result<()> {
        let outputs = self
            .outputs
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
            .get(stage)
            .cloned()
            .unwrap_or_default();
        let mut stamp = Stamp {
            fingerprint: fingerprint.to_string(),
            outputs: BTreeMap::new(),
        };
        for output in &outputs {
            stamp.outputs.insert(self.key(output), hash_file(output)?);
        }
        write_atomic(
            &self.path(stage),
            serde_json::to_string_pretty(&stamp)?.as_bytes(),
        )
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
            let read = fs::read_to_string(&path)
                .map_err(anyhow::Error::from)
                .and_then(|text| Ok(serde_json::from_str(&text)?));
            match read {
                Ok(result) => return Ok(result),
                Err(e) => eprintln!(
                    "warning: {} does not load ({e:#}): recomputing it",
                    path.display()
                ),
            }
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

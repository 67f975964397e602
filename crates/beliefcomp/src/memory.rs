//! `--max-memory-gb`: the one memory cap every command that reads a model
//! or allocates by a user-given size applies (issue 16).

use std::path::Path;

use anyhow::Context;
use pomdp_model::{Pomdp, ReadLimits};

/// The default of every `--max-memory-gb`.
pub const DEFAULT_MAX_MEMORY_GB: f64 = 4.0;

/// The reader limits of `--max-memory-gb gb`: NaN, infinite, zero and
/// negative values are refused (NaN used to turn the check off).
///
/// # Errors
/// A message naming the option when `gb` is not a finite number above zero.
pub fn limits(gb: f64) -> anyhow::Result<ReadLimits> {
    ReadLimits::from_gib(gb).map_err(|_| {
        anyhow::anyhow!("--max-memory-gb {gb}: a finite number of GiB above zero is needed")
    })
}

/// The cap in bytes of `--max-memory-gb gb`, after the same checks as [`limits`].
///
/// # Errors
/// As [`limits`].
pub fn max_bytes(gb: f64) -> anyhow::Result<u64> {
    Ok(limits(gb)?.max_bytes())
}

/// Loads a `.pomdp`, `.pomdp.gz` or saved model, refusing one whose model
/// would need more than `gb` GiB before allocating it.
///
/// # Errors
/// An invalid `gb`, or the file's own error, with its path and the cap.
pub fn load(path: &Path, gb: f64) -> anyhow::Result<Pomdp> {
    let limits = limits(gb)?;
    pomdp_model::load_with(path, &limits).with_context(|| {
        format!(
            "cannot load {} (read with --max-memory-gb {gb})",
            path.display()
        )
    })
}

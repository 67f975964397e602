//! Atomic file output (write a temporary file in the same folder, then
//! rename) and the CSV files of the reproduction.

use std::fs;
use std::hash::{Hash, Hasher};
use std::io::Write;
use std::path::Path;

use anyhow::{Context, Result, bail, ensure};
use belief_filter::BeliefSet;
use tempfile::NamedTempFile;

/// The name prefix of every temporary file the xtask writes; a run starts
/// by removing those a killed run left ([`remove_temporaries`]).
pub const TEMP_PREFIX: &str = ".xtask-tmp-";

/// A new temporary file beside `path` (same folder, so the final rename is
/// atomic), ending in `path`'s extension (the PNG encoder picks its format
/// from it). It deletes itself when dropped unpersisted, so an error leaves
/// nothing behind.
fn temporary(path: &Path) -> Result<NamedTempFile> {
    let parent = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    fs::create_dir_all(parent).with_context(|| format!("cannot create {}", parent.display()))?;
    let suffix = path
        .extension()
        .map(|e| format!(".{}", e.to_string_lossy()))
        .unwrap_or_default();
    let mut builder = tempfile::Builder::new();
    builder.prefix(TEMP_PREFIX).suffix(&suffix);
    // tempfile creates 0600 files by default; results are ordinary files, so
    // ask for 0666 and let the umask decide (0644 with the usual 022).
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        builder.permissions(fs::Permissions::from_mode(0o666));
    }
    builder
        .tempfile_in(parent)
        .with_context(|| format!("cannot create a temporary file in {}", parent.display()))
}

/// Renames `tmp` onto `path` (atomic on one file system).
fn persist(tmp: NamedTempFile, path: &Path) -> Result<()> {
    tmp.persist(path)
        .map(drop)
        .map_err(|e| anyhow::Error::new(e.error))
        .with_context(|| format!("cannot move {} into place", path.display()))
}

/// Writes `bytes` to `path` atomically: readers see the old file or the
/// complete new one, never a partial write.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let mut tmp = temporary(path)?;
    tmp.write_all(bytes)
        .and_then(|()| tmp.as_file().sync_all())
        .with_context(|| format!("cannot write {}", path.display()))?;
    persist(tmp, path)
}

/// Runs `save` on a temporary sibling of `path` (with the same extension),
/// then renames it into place (for savers that take a path, such as the
/// fitted models' and the figures'); the temporary file is removed if
/// `save` fails.
pub fn save_atomic(path: &Path, save: impl FnOnce(&Path) -> Result<()>) -> Result<()> {
    let tmp = temporary(path)?;
    save(tmp.path())?;
    persist(tmp, path)
}

/// Removes the temporary files a killed run left under `dir` (any depth):
/// those named with [`TEMP_PREFIX`] and the `.NAME.tmp-PID` files of
/// earlier versions. Returns how many.
pub fn remove_temporaries(dir: &Path) -> Result<usize> {
    let mut removed = 0;
    let Ok(entries) = fs::read_dir(dir) else {
        return Ok(0);
    };
    for entry in entries {
        let entry = entry.with_context(|| format!("cannot list {}", dir.display()))?;
        let path = entry.path();
        let name = entry.file_name().to_string_lossy().into_owned();
        if entry.file_type()?.is_dir() {
            removed += remove_temporaries(&path)?;
        } else if name.starts_with(TEMP_PREFIX) || (name.starts_with('.') && name.contains(".tmp-"))
        {
            fs::remove_file(&path)
                .with_context(|| format!("cannot remove the stale {}", path.display()))?;
            removed += 1;
        }
    }
    Ok(removed)
}

/// A 64-bit hash of a file's bytes, in hex (std's SipHash with its fixed
/// keys: detects damage and substitution, not an attacker).
pub fn hash_file(path: &Path) -> Result<String> {
    let bytes = fs::read(path).with_context(|| format!("cannot read {}", path.display()))?;
    let mut hasher = std::hash::DefaultHasher::new();
    bytes.hash(&mut hasher);
    Ok(format!("{:016x}", hasher.finish()))
}

/// `timings.csv`: `stage,seconds,resumed`, one line per stage. Wall-clock
/// seconds live only here, so every other output of two runs with the same
/// seed is byte-identical.
pub fn write_timings(path: &Path, timings: &[(String, f64, bool)]) -> Result<()> {
    write_csv(
        path,
        "stage,seconds,resumed",
        timings
            .iter()
            .map(|(stage, s, resumed)| format!("{},{s:.3},{resumed}", stage.replace(',', ";"))),
    )
}

/// Ends a run: the stage times to `timings.csv`, then `report.md`, which
/// holds no wall-clock seconds, so two runs with one seed write the same
/// report (issue 16).
pub fn write_timings_and_report(
    out: &Path,
    timings: &[(String, f64, bool)],
    report: &str,
) -> Result<()> {
    write_timings(&out.join("timings.csv"), timings)?;
    write_atomic(&out.join("report.md"), report.as_bytes())
}

/// Writes a CSV file atomically: the header line, then one line per row.
pub fn write_csv(path: &Path, header: &str, rows: impl IntoIterator<Item = String>) -> Result<()> {
    let mut text = String::from(header);
    text.push('\n');
    for row in rows {
        text.push_str(&row);
        text.push('\n');
    }
    write_atomic(path, text.as_bytes())
}

/// `beliefs.csv`: a header `state,b0,b1,…`, then one row per state (its
/// name and its probability under every belief), full precision.
pub fn write_beliefs(path: &Path, beliefs: &BeliefSet, state_names: &[String]) -> Result<()> {
    let n = beliefs.len();
    let header = std::iter::once("state".to_string())
        .chain((0..n).map(|j| format!("b{j}")))
        .collect::<Vec<_>>()
        .join(",");
    let rows = (0..beliefs.n_states()).map(|s| {
        let mut line = state_names[s].clone();
        for j in 0..n {
            line.push(',');
            line.push_str(&format!("{:e}", beliefs.belief(j)[s]));
        }
        line
    });
    write_csv(path, &header, rows)
}

/// Reads a file written by [`write_beliefs`] back.
pub fn read_beliefs(path: &Path) -> Result<BeliefSet> {
    let text =
        fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    let mut lines = text.lines();
    let header = lines.next().context("empty beliefs file")?;
    let n = header.split(',').count() - 1;
    let mut rows: Vec<Vec<f64>> = Vec::new();
    for (i, line) in lines.enumerate() {
        let values = line
            .split(',')
            .skip(1)
            .map(|v| v.parse::<f64>())
            .collect::<Result<Vec<_>, _>>()
            .with_context(|| format!("{}: line {} is not numeric", path.display(), i + 2))?;
        ensure!(
            values.len() == n,
            "{}: line {} has {} values, the header names {n} beliefs",
            path.display(),
            i + 2,
            values.len()
        );
        rows.push(values);
    }
    if rows.is_empty() {
        bail!("{} holds no states", path.display());
    }
    let mut set = BeliefSet::new(rows.len());
    for j in 0..n {
        let belief: Vec<f64> = rows.iter().map(|r| r[j]).collect();
        set.push(&belief);
    }
    Ok(set)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Results are readable by others as any file the user writes (the
    /// umask decides), not 0600 as tempfile's own default would leave them.
    #[cfg(unix)]
    #[test]
    fn atomic_writes_are_not_private_files() {
        use std::os::unix::fs::PermissionsExt;
        let dir = std::env::temp_dir().join(format!("xtask-perm-{}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        let path = dir.join("out.txt");
        write_atomic(&path, b"x").unwrap();
        let mode = fs::metadata(&path).unwrap().permissions().mode() & 0o777;
        // fs::write creates with 0666 & !umask: the mode a user expects.
        let plain = dir.join("plain.txt");
        fs::write(&plain, b"x").unwrap();
        let plain_mode = fs::metadata(&plain).unwrap().permissions().mode() & 0o777;
        assert_eq!(
            mode, plain_mode,
            "atomic write {mode:o} vs fs::write {plain_mode:o}"
        );
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn beliefs_round_trip_exactly_and_writes_leave_no_temporary_files() {
        let dir = std::env::temp_dir().join(format!("xtask-files-{}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        let mut set = BeliefSet::new(3);
        set.push(&[0.1, 0.2, 0.7]);
        set.push(&[1.0 / 3.0, 1e-300, 2.0 / 3.0 - 1e-300]);
        let path = dir.join("beliefs.csv");
        let names = ["a", "b", "c"].map(String::from).to_vec();
        write_beliefs(&path, &set, &names).unwrap();
        let back = read_beliefs(&path).unwrap();
        assert_eq!(back, set);
        let text = fs::read_to_string(&path).unwrap();
        assert!(text.starts_with("state,b0,b1\na,"));
        let leftovers: Vec<_> = fs::read_dir(&dir)
            .unwrap()
            .filter_map(|e| e.ok())
            .filter(|e| e.file_name().to_string_lossy().starts_with(TEMP_PREFIX))
            .collect();
        assert!(leftovers.is_empty());
        fs::write(&path, "state,b0\na,0.5,0.5\n").unwrap();
        assert!(read_beliefs(&path).is_err());
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_failed_save_leaves_nothing_and_stale_temporaries_are_removed() {
        let dir = std::env::temp_dir().join(format!("xtask-files-tmp-{}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        let target = dir.join("sub/figure.png");
        let err = save_atomic(&target, |tmp| {
            assert!(tmp.to_string_lossy().ends_with(".png"), "{}", tmp.display());
            fs::write(tmp, b"half a figure")?;
            bail!("renderer failed")
        })
        .unwrap_err();
        assert_eq!(err.to_string(), "renderer failed");
        assert_eq!(fs::read_dir(dir.join("sub")).unwrap().count(), 0);
        save_atomic(&target, |tmp| Ok(fs::write(tmp, b"whole")?)).unwrap();
        assert_eq!(fs::read(&target).unwrap(), b"whole");
        // What a kill -9 leaves: a new-style and an old-style temporary.
        fs::write(dir.join(format!("sub/{TEMP_PREFIX}abc.bin")), b"x").unwrap();
        fs::write(dir.join(".beliefs.csv.tmp-1234"), b"x").unwrap();
        assert_eq!(remove_temporaries(&dir).unwrap(), 2);
        let left: Vec<_> = fs::read_dir(dir.join("sub")).unwrap().collect();
        assert_eq!(left.len(), 1);
        assert_eq!(fs::read_dir(&dir).unwrap().count(), 1);
        assert_ne!(hash_file(&target).unwrap(), {
            fs::write(dir.join("other"), b"whold").unwrap();
            hash_file(&dir.join("other")).unwrap()
        });
        fs::remove_dir_all(&dir).unwrap();
    }
}

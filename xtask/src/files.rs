//! Atomic file output (write a temporary file in the same folder, then
//! rename) and the CSV files of the reproduction.

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail, ensure};
use belief_filter::BeliefSet;

/// A temporary sibling of `path`, unique to this process.
fn temporary(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    path.with_file_name(format!(".{name}.tmp-{}", std::process::id()))
}

/// Writes `bytes` to `path` atomically: readers see the old file or the
/// complete new one, never a partial write.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    if let Some(parent) = path.parent() {
        fs::create_dir_all(parent)
            .with_context(|| format!("cannot create {}", parent.display()))?;
    }
    let tmp = temporary(path);
    let mut file =
        fs::File::create(&tmp).with_context(|| format!("cannot create {}", tmp.display()))?;
    file.write_all(bytes)
        .and_then(|()| file.sync_all())
        .with_context(|| format!("cannot write {}", tmp.display()))?;
    drop(file);
    fs::rename(&tmp, path).with_context(|| format!("cannot move {} into place", path.display()))
}

/// Runs `save` on a temporary sibling of `path`, then renames it into place
/// (for savers that take a path, such as the fitted models').
pub fn save_atomic(path: &Path, save: impl FnOnce(&Path) -> Result<()>) -> Result<()> {
    if let Some(parent) = path.parent() {
        fs::create_dir_all(parent)
            .with_context(|| format!("cannot create {}", parent.display()))?;
    }
    let tmp = temporary(path);
    save(&tmp)?;
    fs::rename(&tmp, path).with_context(|| format!("cannot move {} into place", path.display()))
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
            .filter(|e| e.file_name().to_string_lossy().contains(".tmp-"))
            .collect();
        assert!(leftovers.is_empty());
        fs::write(&path, "state,b0\na,0.5,0.5\n").unwrap();
        assert!(read_beliefs(&path).is_err());
        fs::remove_dir_all(&dir).unwrap();
    }
}

//! One rank's columns of the data, and the sharded format they are read
//! from, so that no process of a distributed fit reads (or holds) all of B.
//!
//! A sharded data set is a directory:
//!
//! - `manifest.txt`: four lines, `epca column shards 1`, `rows D`,
//!   `columns N`, `columns_per_file C`;
//! - `columns-000000.bin`, `columns-000001.bin`, …: file k holds columns
//!   k·C .. min(N, (k+1)·C) by their non-zero entries, in the model-file
//!   framing of this crate (magic, version, kind `column-shard`, bincode
//!   body: rows D, first column, column pointers, row indices, values).
//!
//! Rank r of K reads only the files that overlap its columns (its share of
//! the 32-column blocks of the B̃ step, whatever C is) and checks them as
//! [`SparseDistributions::from_columns`] checks any data. The rows it owns
//! for the U step come from the other ranks' columns at the start of the
//! fit (one all-to-all of the non-zero entries), so nothing is stored twice.

use std::fs;
use std::io::BufReader;
use std::ops::Range;
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::comm::Layout;
use crate::io::{read_model, save_file, write_model};
use crate::{EpcaError, SparseDistributions};

/// The first line of a shard manifest.
const MANIFEST_HEADER: &str = "epca column shards 1";
/// The model-file kind of a shard file.
const KIND: &str = "column-shard";

/// The columns of the data that one rank of a distributed fit owns (see
/// [`crate::EpcaValidParams::fit_distributed`]): read from a sharded
/// directory ([`Shard::read`]) or cut from data in memory
/// ([`Shard::from_sparse`]).
#[derive(Debug, Clone)]
pub struct Shard {
    n_rows: usize,
    n_cols: usize,
    rank: usize,
    ranks: usize,
    first: usize,
    /// The owned columns (`None` when the rank owns none: more ranks than
    /// column blocks).
    columns: Option<SparseDistributions>,
}

#[derive(Serialize, Deserialize)]
struct ShardFile {
    n_rows: usize,
    first: usize,
    col_ptr: Vec<usize>,
    rows: Vec<usize>,
    values: Vec<f64>,
}

fn file_name(k: usize) -> String {
    format!("columns-{k:06}.bin")
}

fn format_error(path: &Path, what: String) -> EpcaError {
    EpcaError::Format(format!("{}: {what}", path.display()))
}

/// An entry error of columns that start at column `first`, renumbered.
fn renumber(err: EpcaError, first: usize) -> EpcaError {
    match err {
        EpcaError::NonFinite { row, column, value } => EpcaError::NonFinite {
            row,
            column: column + first,
            value,
        },
        EpcaError::Negative { row, column, value } => EpcaError::Negative {
            row,
            column: column + first,
            value,
        },
        EpcaError::RowIndex {
            row,
            column,
            n_rows,
        } => EpcaError::RowIndex {
            row,
            column: column + first,
            n_rows,
        },
        EpcaError::ZeroColumn { column } => EpcaError::ZeroColumn {
            column: column + first,
        },
        other => other,
    }
}

impl Shard {
    /// Rank `rank` of `ranks`'s columns of `data` (the columns of its share
    /// of the B̃ step's blocks).
    ///
    /// # Errors
    /// [`EpcaError::InvalidParameter`] when `rank >= ranks`.
    pub fn from_sparse(
        data: &SparseDistributions,
        rank: usize,
        ranks: usize,
    ) -> Result<Self, EpcaError> {
        check_rank(rank, ranks)?;
        let (d, n) = (data.n_rows(), data.n_cols());
        let cols = Layout::of(d, n, rank, ranks).cols;
        let columns = (!cols.is_empty())
            .then(|| {
                SparseDistributions::from_columns(
                    d,
                    cols.clone().map(|j| {
                        let (rows, values) = data.column(j);
                        rows.iter().copied().zip(values.iter().copied())
                    }),
                )
            })
            .transpose()?;
        Ok(Self {
            n_rows: d,
            n_cols: n,
            rank,
            ranks,
            first: cols.start,
            columns,
        })
    }

    /// Reads rank `rank` of `ranks`'s columns from the sharded directory
    /// `dir` (see the module documentation), and only the files it needs.
    ///
    /// # Errors
    /// [`EpcaError::Io`] for a missing or unreadable file,
    /// [`EpcaError::Format`] for a manifest or shard file that is not one or
    /// disagrees with the manifest, the entry errors of
    /// [`SparseDistributions::from_columns`] (with the data's column
    /// numbers), and [`EpcaError::InvalidParameter`] when `rank >= ranks`.
    pub fn read(dir: impl AsRef<Path>, rank: usize, ranks: usize) -> Result<Self, EpcaError> {
        check_rank(rank, ranks)?;
        let dir = dir.as_ref();
        let (d, n, per_file) = read_manifest(&dir.join("manifest.txt"))?;
        let cols = Layout::of(d, n, rank, ranks).cols;
        let mut entries: Vec<Vec<(usize, f64)>> = Vec::with_capacity(cols.len());
        if !cols.is_empty() {
            for k in cols.start / per_file..=(cols.end - 1) / per_file {
                let path = dir.join(file_name(k));
                let file = read_shard_file(&path, d, k * per_file, per_file.min(n - k * per_file))?;
                let (lo, hi) = (
                    cols.start.max(file.first),
                    cols.end.min(file.first + per_file),
                );
                for j in lo..hi {
                    let range = file.col_ptr[j - file.first]..file.col_ptr[j - file.first + 1];
                    entries.push(
                        file.rows[range.clone()]
                            .iter()
                            .copied()
                            .zip(file.values[range].iter().copied())
                            .collect(),
                    );
                }
            }
        }
        let columns = (!cols.is_empty())
            .then(|| {
                SparseDistributions::from_columns(d, entries).map_err(|e| renumber(e, cols.start))
            })
            .transpose()?;
        Ok(Self {
            n_rows: d,
            n_cols: n,
            rank,
            ranks,
            first: cols.start,
            columns,
        })
    }

    /// Writes `data` as a sharded directory `dir` (created if missing) with
    /// `columns_per_file` columns per file; each file is written through a
    /// temporary and renamed, the manifest last.
    ///
    /// # Errors
    /// [`EpcaError::InvalidParameter`] for `columns_per_file == 0`;
    /// [`EpcaError::Io`] when a file cannot be written.
    pub fn write_dir(
        data: &SparseDistributions,
        dir: impl AsRef<Path>,
        columns_per_file: usize,
    ) -> Result<(), EpcaError> {
        if columns_per_file == 0 {
            return Err(EpcaError::InvalidParameter {
                name: "columns_per_file",
                reason: "must be at least 1".into(),
            });
        }
        let dir = dir.as_ref();
        fs::create_dir_all(dir)?;
        let n = data.n_cols();
        for k in 0..n.div_ceil(columns_per_file) {
            let first = k * columns_per_file;
            let mut body = ShardFile {
                n_rows: data.n_rows(),
                first,
                col_ptr: vec![0],
                rows: Vec::new(),
                values: Vec::new(),
            };
            for j in first..n.min(first + columns_per_file) {
                let (rows, values) = data.column(j);
                body.rows.extend_from_slice(rows);
                body.values.extend_from_slice(values);
                body.col_ptr.push(body.rows.len());
            }
            save_file(&dir.join(file_name(k)), |w| write_model(w, KIND, &body))?;
        }
        let manifest = format!(
            "{MANIFEST_HEADER}\nrows {}\ncolumns {n}\ncolumns_per_file {columns_per_file}\n",
            data.n_rows()
        );
        save_file(&dir.join("manifest.txt"), |w| {
            use std::io::Write;
            w.write_all(manifest.as_bytes())?;
            Ok(())
        })
    }

    /// Number of rows |S| of the whole data.
    pub fn n_rows(&self) -> usize {
        self.n_rows
    }

    /// Number of columns n of the whole data.
    pub fn n_cols(&self) -> usize {
        self.n_cols
    }

    /// The columns this shard holds.
    pub fn columns(&self) -> Range<usize> {
        let count = self.columns.as_ref().map_or(0, SparseDistributions::n_cols);
        self.first..self.first + count
    }

    /// The rank this shard is for and the number of ranks.
    pub fn rank_of(&self) -> (usize, usize) {
        (self.rank, self.ranks)
    }

    /// Column `j` of the data (in [`Shard::columns`]) as (rows, values).
    pub(crate) fn column(&self, j: usize) -> (&[usize], &[f64]) {
        self.columns
            .as_ref()
            .expect("only owned columns are asked for")
            .column(j - self.first)
    }
}

fn check_rank(rank: usize, ranks: usize) -> Result<(), EpcaError> {
    if rank >= ranks {
        return Err(EpcaError::InvalidParameter {
            name: "rank",
            reason: format!("rank {rank} of {ranks} ranks: ranks are numbered 0..{ranks}"),
        });
    }
    Ok(())
}

/// (rows, columns, columns per file) of a manifest.
fn read_manifest(path: &Path) -> Result<(usize, usize, usize), EpcaError> {
    let text = fs::read_to_string(path)?;
    let mut lines = text.lines();
    if lines.next() != Some(MANIFEST_HEADER) {
        return Err(format_error(
            path,
            format!("the first line is not `{MANIFEST_HEADER}`"),
        ));
    }
    let mut value = |key: &str| -> Result<usize, EpcaError> {
        let line = lines.next().unwrap_or_default();
        line.strip_prefix(key)
            .and_then(|v| v.strip_prefix(' '))
            .and_then(|v| v.trim().parse::<usize>().ok())
            .filter(|&v| v > 0)
            .ok_or_else(|| {
                format_error(
                    path,
                    format!("expected `{key} <positive integer>`, found `{line}`"),
                )
            })
    };
    Ok((
        value("rows")?,
        value("columns")?,
        value("columns_per_file")?,
    ))
}

/// Reads shard file `path`, which must hold `count` columns from `first`
/// of `d` rows, with consistent pointers (the entries are checked later).
fn read_shard_file(
    path: &Path,
    d: usize,
    first: usize,
    count: usize,
) -> Result<ShardFile, EpcaError> {
    let file = read_model::<ShardFile>(BufReader::new(fs::File::open(path)?), KIND)
        .map_err(|e| format_error(path, e.to_string()))?;
    let consistent = file.n_rows == d
        && file.first == first
        && file.col_ptr.len() == count + 1
        && file.col_ptr[0] == 0
        && file.col_ptr.windows(2).all(|w| w[0] <= w[1])
        && file.col_ptr[count] == file.rows.len()
        && file.rows.len() == file.values.len();
    if !consistent {
        return Err(format_error(
            path,
            format!(
                "expected columns {first}..{} of {d} rows with consistent pointers; the file \
                 disagrees with the manifest or is damaged",
                first + count
            ),
        ));
    }
    Ok(file)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn data() -> SparseDistributions {
        SparseDistributions::from_columns(
            300,
            (0..70).map(|j| vec![(j, 1.0), (j + 100, 0.0), (299, 0.5)]),
        )
        .unwrap()
    }

    #[test]
    fn written_shards_read_back_as_each_ranks_columns() {
        let data = data();
        let dir = std::env::temp_dir().join(format!("epca-shards-{}", std::process::id()));
        Shard::write_dir(&data, &dir, 20).unwrap();
        for ranks in 1..=4 {
            for rank in 0..ranks {
                let read = Shard::read(&dir, rank, ranks).unwrap();
                let cut = Shard::from_sparse(&data, rank, ranks).unwrap();
                assert_eq!(read.columns(), cut.columns());
                assert_eq!(read.columns, cut.columns);
            }
        }
        assert!(matches!(
            Shard::read(&dir, 2, 2),
            Err(EpcaError::InvalidParameter { name: "rank", .. })
        ));
        fs::remove_file(dir.join(file_name(1))).unwrap();
        assert!(matches!(Shard::read(&dir, 0, 1), Err(EpcaError::Io(_))));
        fs::write(dir.join("manifest.txt"), "epca column shards 1\nrows x\n").unwrap();
        assert!(matches!(Shard::read(&dir, 0, 1), Err(EpcaError::Format(_))));
        fs::remove_dir_all(&dir).unwrap();
    }
}

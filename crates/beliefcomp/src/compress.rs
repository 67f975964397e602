//! `beliefcomp compress`: PCA or E-PCA of distributions in a CSV file, with
//! the reconstruction-error table for 1..L bases (the `errors.csv` schema of
//! the reproductions), the bases and the coordinates.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{Context, bail};

use crate::table::{read_table, to_matrix};
use epca::{
    Distributions, Epca, EpcaModel, ErrorRow, Exponential, FittedModel, Pca, PcaModel,
    ReconstructionErrors, reconstruction_errors,
};

/// Which compression to run.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    /// Uncentred PCA by thin SVD (eq. 1), reconstructions per footnote 4.
    Pca,
    /// E-PCA with the exponential link (eq. 6-8).
    Epca,
    /// E-PCA with the normalised link (footnote 5).
    EpcaNormalized,
}

impl Method {
    fn name(self) -> &'static str {
        match self {
            Method::Pca => "pca",
            Method::Epca => "epca",
            Method::EpcaNormalized => "epca-normalized",
        }
    }
}

/// Arguments of `beliefcomp compress`.
#[derive(clap::Args, Debug)]
pub struct CompressArgs {
    /// CSV file of numbers: one distribution per column (rows = states), or
    /// one per row with `--rows`. Blank lines and lines starting with `#` are
    /// skipped. A first line with no number in it is a header and is
    /// skipped; a first column that is not a number on any line is a label
    /// column and is skipped (so the reproductions' `beliefs.csv`, with its
    /// `state,b0,...` header and state names, reads as it is).
    #[arg(long)]
    pub input: PathBuf,
    /// Compression method.
    #[arg(long, value_enum)]
    pub method: Method,
    /// Number of bases L of the model whose bases and coordinates are written.
    #[arg(long)]
    pub bases: usize,
    /// Report errors for 1..=this many bases (default: --bases).
    #[arg(long)]
    pub max_bases: Option<usize>,
    /// Seed of the E-PCA initialisation.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Output directory for errors.csv, bases.csv and coordinates.csv.
    #[arg(long, default_value = ".")]
    pub out: PathBuf,
    /// Read one distribution per row instead of per column.
    #[arg(long)]
    pub rows: bool,
    /// Fit across the ranks of `mpirun` (the `mpi` feature): `--input` is a
    /// folder written by `beliefcomp shard`, each rank reads its own files,
    /// and only bases.csv and coordinates.csv are written (docs/distributed.md).
    #[arg(long)]
    pub distributed: bool,
}

/// A fitted model of either kind.
enum Model {
    Pca(PcaModel),
    Epca(EpcaModel<Exponential>),
}

impl Model {
    fn fit(method: Method, l: usize, seed: u64, data: Distributions<'_>) -> anyhow::Result<Self> {
        Ok(match method {
            Method::Pca => Model::Pca(Pca::params(l).fit(data)?),
            Method::Epca => Model::Epca(Epca::params(l).seed(seed).fit(data)?),
            Method::EpcaNormalized => Model::Epca(Epca::normalized(l).seed(seed).fit(data)?),
        })
    }

    fn fitted(&self) -> &dyn FittedModel {
        match self {
            Model::Pca(m) => m,
            Model::Epca(m) => m,
        }
    }

    fn basis(&self) -> &[f64] {
        match self {
            Model::Pca(m) => m.basis(),
            Model::Epca(m) => m.basis(),
        }
    }
}

/// Writes `text` to `path` atomically: a temporary file in the same
/// directory (`tempfile`), then `NamedTempFile::persist` renames it into
/// place (not synced, as before); on failure the temporary file is removed.
fn write_atomic(path: &Path, text: &str) -> anyhow::Result<()> {
    use std::io::Write;
    let parent = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    let mut builder = tempfile::Builder::new();
    builder.suffix(".csv.tmp");
    // tempfile creates 0600 files; a result is an ordinary file (0666 less
    // the umask, as `std::fs::write` gives).
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        builder.permissions(std::fs::Permissions::from_mode(0o666));
    }
    let mut tmp = builder
        .tempfile_in(parent)
        .with_context(|| format!("cannot write {}", path.display()))?;
    tmp.write_all(text.as_bytes())
        .with_context(|| format!("cannot write {}", path.display()))?;
    tmp.persist(path)
        .map_err(|e| e.error)
        .with_context(|| format!("cannot write {}", path.display()))?;
    Ok(())
}

/// `rows × cols` values, one CSV line per row, with a header.
fn matrix_csv(header: &[String], rows: usize, value: impl Fn(usize, usize) -> f64) -> String {
    let mut s = header.join(",");
    s.push('\n');
    for i in 0..rows {
        let line: Vec<String> = (0..header.len())
            .map(|c| format!("{:e}", value(i, c)))
            .collect();
        s.push_str(&line.join(","));
        s.push('\n');
    }
    s
}

fn print_row(l: usize, e: &ReconstructionErrors) {
    println!(
        "{l:>5}  {:>11.4e} {:>11.4e}  {:>11.4e} {:>11.4e}  {:>11.4e} {:>11.4e}",
        e.kl.mean, e.kl.std, e.unnormalized_kl.mean, e.unnormalized_kl.std, e.l2.mean, e.l2.std
    );
}

/// Writes `bases.csv` (dim × l) and `coordinates.csv` (n × l) to `out`.
pub(crate) fn write_model_csvs(
    out: &Path,
    basis: &[f64],
    coords: &[f64],
    dim: usize,
    l: usize,
) -> anyhow::Result<()> {
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    let names = |prefix: &str| (1..=l).map(|a| format!("{prefix}{a}")).collect::<Vec<_>>();
    let n = coords.len() / l;
    write_atomic(
        &out.join("bases.csv"),
        &matrix_csv(&names("basis_"), dim, |i, a| basis[a * dim + i]),
    )?;
    write_atomic(
        &out.join("coordinates.csv"),
        &matrix_csv(&names("coord_"), n, |j, a| coords[j * l + a]),
    )?;
    println!(
        "wrote bases.csv ({dim} states x {l} bases) and coordinates.csv ({n} distributions x {l}) to {}",
        out.display()
    );
    Ok(())
}

/// Runs `beliefcomp compress`.
pub fn run(args: &CompressArgs) -> anyhow::Result<()> {
    if args.bases == 0 {
        bail!("--bases must be at least 1");
    }
    if args.distributed {
        return crate::distributed::compress(args);
    }
    let max = args.max_bases.unwrap_or(args.bases);
    if max == 0 {
        bail!("--max-bases must be at least 1");
    }
    let table = read_table(&args.input)?;
    if let Some(line) = table.header {
        eprintln!(
            "{}: line {line} has no number: read as a header and skipped",
            args.input.display()
        );
    }
    if table.labels {
        eprintln!(
            "{}: the first column is not numeric: read as labels and skipped",
            args.input.display()
        );
    }
    let (data, dim) = to_matrix(&table, args.rows, &args.input.display().to_string())?;
    let dist = Distributions::new(&data, dim)?;
    let n = dist.n_cols();
    let limit = match args.method {
        Method::Pca => dim.min(n),
        Method::Epca | Method::EpcaNormalized => dim,
    };
    let wanted = max.max(args.bases);
    if wanted > limit {
        bail!(
            "{wanted} bases requested but {} allows at most {limit} here ({n} distributions over {dim} states)",
            args.method.name()
        );
    }
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("cannot create {}", args.out.display()))?;
    println!(
        "{} distributions over {dim} states, method {}",
        n,
        args.method.name()
    );
    println!(
        "bases  {:>11} {:>11}  {:>11} {:>11}  {:>11} {:>11}",
        "mean KL", "std KL", "mean UKL", "std UKL", "mean L2^2", "std L2^2"
    );
    let mut csv = String::from(ErrorRow::CSV_HEADER);
    csv.push('\n');
    let mut chosen = None;
    for l in 1..=max {
        let model = Model::fit(args.method, l, args.seed, dist)
            .with_context(|| format!("fitting {l} bases"))?;
        let fitted = model.fitted();
        let errors = reconstruction_errors(fitted, dist, Some(fitted.training_coordinates()))?;
        print_row(l, &errors);
        let _ = writeln!(
            csv,
            "{}",
            ErrorRow::new(args.method.name(), l, &errors).to_csv_line()
        );
        if l == args.bases {
            chosen = Some(model);
        }
    }
    let model = match chosen {
        Some(m) => m,
        None => Model::fit(args.method, args.bases, args.seed, dist)
            .with_context(|| format!("fitting {} bases", args.bases))?,
    };
    write_atomic(&args.out.join("errors.csv"), &csv)?;
    println!(
        "wrote {} (errors for 1..{max} bases)",
        args.out.join("errors.csv").display()
    );
    write_model_csvs(
        &args.out,
        model.basis(),
        model.fitted().training_coordinates(),
        dim,
        args.bases,
    )
}

//! Compresses a CSV of distributions with E-PCA (exponential link, Table 1)
//! and PCA, and prints their reconstruction errors for 1..=L bases.
//!
//! The CSV has the layout `cargo xtask reproduce toy` writes to
//! `beliefs.csv`: a header row, then one row per state whose first field is
//! a label and whose other fields hold one number per distribution (so each
//! column after the first is one distribution).
//!
//! ```text
//! cargo run --release -p epca --example compress -- beliefs.csv 3
//! ```

use std::error::Error;

use epca::{Compressor, Distributions, Epca, ErrorRow, Pca, error_table};

fn main() -> Result<(), Box<dyn Error>> {
    let mut args = std::env::args().skip(1);
    let path = args
        .next()
        .ok_or("usage: compress <beliefs.csv> [max bases, default 3]")?;
    let max_bases: usize = args.next().map_or(Ok(3), |s| s.parse())?;
    let (values, n_states) = read_columns(&std::fs::read_to_string(&path)?, &path)?;
    let data = Distributions::new(&values, n_states)?;
    println!(
        "{path}: {} distributions over {n_states} states",
        data.n_cols()
    );

    let model = Epca::params(max_bases).seed(1).fit(data)?;
    let info = model.info();
    println!(
        "E-PCA, {max_bases} bases: {:?} after {} sweeps, divergence {:.4}",
        info.stop, info.iterations, info.divergence
    );
    let first = model.project(data.column(0), None)?;
    println!("first distribution -> coordinates {first:.3?}");

    println!("{}", ErrorRow::CSV_HEADER);
    let pca = error_table(data, None, max_bases, |l| Pca::params(l).fit(data))?;
    let epca = error_table(data, None, max_bases, |l| Epca::params(l).seed(1).fit(data))?;
    for (method, table) in [("pca", &pca), ("epca", &epca)] {
        for entry in table {
            println!(
                "{}",
                ErrorRow::new(method, entry.bases, &entry.training).to_csv_line()
            );
        }
    }
    Ok(())
}

/// Column-major values and the number of rows of the CSV's numeric part.
fn read_columns(text: &str, path: &str) -> Result<(Vec<f64>, usize), Box<dyn Error>> {
    let mut rows: Vec<Vec<f64>> = Vec::new();
    for (number, line) in text.lines().enumerate().skip(1) {
        let row =
            line.split(',')
                .skip(1)
                .map(|field| {
                    field.trim().parse::<f64>().map_err(|e| {
                        format!("{path}:{}: `{field}` is not a number ({e})", number + 1)
                    })
                })
                .collect::<Result<Vec<f64>, _>>()?;
        if let Some(first) = rows.first()
            && first.len() != row.len()
        {
            return Err(format!(
                "{path}:{}: {} numbers, the first row has {}",
                number + 1,
                row.len(),
                first.len()
            )
            .into());
        }
        rows.push(row);
    }
    let n_rows = rows.len();
    let n_cols = rows.first().map_or(0, Vec::len);
    let values = (0..n_cols)
        .flat_map(|j| rows.iter().map(move |row| row[j]))
        .collect();
    Ok((values, n_rows))
}

//! The CSV reader of `beliefcomp compress`: numbers, one distribution per
//! column (or per row), with a header row and a label column recognised and
//! skipped. Depends on `std`, `anyhow` and `csv` only, so that the fuzz
//! target `compress_csv` compiles this file as it is (with those two
//! crates; `fuzz/`, docs/reliability.md).

use std::path::Path;

use anyhow::{Context, bail};

/// A CSV of numbers, with the file line number of every row, and what was
/// recognised around the numbers.
pub struct Table {
    /// The numbers, one row per data line.
    pub rows: Vec<Vec<f64>>,
    /// The file line number of every row.
    pub lines: Vec<usize>,
    /// The line number of a header row that was skipped.
    pub header: Option<usize>,
    /// Whether a leading label column was skipped.
    pub labels: bool,
}

fn is_number(field: &str) -> bool {
    field.trim().parse::<f64>().is_ok()
}

/// The data records of a CSV (blank lines and `#` comments skipped) with
/// the line each starts on, split into trimmed fields by the `csv` crate
/// (so a quoted label may hold a comma).
///
/// # Errors
/// A record the `csv` crate cannot read, by line.
fn data_lines(text: &str, name: &str) -> anyhow::Result<Vec<(usize, Vec<String>)>> {
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .trim(csv::Trim::All)
        .comment(Some(b'#'))
        .from_reader(text.as_bytes());
    let mut lines = Vec::new();
    for record in reader.records() {
        let record = record.map_err(|e| {
            let line = e.position().map_or(0, csv::Position::line);
            anyhow::anyhow!("{name}: line {line}: {e}")
        })?;
        // The csv crate dates a record after blank lines from the first
        // of them: count them to name the record's own line.
        let (line, byte) = record
            .position()
            .map_or((0, 0), |p| (p.line() as usize, p.byte() as usize));
        let blanks = text.as_bytes()[byte.min(text.len())..]
            .iter()
            .take_while(|&&b| b == b'\n' || b == b'\r')
            .filter(|&&b| b == b'\n')
            .count();
        let line = line + blanks;
        let blank = record.len() == 1 && record[0].is_empty();
        // An indented `#` comment is a comment too.
        let comment = record.get(0).is_some_and(|f| f.starts_with('#'));
        if !blank && !comment {
            lines.push((line, record.iter().map(str::to_owned).collect()));
        }
    }
    Ok(lines)
}

/// Reads a CSV of numbers, recognising (auto-detection, documented in
/// `--help`):
/// - a **header row**: the first data line, when none of its fields is a
///   number (e.g. `state,b0,b1,...`), is skipped;
/// - a **label column**: the first field of every other data line, when it
///   is not a number on any of them while the line has more fields (e.g.
///   `0 (c0p0)`), is skipped.
///
/// Anything else that is not a finite non-negative number is an error naming
/// the line and field, as are ragged lines.
pub fn read_table(path: &Path) -> anyhow::Result<Table> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    parse_table(&text, &path.display().to_string())
}

/// [`read_table`] on the text of a file called `name` (for messages). A
/// leading UTF-8 byte-order mark is skipped (spreadsheets write one).
pub fn parse_table(text: &str, name: &str) -> anyhow::Result<Table> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut lines = data_lines(text, name)?;
    let header = match lines.first() {
        Some((line, fields)) if !fields.iter().any(|f| is_number(f)) => Some(*line),
        _ => None,
    };
    if header.is_some() {
        lines.remove(0);
    }
    let labels = !lines.is_empty()
        && lines
            .iter()
            .all(|(_, fields)| fields.len() > 1 && !is_number(&fields[0]));
    let mut table = Table {
        rows: Vec::new(),
        lines: Vec::new(),
        header,
        labels,
    };
    let skip = usize::from(labels);
    for (line_no, fields) in lines {
        let mut row = Vec::new();
        for (f, field) in fields.iter().enumerate().skip(skip) {
            let value: f64 = field.parse().map_err(|_| {
                anyhow::anyhow!(
                    "{}: line {line_no}, field {}: `{field}` is not a number",
                    name,
                    f + 1
                )
            })?;
            if !value.is_finite() {
                bail!(
                    "{}: line {line_no}, field {}: `{field}` is not a finite number",
                    name,
                    f + 1
                );
            }
            if value < 0.0 {
                bail!(
                    "{}: line {line_no}, field {}: negative entry {value}; distributions must be >= 0",
                    name,
                    f + 1
                );
            }
            row.push(value);
        }
        if let Some(first) = table.rows.first()
            && first.len() != row.len()
        {
            bail!(
                "{}: line {line_no} has {} fields but line {} has {}; every line needs the same number",
                name,
                row.len() + skip,
                table.lines[0],
                first.len() + skip
            );
        }
        table.rows.push(row);
        table.lines.push(line_no);
    }
    if table.rows.is_empty() {
        bail!("{}: no data lines", name);
    }
    Ok(table)
}

/// Column-major |S| × n matrix and its |S|, with zero-mass distributions
/// reported by line (rows mode) or by field (columns mode).
pub fn to_matrix(table: &Table, rows: bool, name: &str) -> anyhow::Result<(Vec<f64>, usize)> {
    let (n_lines, n_fields) = (table.rows.len(), table.rows[0].len());
    if rows {
        for (row, line) in table.rows.iter().zip(&table.lines) {
            check_sum(row.iter().sum(), || format!("{name}: line {line}"))?;
        }
        Ok((table.rows.concat(), n_fields))
    } else {
        let mut data = vec![0.0; n_lines * n_fields];
        for (i, row) in table.rows.iter().enumerate() {
            for (j, &v) in row.iter().enumerate() {
                data[j * n_lines + i] = v;
            }
        }
        for j in 0..n_fields {
            check_sum(data[j * n_lines..(j + 1) * n_lines].iter().sum(), || {
                format!(
                    "{name}: column {} (field {} of lines {}-{})",
                    j + 1,
                    j + 1 + usize::from(table.labels),
                    table.lines[0],
                    table.lines[n_lines - 1]
                )
            })?;
        }
        Ok((data, n_lines))
    }
}

/// A distribution's total must be above zero and finite (two entries of
/// 1e308 overflow to +∞, which normalising would turn into zeros).
fn check_sum(sum: f64, what: impl Fn() -> String) -> anyhow::Result<()> {
    if !sum.is_finite() {
        bail!(
            "{}: the entries sum to more than the largest number ({:e}): \
             divide them by a common factor",
            what(),
            f64::MAX
        );
    }
    if sum <= 0.0 {
        bail!("{}: the distribution sums to 0", what());
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quoted_labels_comments_and_blank_lines_keep_their_line_numbers() {
        // A quoted label may hold a comma (the `csv` crate reads quotes);
        // blank lines, `#` comments (indented too) and the header are
        // skipped, and an error still names the file's own line.
        let text = "state,b0,b1\n\n\"s0, left\",0.5,0.25\n  # a note\n\n\r\n\"s1, right\",0.5,x\n";
        let err = parse_table(text, "t.csv").err().expect("x is not a number");
        assert_eq!(
            err.to_string(),
            "t.csv: line 7, field 3: `x` is not a number"
        );
        let ok = parse_table(&text.replace(",x", ",0.75"), "t.csv").unwrap();
        assert_eq!((ok.header, ok.labels), (Some(1), true));
        assert_eq!(ok.rows, vec![vec![0.5, 0.25], vec![0.5, 0.75]]);
        assert_eq!(ok.lines, vec![3, 7]);
    }
}

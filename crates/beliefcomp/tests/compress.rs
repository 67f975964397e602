//! `beliefcomp compress` on hand-made CSV files, including malformed ones.

use std::path::{Path, PathBuf};

mod common;

/// Runs `beliefcomp compress ARGS…`: success, stdout and stderr.
fn compress(args: &[&str]) -> (bool, String, String) {
    common::outcome(&common::beliefcomp(&[&["compress"], args].concat()))
}

/// Writes `text` to `DIR/NAME.csv` and compresses it by `method` with
/// `bases` bases into `DIR/NAME/`, `extra` options after: success, stdout
/// and stderr.
fn compress_file(
    dir: &Path,
    name: &str,
    text: &str,
    method: &str,
    bases: &str,
    extra: &[&str],
) -> (bool, String, String) {
    let name = name.replace(' ', "_");
    let input = dir.join(format!("{name}.csv"));
    std::fs::write(&input, text).unwrap();
    let out = dir.join(name);
    let (input, out) = (input.to_str().unwrap(), out.to_str().unwrap());
    let args = [
        "--input", input, "--method", method, "--bases", bases, "--out", out,
    ];
    compress(&[&args[..], extra].concat())
}

/// 12 states × 10 distributions (blobs), one distribution per column.
fn blob_csv() -> String {
    let (d, n) = (12, 10);
    let mut cols = Vec::new();
    for j in 0..n {
        let c = 1.0 + j as f64;
        let mut col: Vec<f64> = (0..d)
            .map(|i| (-0.5 * ((i as f64 - c) / 1.5).powi(2)).exp())
            .collect();
        let s: f64 = col.iter().sum();
        col.iter_mut().for_each(|v| *v /= s);
        cols.push(col);
    }
    (0..d)
        .map(|i| {
            cols.iter()
                .map(|c| format!("{}", c[i]))
                .collect::<Vec<_>>()
                .join(",")
        })
        .collect::<Vec<_>>()
        .join("\n")
}

fn parse_csv(path: &PathBuf) -> (String, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap().to_string();
    (
        header,
        lines
            .map(|l| l.split(',').map(str::to_string).collect())
            .collect(),
    )
}

#[test]
fn writes_the_error_table_bases_and_coordinates_for_each_method() {
    let dir = common::scratch("compress-ok");
    let input = dir.join("beliefs.csv");
    std::fs::write(&input, blob_csv()).unwrap();
    for method in ["pca", "epca", "epca-normalized"] {
        let out = dir.join(method);
        let (ok, stdout, stderr) = compress(&[
            "--input",
            input.to_str().unwrap(),
            "--method",
            method,
            "--bases",
            "3",
            "--max-bases",
            "4",
            "--seed",
            "5",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(ok, "{method}: {stderr}");
        assert!(
            stdout.contains("10 distributions over 12 states"),
            "{stdout}"
        );
        let (header, rows) = parse_csv(&out.join("errors.csv"));
        assert_eq!(header, "method,bases,mean_kl,std_kl,mean_l2,std_l2");
        assert_eq!(rows.len(), 4);
        for (k, row) in rows.iter().enumerate() {
            assert_eq!(row[0], method);
            assert_eq!(row[1], (k + 1).to_string());
            let values: Vec<f64> = row[2..].iter().map(|v| v.parse().unwrap()).collect();
            assert!(values.iter().all(|v| v.is_finite() && *v >= 0.0));
        }
        // KL with 4 bases is well below KL with 1 basis.
        let kl = |r: &Vec<String>| r[2].parse::<f64>().unwrap();
        assert!(kl(&rows[3]) < 0.5 * kl(&rows[0]), "{method}: {rows:?}");
        let (bh, bases) = parse_csv(&out.join("bases.csv"));
        assert_eq!(bh, "basis_1,basis_2,basis_3");
        assert_eq!(bases.len(), 12);
        let (ch, coords) = parse_csv(&out.join("coordinates.csv"));
        assert_eq!(ch, "coord_1,coord_2,coord_3");
        assert_eq!(coords.len(), 10);
        assert!(
            coords
                .iter()
                .all(|r| r.len() == 3 && r.iter().all(|v| v.parse::<f64>().is_ok()))
        );
    }
}

#[test]
fn reads_one_distribution_per_row() {
    let dir = common::scratch("compress-rows");
    let text = "# two distributions over 3 states\n0.2,0.3,0.5\n\n1,0,0\n";
    let (ok, stdout, stderr) = compress_file(&dir, "rows", text, "pca", "2", &["--rows"]);
    assert!(ok, "{stderr}");
    assert!(stdout.contains("2 distributions over 3 states"), "{stdout}");
    let (_, coords) = parse_csv(&dir.join("rows").join("coordinates.csv"));
    assert_eq!(coords.len(), 2);
}

#[test]
fn a_header_row_and_a_label_column_are_recognised_and_skipped() {
    // The reproductions' beliefs.csv: `state,b0,...` header, state names.
    let dir = common::scratch("compress-labelled");
    let plain = blob_csv();
    let labelled: String = std::iter::once(
        std::iter::once("state".to_string())
            .chain((0..10).map(|j| format!("b{j}")))
            .collect::<Vec<_>>()
            .join(","),
    )
    .chain(
        plain
            .lines()
            .enumerate()
            .map(|(i, l)| format!("{i} (c0p{i}),{l}")),
    )
    .collect::<Vec<_>>()
    .join("\n");
    let compress = |name: &str, text: &str| {
        let (ok, stdout, stderr) = compress_file(&dir, name, text, "pca", "2", &[]);
        assert!(ok, "{name}: {stderr}");
        let errors = std::fs::read_to_string(dir.join(name).join("errors.csv")).unwrap();
        (stdout, stderr, errors)
    };
    let (_, quiet, expected) = compress("plain", &plain);
    assert!(
        !quiet.contains("header") && !quiet.contains("labels"),
        "{quiet}"
    );
    let (stdout, stderr, errors) = compress("labelled", &labelled);
    assert!(
        stdout.contains("10 distributions over 12 states"),
        "{stdout}"
    );
    assert!(
        stderr.contains("line 1 has no number: read as a header"),
        "{stderr}"
    );
    assert!(
        stderr.contains("first column is not numeric: read as labels"),
        "{stderr}"
    );
    assert_eq!(errors, expected, "the same numbers give the same table");
    // Header alone, and labels alone, are recognised each on their own.
    let header_only = format!(
        "{}\n{plain}",
        (0..10)
            .map(|j| format!("b{j}"))
            .collect::<Vec<_>>()
            .join(",")
    );
    assert_eq!(compress("header", &header_only).2, expected);
    let labels_only: String = labelled.lines().skip(1).collect::<Vec<_>>().join("\n");
    assert_eq!(compress("labels", &labels_only).2, expected);
}

#[test]
fn a_utf8_byte_order_mark_is_skipped() {
    // Issue 16: a spreadsheet's BOM before the first number was refused.
    let dir = common::scratch("compress-bom");
    let text = "\u{feff}0.5,0.25\n0.5,0.75\n";
    let (ok, stdout, stderr) = compress_file(&dir, "bom", text, "pca", "1", &[]);
    assert!(ok, "{stderr}");
    assert!(stdout.contains("2 distributions over 2 states"), "{stdout}");
    assert!(!stderr.contains("header"), "{stderr}");
}

#[test]
fn malformed_csv_is_a_clear_error_with_its_line() {
    let dir = common::scratch("compress-bad");
    let cases = [
        (
            "ragged",
            "0.5,0.5\n0.5\n",
            false,
            "line 2 has 1 fields but line 1 has 2",
        ),
        (
            "text",
            "0.5,0.5\n0.5,abc\n",
            false,
            "line 2, field 2: `abc` is not a number",
        ),
        (
            "negative",
            "0.5,0.5\n-0.5,0.5\n",
            false,
            "line 2, field 1: negative entry -0.5",
        ),
        (
            "nan",
            "0.5,NaN\n0.5,0.5\n",
            false,
            "line 1, field 2: `NaN` is not a finite number",
        ),
        (
            "zero column",
            "0.5,0\n0.5,0\n",
            false,
            "column 2 (field 2 of lines 1-2): the distribution sums to 0",
        ),
        (
            // Issue 16: reported as "sums to zero" (1e308 + 1e308 = inf).
            "overflowing column",
            "0.5,1e308\n0.5,1e308\n",
            false,
            "column 2 (field 2 of lines 1-2): the entries sum to more than the largest number",
        ),
        (
            "overflowing row",
            "0.5,0.5\n1e308,1e308\n",
            true,
            "line 2: the entries sum to more than the largest number",
        ),
        (
            "zero row",
            "0.5,0.5\n0,0\n",
            true,
            "line 2: the distribution sums to 0",
        ),
        ("empty", "# nothing\n\n", false, "no data lines"),
        ("header only", "a,b\n", false, "no data lines"),
        (
            "label on some lines only",
            "0.5,0.5\nx,0.5\n",
            false,
            "line 2, field 1: `x` is not a number",
        ),
        (
            "text after the header",
            "a,b\n0.5,0.5\n0.5,abc\n",
            false,
            "line 3, field 2: `abc` is not a number",
        ),
    ];
    for (name, text, rows, expected) in cases {
        let extra: &[&str] = if rows { &["--rows"] } else { &[] };
        let (ok, _, stderr) = compress_file(&dir, name, text, "epca", "1", extra);
        assert!(!ok, "{name} should fail");
        assert!(stderr.contains(expected), "{name}: {stderr}");
        assert!(!stderr.contains("panicked"), "{name}: {stderr}");
    }
    let (ok, _, stderr) = compress(&[
        "--input",
        "/nonexistent/x.csv",
        "--method",
        "pca",
        "--bases",
        "1",
    ]);
    assert!(!ok && stderr.contains("cannot read"), "{stderr}");
    let (ok, _, stderr) = compress_file(&dir, "ok", "0.5,0.5\n0.5,0.5\n", "pca", "5", &[]);
    assert!(
        !ok && stderr.contains("5 bases requested but pca allows at most 2"),
        "{stderr}"
    );
}

#[test]
fn shard_writes_a_manifest_and_one_file_per_block_of_columns() {
    let dir = common::scratch("shard");
    let input = dir.join("blobs.csv");
    std::fs::write(&input, blob_csv()).unwrap();
    let out = dir.join("blobs.shards");
    let (input_s, out_s) = (input.to_str().unwrap(), out.to_str().unwrap());
    let args = [
        "shard",
        "--input",
        input_s,
        "--out",
        out_s,
        "--columns-per-file",
        "4",
    ];
    let stdout = common::succeeded(&common::beliefcomp(&args));
    assert!(
        stdout.contains("10 distributions over 12 states"),
        "{stdout}"
    );
    let manifest = std::fs::read_to_string(out.join("manifest.txt")).unwrap();
    assert!(
        manifest.contains("rows 12") && manifest.contains("columns 10"),
        "{manifest}"
    );
    // 10 columns, 4 per file: files 0, 1 and 2.
    for k in 0..3 {
        assert!(
            out.join(format!("columns-{k:06}.bin")).is_file(),
            "file {k}"
        );
    }
    assert!(!out.join("columns-000003.bin").exists());
    // Without a folder of shards, --distributed says what it reads.
    let (ok, _, stderr) = compress(&[
        "--distributed",
        "--input",
        input_s,
        "--method",
        "epca",
        "--bases",
        "2",
    ]);
    assert!(!ok);
    assert!(
        stderr.contains("beliefcomp shard") || stderr.contains("mpi feature"),
        "{stderr}"
    );
}

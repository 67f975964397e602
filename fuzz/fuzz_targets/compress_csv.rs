//! The CSV reader of `beliefcomp compress` (`crates/beliefcomp/src/table.rs`,
//! compiled here as it is) on arbitrary bytes; seeds: small belief tables
//! made at run time; dictionary `dict/csv.dict`. A table that reads has
//! finite non-negative entries, rectangular rows, and columns (and rows)
//! that either sum to a finite positive number or are refused.
#![no_main]

#[path = "../../crates/beliefcomp/src/table.rs"]
#[allow(dead_code)]
mod table;

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(t) = table::parse_table(text, "fuzz.csv") else {
        return;
    };
    let width = t.rows[0].len();
    for row in &t.rows {
        assert_eq!(row.len(), width, "ragged rows accepted");
        assert!(row.iter().all(|v| v.is_finite() && *v >= 0.0), "{row:?}");
    }
    for rows in [false, true] {
        if let Ok((data, dim)) = table::to_matrix(&t, rows, "fuzz.csv") {
            assert!(dim > 0 && data.len() % dim == 0);
            for column in data.chunks(dim) {
                let sum: f64 = column.iter().sum();
                assert!(sum.is_finite() && sum > 0.0, "sum {sum} accepted");
            }
        }
    }
});

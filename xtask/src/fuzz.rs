//! `cargo xtask fuzz [TARGET] [--time S] [--runs N]`: runs the cargo-fuzz targets of
//! `fuzz/` one at a time (nightly toolchain, `nice -n 15`, one libFuzzer
//! job), after making their seed corpora, and prints what each run did.
//!
//! Seeds are made at run time under `fuzz/seeds/` (ignored by git): the
//! `.pomdp` files of `../shared/data/pomdp` (when present) and `fixtures/`,
//! the same models gzip-compressed and saved as `.bcpomdp`, and small E-PCA
//! and PCA models fitted here, small CSV tables of distributions, and the
//! shared CARMEN maps at 1 m cells, plain and gzip-compressed. Each run's
//! libFuzzer log is kept in `fuzz/logs/<target>.log` and one line per run
//! is appended to `fuzz/logs/runs.csv`; a crash, hang or out-of-memory input is left in
//! `fuzz/artifacts/<target>/` and fails the command.

use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::{Context, Result, bail, ensure};
use epca::{Distributions, Epca, Gaussian, Pca};
use pomdp_model::{format, saved};
use scenarios::maps::{CellClass, OccupancyMap, ResampleParams, read_map, resample};

/// The fuzz targets, in the order they run.
pub const TARGETS: [&str; 6] = [
    "pomdp_text",
    "pomdp_gzip",
    "saved_model",
    "epca_model",
    "compress_csv",
    "carmen_map",
];

/// Seeds larger than this are left out (they would slow every execution).
const MAX_SEED_BYTES: u64 = 256 << 10;

/// libFuzzer's `-max_len` for `target`: the largest input it makes (longer
/// seeds are cut). Small enough that one execution costs well under a
/// millisecond, large enough for every construct of the format: a
/// `.pomdp` file or a saved model of a few dozen states (Tiger is 1 KiB,
/// its saved model 0.3 KiB), a CARMEN map of about 2,000 cells (or a gzip
/// stream inflating to a few MiB, past the target's 1 MiB cap), a table of
/// a few hundred numbers.
fn max_len(target: &str) -> usize {
    match target {
        "pomdp_text" | "pomdp_gzip" | "carmen_map" => 8 << 10,
        _ => 4 << 10,
    }
}

/// Options of `cargo xtask fuzz`.
#[derive(Debug, clap::Args)]
pub struct FuzzArgs {
    /// One target (default: all, one after the other).
    #[arg(value_parser = clap::builder::PossibleValuesParser::new(TARGETS))]
    target: Option<String>,
    /// Seconds per target (libFuzzer's -max_total_time).
    #[arg(long, default_value_t = 300)]
    time: u64,
    /// Stop each target after this many executions (libFuzzer's -runs),
    /// or at `--time`, whichever comes first.
    #[arg(long)]
    runs: Option<u64>,
}

/// Runs the chosen targets.
pub fn run(root: &Path, args: &FuzzArgs) -> Result<()> {
    ensure!(args.time > 0, "--time must be at least 1 second");
    ensure!(args.runs != Some(0), "--runs must be at least 1");
    let probe = Command::new("cargo")
        .args(["+nightly", "fuzz", "--version"])
        .output();
    if !probe.is_ok_and(|o| o.status.success()) {
        bail!(
            "cargo fuzz on the nightly toolchain is needed: `rustup toolchain install nightly` \
             and `cargo install cargo-fuzz`"
        );
    }
    let fuzz = root.join("fuzz");
    let targets: Vec<&str> = match &args.target {
        Some(t) => vec![t.as_str()],
        None => TARGETS.to_vec(),
    };
    let mut failed = Vec::new();
    for target in targets {
        let seeds = fuzz.join("seeds").join(target);
        let n = make_seeds(root, target, &seeds)?;
        match args.runs {
            Some(runs) => println!(
                "== fuzz {target}: {n} seeds, {runs} executions or {} s",
                args.time
            ),
            None => println!("== fuzz {target}: {n} seeds, {} s", args.time),
        }
        let stats = run_target(&fuzz, target, &seeds, args.time, args.runs)?;
        match stats.seconds {
            Some(s) => println!(
                "   {} executions in {s} s ({} per s), corpus {} inputs, peak RSS {} MB, {}",
                stats.executions,
                stats.executions / s.max(1),
                stats.corpus,
                stats.peak_rss_mb,
                if stats.ok { "no failure" } else { "FAILED" }
            ),
            None if stats.ok => println!(
                "   no final statistics in the log after {} executions, corpus {} inputs",
                stats.executions, stats.corpus
            ),
            None => println!(
                "   FAILED after {} executions (libFuzzer stopped at the failure), corpus {} inputs",
                stats.executions, stats.corpus
            ),
        }
        if !stats.ok {
            failed.push(target);
        }
    }
    ensure!(
        failed.is_empty(),
        "fuzz targets failed: {} (inputs in fuzz/artifacts/, logs in fuzz/logs/)",
        failed.join(", ")
    );
    Ok(())
}

/// What one libFuzzer run reported.
struct Stats {
    executions: u64,
    /// From libFuzzer's closing "Done N runs in S second(s)"; `None` when it
    /// stopped at a failure before the time was up.
    seconds: Option<u64>,
    corpus: u64,
    peak_rss_mb: u64,
    ok: bool,
}

/// Builds and runs `target` for `seconds` (or `runs` executions, if given
/// and reached first); parses the final statistics of its log.
fn run_target(
    fuzz: &Path,
    target: &str,
    seeds: &Path,
    seconds: u64,
    runs: Option<u64>,
) -> Result<Stats> {
    let corpus = fuzz.join("corpus").join(target);
    let artifacts = fuzz.join("artifacts").join(target);
    let logs = fuzz.join("logs");
    for dir in [&corpus, &artifacts, &logs] {
        fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    }
    let mut libfuzzer = vec![
        "-jobs=1".to_owned(),
        "-workers=1".to_owned(),
        format!("-max_total_time={seconds}"),
        "-timeout=10".to_owned(),
        "-rss_limit_mb=2048".to_owned(),
        format!("-max_len={}", max_len(target)),
        "-print_final_stats=1".to_owned(),
        format!("-artifact_prefix={}/", artifacts.display()),
    ];
    if let Some(runs) = runs {
        libfuzzer.push(format!("-runs={runs}"));
    }
    let dict = match target {
        "pomdp_text" => Some("pomdp.dict"),
        "compress_csv" => Some("csv.dict"),
        "carmen_map" => Some("carmen.dict"),
        _ => None,
    };
    if let Some(dict) = dict {
        libfuzzer.push(format!("-dict={}", fuzz.join("dict").join(dict).display()));
    }
    // Built first at normal priority (a niced build of faer's kernels took
    // over 40 minutes on the shared machine); only the fuzzing is niced.
    let built = Command::new("cargo")
        .args(["+nightly", "fuzz", "build", "--sanitizer", "none"])
        .arg("--fuzz-dir")
        .arg(fuzz)
        .arg(target)
        .status()
        .context("cannot run cargo fuzz build")?;
    ensure!(built.success(), "cargo fuzz build {target} failed");
    // libFuzzer writes the job's output to fuzz-0.log in the working folder:
    // one folder per target, so that runs of two targets at once keep
    // their logs apart.
    let job_dir = logs.join(format!("job-{target}"));
    fs::create_dir_all(&job_dir).with_context(|| format!("cannot create {}", job_dir.display()))?;
    let status = Command::new("nice")
        .args([
            "-n",
            "15",
            "cargo",
            "+nightly",
            "fuzz",
            "run",
            "--sanitizer",
            "none",
        ])
        .arg("--fuzz-dir")
        .arg(fuzz)
        .arg(target)
        .arg(&corpus)
        .arg(seeds)
        .arg("--")
        .args(&libfuzzer)
        .current_dir(&job_dir)
        .status()
        .context("cannot run cargo fuzz")?;
    let job_log = job_dir.join("fuzz-0.log");
    let log_path = logs.join(format!("{target}.log"));
    fs::rename(&job_log, &log_path).with_context(|| {
        format!(
            "no libFuzzer log {} (did the build fail?)",
            job_log.display()
        )
    })?;
    let log = fs::read_to_string(&log_path)?;
    let stat = |name: &str| {
        log.lines()
            .filter_map(|l| l.strip_prefix(&format!("stat::{name}:")))
            .filter_map(|v| v.trim().parse::<u64>().ok())
            .next_back()
            .unwrap_or(0)
    };
    let failures = fs::read_dir(&artifacts)?.filter_map(|e| e.ok()).count();
    let stats = Stats {
        executions: stat("number_of_executed_units"),
        seconds: log
            .lines()
            .filter_map(|l| l.strip_prefix("Done "))
            .filter_map(|l| l.split(" in ").nth(1))
            .filter_map(|l| l.split_whitespace().next()?.parse().ok())
            .next_back(),
        corpus: fs::read_dir(&corpus)?.count() as u64,
        peak_rss_mb: stat("peak_rss_mb"),
        ok: status.success() && failures == 0,
    };
    let csv = logs.join("runs.csv");
    let mut line = String::new();
    if !csv.exists() {
        line.push_str("target,seconds,executions,corpus,peak_rss_mb,failures\n");
    }
    // An empty seconds field: stopped at a failure.
    let secs = stats.seconds.map(|s| s.to_string()).unwrap_or_default();
    line.push_str(&format!(
        "{target},{secs},{},{},{},{failures}\n",
        stats.executions, stats.corpus, stats.peak_rss_mb
    ));
    use std::io::Write;
    fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(&csv)?
        .write_all(line.as_bytes())?;
    Ok(stats)
}

/// Fills `dir` with the seeds of `target`; returns how many.
fn make_seeds(root: &Path, target: &str, dir: &Path) -> Result<usize> {
    if dir.exists() {
        fs::remove_dir_all(dir)?;
    }
    fs::create_dir_all(dir)?;
    match target {
        "epca_model" => return epca_seeds(dir),
        "compress_csv" => return csv_seeds(dir),
        "carmen_map" => return map_seeds(root, dir),
        _ => {}
    }
    let mut n = 0;
    for path in pomdp_sources(root)? {
        let name = path.file_name().unwrap_or_default().to_string_lossy();
        let stem = name.trim_end_matches(".gz");
        match target {
            "pomdp_text" => {
                fs::copy(&path, dir.join(stem))?;
            }
            _ => {
                let Ok(model) = format::read_pomdp_file(&path) else {
                    continue;
                };
                if target == "pomdp_gzip" {
                    format::write_pomdp_file(&model, dir.join(format!("{stem}.gz")))?;
                } else {
                    saved::save(&model, dir.join(format!("{stem}.bcpomdp")))?;
                }
            }
        }
        n += 1;
    }
    Ok(n)
}

/// The uncompressed `.pomdp` files of `fixtures/` and of the shared data
/// folder (when present), up to [`MAX_SEED_BYTES`] each.
fn pomdp_sources(root: &Path) -> Result<Vec<PathBuf>> {
    let mut files = Vec::new();
    for dir in [root.join("fixtures"), root.join("../shared/data/pomdp")] {
        let Ok(entries) = fs::read_dir(&dir) else {
            println!("   (no seeds from {}: not found)", dir.display());
            continue;
        };
        for entry in entries.filter_map(|e| e.ok()) {
            let path = entry.path();
            let name = path.to_string_lossy().to_ascii_lowercase();
            let small = entry.metadata().is_ok_and(|m| m.len() <= MAX_SEED_BYTES);
            if name.ends_with(".pomdp") && small {
                files.push(path);
            }
        }
    }
    files.sort();
    Ok(files)
}

/// Small E-PCA (exponential, normalised, Gaussian) and PCA models of
/// distributions made here.
fn epca_seeds(dir: &Path) -> Result<usize> {
    let (d, n) = (6, 9);
    let values: Vec<f64> = (0..d * n)
        .map(|i| 1.0 + ((i * 7919) % 13) as f64)
        .collect::<Vec<_>>()
        .chunks(d)
        .flat_map(|c| {
            let s: f64 = c.iter().sum();
            c.iter().map(move |v| v / s).collect::<Vec<_>>()
        })
        .collect();
    let data = Distributions::new(&values, d)?;
    let save = |name: &str, write: &dyn Fn(&mut Vec<u8>) -> Result<()>| -> Result<()> {
        let mut bytes = Vec::new();
        write(&mut bytes)?;
        fs::write(dir.join(name), bytes)?;
        Ok(())
    };
    let exp = Epca::params(2).max_iterations(5).fit(data)?;
    save("exponential.model", &|b| Ok(exp.save(b)?))?;
    let norm = Epca::normalized(2).max_iterations(5).fit(data)?;
    save("normalized.model", &|b| Ok(norm.save(b)?))?;
    let gauss = Epca::with_family::<Gaussian>(2)
        .max_iterations(5)
        .fit(data)?;
    save("gaussian.model", &|b| Ok(gauss.save(b)?))?;
    let pca = Pca::params(2).fit(data)?;
    save("pca.model", &|b| Ok(pca.save(b)?))?;
    Ok(4)
}

/// Small tables of distributions in the layouts `compress` recognises: one
/// per column, with a header and labels, one per row, with comments and a
/// byte-order mark.
fn csv_seeds(dir: &Path) -> Result<usize> {
    let seeds = [
        ("columns.csv", "0.5,0.25,1\n0.5,0.75,0\n"),
        (
            "labelled.csv",
            "state,b0,b1\ns0,0.1,0.3\ns1,0.2,0.3\ns2,0.7,0.4\n",
        ),
        ("rows.csv", "# one per row\n0.2,0.8\n\n1e-300,1\n"),
        ("bom.csv", "\u{feff}1,2,3\n4,5,6\n"),
    ];
    for (name, text) in seeds {
        fs::write(dir.join(name), text)?;
    }
    Ok(seeds.len())
}

/// The shared CARMEN maps resampled to 1 m cells (Wean Hall: 47 × 17)
/// and written back as CARMEN files, plain and gzip-compressed, when they
/// fit the target's `-max_len`; and a small text map.
fn map_seeds(root: &Path, dir: &Path) -> Result<usize> {
    use std::io::Write;
    let mut n = 0;
    let shared = root.join("../shared/data/maps");
    match fs::read_dir(&shared) {
        Ok(entries) => {
            let mut paths: Vec<PathBuf> = entries
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.extension().is_some_and(|e| e == "map"))
                .collect();
            paths.sort();
            for path in paths {
                let map = read_map(&path)?;
                let Ok(coarse) = resample(&map, &ResampleParams::new(1.0)) else {
                    continue;
                };
                let plain = carmen_bytes(&coarse);
                if plain.len() > max_len("carmen_map") {
                    continue;
                }
                let mut gz = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::best());
                gz.write_all(&plain)?;
                let name = path.file_name().unwrap_or_default().to_string_lossy();
                fs::write(dir.join(format!("{name}.gz")), gz.finish()?)?;
                fs::write(dir.join(&*name), plain)?;
                n += 2;
            }
        }
        Err(_) => println!("   (no seeds from {}: not found)", shared.display()),
    }
    fs::write(
        dir.join("small-text.map"),
        "beliefcomp-map 1\nresolution 0.5\nsize 4 3\nplace start 0.5 0.5\n\
         place goal 1.5 1.0 1.57\ngrid\n####\n#..?\n####\n",
    )?;
    Ok(n + 1)
}

/// `map` as a CARMEN v020 file (`crates/scenarios/src/maps/carmen.rs`): the
/// label, a GRIDMAP chunk (cells column by column, unknown as -1) and a
/// PLACES chunk of its places as poses (type 1).
fn carmen_bytes(map: &OccupancyMap) -> Vec<u8> {
    fn chunk(out: &mut Vec<u8>, kind: u8, description: &str, data: &[u8]) {
        out.push(kind);
        let size = i32::try_from(10 + data.len()).expect("a seed map is small");
        out.extend_from_slice(&size.to_le_bytes());
        out.extend_from_slice(format!("{description:<10}").as_bytes());
        out.extend_from_slice(data);
    }
    let as_i32 = |v: usize| i32::try_from(v).expect("a seed map is small");
    let mut grid = Vec::new();
    grid.extend_from_slice(&as_i32(map.width()).to_le_bytes());
    grid.extend_from_slice(&as_i32(map.height()).to_le_bytes());
    grid.extend_from_slice(&(map.resolution() as f32).to_le_bytes());
    for x in 0..map.width() {
        for y in 0..map.height() {
            let v = match map.class(x as i64, y as i64) {
                CellClass::Unknown => -1.0,
                _ => map.occupancy(x as i64, y as i64).unwrap_or(-1.0),
            };
            grid.extend_from_slice(&v.to_le_bytes());
        }
    }
    let mut places = as_i32(map.places().len()).to_le_bytes().to_vec();
    for p in map.places() {
        places.extend_from_slice(&1i32.to_le_bytes());
        let mut name = [0u8; 20];
        let bytes = p.name.as_bytes();
        let len = bytes.len().min(19);
        name[..len].copy_from_slice(&bytes[..len]);
        places.extend_from_slice(&name);
        for v in [p.x, p.y, 0.0] {
            places.extend_from_slice(&(v as f32).to_le_bytes());
        }
    }
    let mut out = b"CARMENMAPFILEv020".to_vec();
    chunk(&mut out, 1, "GRIDMAP", &grid);
    chunk(&mut out, 4, "PLACES", &places);
    out
}

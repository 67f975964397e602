//! Cassandra's `.pomdp` text format, read and written.
//!
//! The reader accepts the full grammar of pomdp-solve's parser: `discount:`,
//! `values: reward|cost`, `states:`/`actions:`/`observations:` as a count or
//! as names, `start:` as a vector, `uniform`, a state name, `start include:`
//! or `start exclude:`; `T:`, `O:` and `R:` statements in their single-entry,
//! row and matrix forms with `*` wildcards, `uniform`, `identity` (T only)
//! and `reset` (T rows only); `#` comments; numbers in any float syntax
//! (`1`, `0.5`, `5.`, `.5`, `1e-3`). Conventions:
//!
//! - Later statements override earlier ones; for rewards the **last** statement
//!   matching (a, s, s', o) decides, wildcards included.
//! - Rewards r(a, s, s', o) are reduced to R(s,a) = Σ_{s'} T(s'|s,a) Σ_o O(o|s',a) r
//!   (the expectation the filter and planners use, eq. 31-32).
//! - `values: cost` negates every R number, so the model always holds rewards
//!   to maximise.
//! - A file without `observations:` is an MDP: it gets a single observation,
//!   received with certainty, and the `R: <action>` |S| × |S| matrix form.
//! - Every T and O row must sum to 1 within [`crate::DEFAULT_TOLERANCE`]; the
//!   error points at the statement that last wrote the row.
//!
//! Input may be gzip-compressed (detected from its first bytes). Parsing
//! streams: memory holds the model being built, never the text or a token
//! list, and wildcards are stored per row, never as dense tables.
//!
//! Memory is bounded by [`ReadLimits`] (the `_with` readers; 4 GiB by
//! default): the declared sizes are checked before anything is allocated,
//! each T/O statement's expansion right after it is read, `R:` matrices
//! before their values are read, and names and numbers are at most 64 KiB.
//! A refusal is a [`ModelError::Parse`] at the statement responsible saying
//! how much memory it would need.

mod lexer;
mod parser;
mod rewards;
mod rows;
mod writer;

use std::io::{BufRead, BufReader, Read, Write};
use std::path::Path;

use crate::io::{atomic_write, open, wants_gzip};
use crate::{ModelError, Pomdp, ReadLimits};

/// The gzip magic bytes.
const GZIP_MAGIC: [u8; 2] = [0x1f, 0x8b];

/// Reads a `.pomdp` model (plain or gzip-compressed) from `reader`; `file`
/// names the input in error messages. Memory is capped by the default
/// [`ReadLimits`].
///
/// # Errors
/// [`ModelError::Parse`] with the line, column and what was expected; the validation errors of
/// [`crate::PomdpBuilder::build`]; [`ModelError::Io`] from the reader.
pub fn read_pomdp<R: Read>(reader: R, file: &str) -> Result<Pomdp, ModelError> {
    read_pomdp_with(reader, file, &ReadLimits::default())
}

/// [`read_pomdp`] with the caller's memory cap: a file whose model would
/// need more is refused at the statement responsible, before the memory is
/// allocated, with a message saying how much it would need.
///
/// # Errors
/// As [`read_pomdp`], and a model larger than `limits` allow.
pub fn read_pomdp_with<R: Read>(
    reader: R,
    file: &str,
    limits: &ReadLimits,
) -> Result<Pomdp, ModelError> {
    let mut buffered = BufReader::with_capacity(1 << 16, reader);
    let head = buffered.fill_buf().map_err(|source| ModelError::Io {
        path: file.to_owned(),
        source,
    })?;
    if head.starts_with(&GZIP_MAGIC) {
        let decoder = flate2::bufread::MultiGzDecoder::new(buffered);
        parser::parse(BufReader::with_capacity(1 << 16, decoder), file, limits)
    } else {
        parser::parse(buffered, file, limits)
    }
}

/// Reads a `.pomdp` model from text (errors name the input `<input>`).
///
/// # Errors
/// As [`read_pomdp`].
pub fn read_pomdp_str(text: &str) -> Result<Pomdp, ModelError> {
    parser::parse(text.as_bytes(), "<input>", &ReadLimits::default())
}

/// Reads a `.pomdp` or `.pomdp.gz` file.
///
/// # Errors
/// As [`read_pomdp`], and opening the file ([`ModelError::Io`] with the path).
pub fn read_pomdp_file(path: impl AsRef<Path>) -> Result<Pomdp, ModelError> {
    read_pomdp_file_with(path, &ReadLimits::default())
}

/// [`read_pomdp_file`] with the caller's memory cap (see [`read_pomdp_with`]).
///
/// # Errors
/// As [`read_pomdp_with`], and opening the file.
pub fn read_pomdp_file_with(
    path: impl AsRef<Path>,
    limits: &ReadLimits,
) -> Result<Pomdp, ModelError> {
    let path = path.as_ref();
    read_pomdp_with(open(path)?, &path.display().to_string(), limits)
}

/// Writes `model` as `.pomdp` text that [`read_pomdp`] reads back to an
/// identical model.
///
/// Fails when a name cannot be written in the format (it must start with a
/// letter, use only letters, digits, `-` and `_`, and not be a reserved
/// word) or appears twice in one space.
///
/// # Errors
/// [`ModelError::UnwritableName`] for a name the grammar cannot spell,
/// [`ModelError::DuplicateName`] for a name given twice in one space,
/// [`ModelError::Io`] from the writer.
pub fn write_pomdp<W: Write>(model: &Pomdp, out: W) -> Result<(), ModelError> {
    let mut out = std::io::BufWriter::new(out);
    writer::write(model, &mut out, "<output>")
}

/// The `.pomdp` text of `model`.
///
/// # Panics
/// Never in practice: the writer writes only ASCII and the model's names,
/// which are valid UTF-8.
///
/// # Errors
/// [`ModelError::UnwritableName`] or [`ModelError::DuplicateName`] for a
/// model the grammar cannot express.
pub fn to_pomdp_string(model: &Pomdp) -> Result<String, ModelError> {
    let mut bytes = Vec::new();
    writer::write(model, &mut bytes, "<output>")?;
    Ok(String::from_utf8(bytes).expect("the writer only writes ASCII and the model's names"))
}

/// Writes `model` to `path` atomically (a temporary file, then a rename),
/// gzip-compressed when the path ends in `.gz`.
///
/// # Errors
/// As [`write_pomdp`], and creating, writing or renaming the file ([`ModelError::Io`] with the
/// path).
pub fn write_pomdp_file(model: &Pomdp, path: impl AsRef<Path>) -> Result<(), ModelError> {
    let path = path.as_ref();
    let name = path.display().to_string();
    atomic_write(path, |file| {
        if wants_gzip(path) {
            let mut gz = flate2::write::GzEncoder::new(
                std::io::BufWriter::new(file),
                flate2::Compression::default(),
            );
            writer::write(model, &mut gz, &name)?;
            gz.finish()
                .and_then(|mut w| w.flush())
                .map_err(|source| ModelError::Io {
                    path: name.clone(),
                    source,
                })
        } else {
            writer::write(model, &mut std::io::BufWriter::new(file), &name)
        }
    })
}

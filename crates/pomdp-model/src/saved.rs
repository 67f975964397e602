//! Saved models: a compact binary form of a validated [`Pomdp`] (bincode 2)
//! behind a magic header and a format version.
//!
//! Layout: [`MAGIC`] (8 bytes), [`FORMAT_VERSION`] (u32, little-endian), the
//! payload length (u64, little-endian), then the bincode payload. Loading
//! checks all three and validates the model again, exactly as a model built
//! in memory, so a truncated, foreign or tampered file is an error.

use std::io::Read;
use std::path::Path;

use crate::io::{atomic_write, io_error, open};
use crate::model::PomdpData;
use crate::{DEFAULT_TOLERANCE, ModelError, Pomdp};

/// The first bytes of every saved model.
pub const MAGIC: [u8; 8] = *b"BCPOMDP\0";

/// The version of the payload layout written by this crate.
pub const FORMAT_VERSION: u32 = 1;

/// The file extension used for saved models (without the dot).
pub const EXTENSION: &str = "bcpomdp";

const HEADER_LEN: usize = 8 + 4 + 8;

/// Whether `bytes` start like a saved model.
pub fn is_saved_model(bytes: &[u8]) -> bool {
    bytes.starts_with(&MAGIC)
}

/// The saved-model bytes of `model`.
pub fn to_bytes(model: &Pomdp) -> Vec<u8> {
    let payload = bincode::serde::encode_to_vec(&model.data, bincode::config::standard())
        .expect("a model always encodes: it holds only numbers, strings and vectors");
    let mut bytes = Vec::with_capacity(HEADER_LEN + payload.len());
    bytes.extend_from_slice(&MAGIC);
    bytes.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
    bytes.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    bytes.extend_from_slice(&payload);
    bytes
}

/// Reads a model from saved-model bytes; `file` names them in errors.
pub fn from_bytes(bytes: &[u8], file: &str) -> Result<Pomdp, ModelError> {
    let fail = |message: String| ModelError::SavedModel {
        file: file.to_owned(),
        message,
    };
    if !is_saved_model(bytes) {
        return Err(fail(
            "not a saved model (the file does not start with the BCPOMDP header)".into(),
        ));
    }
    if bytes.len() < HEADER_LEN {
        return Err(fail(format!(
            "truncated: {} bytes, shorter than the header",
            bytes.len()
        )));
    }
    let version = u32::from_le_bytes(bytes[8..12].try_into().expect("4 bytes"));
    if version != FORMAT_VERSION {
        return Err(fail(format!(
            "format version {version}, but this program reads version {FORMAT_VERSION}"
        )));
    }
    let declared = u64::from_le_bytes(bytes[12..20].try_into().expect("8 bytes"));
    let payload = &bytes[HEADER_LEN..];
    if payload.len() as u64 != declared {
        return Err(fail(format!(
            "{}: the header announces {declared} bytes of model, the file holds {}",
            if (payload.len() as u64) < declared {
                "truncated"
            } else {
                "trailing data"
            },
            payload.len()
        )));
    }
    let (data, used): (PomdpData, usize) =
        bincode::serde::decode_from_slice(payload, bincode::config::standard())
            .map_err(|e| fail(format!("corrupt model data: {e}")))?;
    if used != payload.len() {
        return Err(fail(format!(
            "{} bytes left over after the model",
            payload.len() - used
        )));
    }
    Pomdp::from_data(data, DEFAULT_TOLERANCE).map_err(|e| fail(format!("invalid model: {e}")))
}

/// Saves `model` to `path` atomically (temporary file, then rename).
pub fn save(model: &Pomdp, path: impl AsRef<Path>) -> Result<(), ModelError> {
    let path = path.as_ref();
    let bytes = to_bytes(model);
    atomic_write(path, |mut file| {
        std::io::Write::write_all(&mut file, &bytes).map_err(|source| io_error(path, source))
    })
}

/// Loads a saved model from `path`.
pub fn load(path: impl AsRef<Path>) -> Result<Pomdp, ModelError> {
    let path = path.as_ref();
    let mut bytes = Vec::new();
    open(path)?
        .read_to_end(&mut bytes)
        .map_err(|source| io_error(path, source))?;
    from_bytes(&bytes, &path.display().to_string())
}

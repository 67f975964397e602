//! Saved models: a compact binary form of a validated [`Pomdp`] (bincode 2)
//! behind a magic header and a format version.
//!
//! Layout: [`MAGIC`] (8 bytes), [`FORMAT_VERSION`] (u32, little-endian), the
//! payload length (u64, little-endian), then the bincode payload. Loading
//! checks all three and validates the model again, exactly as a model built
//! in memory, so a truncated, foreign or tampered file is an error.
//!
//! Memory is bounded twice: the bincode decoder runs with a size limit of
//! eight bytes per payload byte (rounded up to a power of four, and never
//! above [`ReadLimits::max_bytes`]), so a damaged length cannot make it
//! allocate more than a small multiple of the file; and the decoded sizes
//! are checked against [`ReadLimits`] ([`crate::declared_bytes`] plus the
//! non-zeros) before the model's derived tables are built.

use std::io::Read;
use std::path::Path;

use bincode::error::DecodeError;

use crate::io::{atomic_write, io_error, open};
use crate::limits::{NONZERO_BYTES, OBSERVATION_NONZERO_BYTES, declared_bytes, human_bytes};
use crate::model::PomdpData;
use crate::{DEFAULT_TOLERANCE, ModelError, Pomdp, ReadLimits};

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
///
/// # Panics
/// Never in practice: encoding fails only for types a model does not hold (it holds numbers,
/// strings and vectors).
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
/// Memory is capped by the default [`ReadLimits`].
///
/// # Errors
/// [`ModelError::SavedModel`] for bytes without the header, of another format version,
/// truncated or damaged; the validation errors of [`crate::PomdpBuilder::build`].
pub fn from_bytes(bytes: &[u8], file: &str) -> Result<Pomdp, ModelError> {
    from_bytes_with(bytes, file, &ReadLimits::default())
}

/// [`from_bytes`] with the caller's memory cap.
///
/// # Errors
/// As [`from_bytes`], and a model larger than `limits` allow.
///
/// # Panics
/// Never: the header's fixed-width fields are read only after its length is
/// checked.
pub fn from_bytes_with(bytes: &[u8], file: &str, limits: &ReadLimits) -> Result<Pomdp, ModelError> {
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
    let claim = (payload.len() as u64)
        .saturating_mul(CLAIM_PER_BYTE)
        .min(limits.max_bytes());
    let (data, used) = decode_bounded(payload, claim).map_err(|e| match e {
        DecodeError::LimitExceeded => ModelError::ExceedsReadLimits {
            file: file.to_owned(),
            message: format!(
                "the model data asks for more memory than a {}-byte payload can hold \
                 (at most {} here): a length inside it is damaged, or the model passes \
                 the reader's limit of {}",
                payload.len(),
                human_bytes(u128::from(claim)),
                human_bytes(u128::from(limits.max_bytes()))
            ),
        },
        e => fail(format!("corrupt model data: {e}")),
    })?;
    if used != payload.len() {
        return Err(fail(format!(
            "{} bytes left over after the model",
            payload.len() - used
        )));
    }
    check_sizes(&data, limits).map_err(|message| ModelError::ExceedsReadLimits {
        file: file.to_owned(),
        message,
    })?;
    Pomdp::from_data(data, DEFAULT_TOLERANCE).map_err(|e| fail(format!("invalid model: {e}")))
}

/// Bytes of memory the decoder may claim per payload byte: a varint length
/// or index (one byte or more) decodes to eight bytes, and nothing in the
/// payload decodes to more per byte.
const CLAIM_PER_BYTE: u64 = 8;

/// Decodes the payload with bincode's size limit at the first power of four
/// not below `claim` (bincode takes the limit as a constant, hence the
/// ladder), so that no length inside the payload can make it allocate more.
fn decode_bounded(payload: &[u8], claim: u64) -> Result<(PomdpData, usize), DecodeError> {
    macro_rules! first_limit_above {
        ($($limit:literal)+) => {
            $(if claim <= $limit {
                return bincode::serde::decode_from_slice(
                    payload,
                    bincode::config::standard().with_limit::<$limit>(),
                );
            })+
        };
    }
    first_limit_above!(
        0x1000 0x4000 0x10000 0x40000 0x100000 0x400000 0x1000000 0x4000000
        0x10000000 0x40000000 0x100000000 0x400000000 0x1000000000 0x4000000000
        0x10000000000 0x40000000000 0x100000000000
    );
    Err(DecodeError::LimitExceeded)
}

/// Refuses decoded sizes whose model would pass `limits` once its derived
/// tables (reset flags, the transposed O) are built.
fn check_sizes(data: &PomdpData, limits: &ReadLimits) -> Result<(), String> {
    let (ns, na, nz) = (
        data.states.len(),
        data.actions.len(),
        data.observations.len(),
    );
    let nnz = |mats: &[crate::CsrMatrix]| mats.iter().map(|m| m.nnz() as u128).sum::<u128>();
    let needed = declared_bytes(ns, na, nz)
        + nnz(&data.transitions) * u128::from(NONZERO_BYTES)
        + nnz(&data.observation_model) * u128::from(OBSERVATION_NONZERO_BYTES);
    limits.check(needed, || {
        format!("a model of {ns} states x {na} actions x {nz} observations")
    })
}

/// Saves `model` to `path` atomically (temporary file, then rename).
///
/// # Errors
/// Creating, writing or renaming the file ([`ModelError::Io`] with the path).
pub fn save(model: &Pomdp, path: impl AsRef<Path>) -> Result<(), ModelError> {
    let path = path.as_ref();
    let bytes = to_bytes(model);
    atomic_write(path, |mut file| {
        std::io::Write::write_all(&mut file, &bytes).map_err(|source| io_error(path, source))
    })
}

/// Loads a saved model from `path`, within the default [`ReadLimits`].
///
/// # Errors
/// As [`from_bytes`], and reading the file ([`ModelError::Io`] with the path).
pub fn load(path: impl AsRef<Path>) -> Result<Pomdp, ModelError> {
    load_with(path, &ReadLimits::default())
}

/// [`load`] with the caller's memory cap; a file longer than the cap is
/// refused without reading it whole.
///
/// # Errors
/// As [`from_bytes_with`], and reading the file.
pub fn load_with(path: impl AsRef<Path>, limits: &ReadLimits) -> Result<Pomdp, ModelError> {
    let path = path.as_ref();
    let name = path.display().to_string();
    let mut bytes = Vec::new();
    open(path)?
        .take(limits.max_bytes().saturating_add(1))
        .read_to_end(&mut bytes)
        .map_err(|source| io_error(path, source))?;
    if bytes.len() as u64 > limits.max_bytes() {
        return Err(ModelError::ExceedsReadLimits {
            file: name,
            message: format!(
                "the file is longer than the reader's limit of {}",
                human_bytes(u128::from(limits.max_bytes()))
            ),
        });
    }
    from_bytes_with(&bytes, &name, limits)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{CsrMatrix, Space};

    /// The payload of a model whose observation count is `nz`, with every
    /// next state emitting observation 0.
    fn with_observations(nz: usize) -> Vec<u8> {
        let obs = CsrMatrix::from_triplets(1, nz, [(0, 0, 1.0)]).unwrap();
        let data = PomdpData {
            states: Space::numbered(1),
            actions: Space::numbered(1),
            observations: Space::numbered(nz),
            discount: 0.9,
            transitions: vec![CsrMatrix::identity(1)],
            observation_model: vec![obs],
            rewards: vec![0.0],
            initial_belief: vec![1.0],
        };
        let payload = bincode::serde::encode_to_vec(&data, bincode::config::standard()).unwrap();
        let mut bytes = MAGIC.to_vec();
        bytes.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
        bytes.extend_from_slice(&(payload.len() as u64).to_le_bytes());
        bytes.extend_from_slice(&payload);
        bytes
    }

    #[test]
    fn a_small_file_declaring_4e9_observations_is_refused_before_the_transpose() {
        // Building O transposed would allocate 4e9 row pointers (32 GB).
        let bytes = with_observations(4_000_000_000);
        assert!(bytes.len() < 100);
        match from_bytes(&bytes, "m.bcpomdp") {
            Err(ModelError::ExceedsReadLimits { message, .. }) => {
                assert!(message.contains("4000000000 observations"), "{message}");
                assert!(message.contains("would need about 29.8 GiB"), "{message}");
            }
            other => panic!("expected a too-large error, got {other:?}"),
        }
        assert_eq!(
            from_bytes(&with_observations(3), "m.bcpomdp")
                .unwrap()
                .n_observations(),
            3
        );
    }

    #[test]
    fn the_decoder_limit_follows_the_payload_length() {
        let payload = [0u8; 10];
        // A claim above the largest rung is refused without decoding.
        assert!(matches!(
            decode_bounded(&payload, u64::MAX),
            Err(DecodeError::LimitExceeded)
        ));
    }
}

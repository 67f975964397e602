//! Model files: an 8-byte magic, a format version, the model kind, then the
//! bincode 2 (serde) body. Anything else — a truncated file, another
//! format, another kind of model — is an error.
//!
//! Memory is bounded: the body is decoded with bincode's size limit at
//! [`MAX_MODEL_BYTES`] (the decoder counts the memory every value it decodes
//! takes and stops past the limit), and vectors grow only as their elements
//! are actually read, so a damaged length costs at most the bytes the file
//! really holds. The loaders then check the decoded sizes against each other.

use std::io::{Read, Write};
use std::path::Path;

use serde::Serialize;
use serde::de::DeserializeOwned;

use crate::EpcaError;

/// First bytes of every model file.
pub const MAGIC: &[u8; 8] = b"EPCAMODL";
/// Version of the layout after the magic.
pub const FORMAT_VERSION: u32 = 1;

/// The most memory a model body may decode to: 2 GiB (a model of 20,000
/// states, 20 bases and 10⁵ training beliefs takes about 20 MB).
pub(crate) const MAX_MODEL_BYTES: usize = 2 << 30;

pub(crate) fn write_model<T: Serialize>(
    mut w: impl Write,
    kind: &str,
    body: &T,
) -> Result<(), EpcaError> {
    w.write_all(MAGIC)?;
    w.write_all(&FORMAT_VERSION.to_le_bytes())?;
    let k = kind.as_bytes();
    w.write_all(&[k.len() as u8])?;
    w.write_all(k)?;
    bincode::serde::encode_into_std_write(body, &mut w, bincode::config::standard())
        .map_err(|e| EpcaError::Format(format!("encoding failed: {e}")))?;
    w.flush()?;
    Ok(())
}

fn read_exact(r: &mut impl Read, buf: &mut [u8], what: &str) -> Result<(), EpcaError> {
    r.read_exact(buf).map_err(|e| match e.kind() {
        std::io::ErrorKind::UnexpectedEof => {
            EpcaError::Format(format!("the file ends inside the {what}"))
        }
        _ => EpcaError::Io(e),
    })
}

pub(crate) fn read_model<T: DeserializeOwned>(
    mut r: impl Read,
    kind: &str,
) -> Result<T, EpcaError> {
    let mut magic = [0u8; 8];
    read_exact(&mut r, &mut magic, "header")?;
    if &magic != MAGIC {
        return Err(EpcaError::Format(
            "it does not start with the epca magic bytes".into(),
        ));
    }
    let mut version = [0u8; 4];
    read_exact(&mut r, &mut version, "header")?;
    let version = u32::from_le_bytes(version);
    if version != FORMAT_VERSION {
        return Err(EpcaError::Format(format!(
            "format version {version}, but this build reads version {FORMAT_VERSION}"
        )));
    }
    let mut len = [0u8; 1];
    read_exact(&mut r, &mut len, "header")?;
    let mut found = vec![0u8; len[0] as usize];
    read_exact(&mut r, &mut found, "header")?;
    if found != kind.as_bytes() {
        return Err(EpcaError::Format(format!(
            "it holds a `{}` model, not a `{kind}` model",
            String::from_utf8_lossy(&found)
        )));
    }
    let config = bincode::config::standard().with_limit::<MAX_MODEL_BYTES>();
    bincode::serde::decode_from_std_read(&mut r, config).map_err(|e| match e {
        bincode::error::DecodeError::LimitExceeded => EpcaError::Format(format!(
            "the body would decode to more than {} GiB, the limit for a model file",
            MAX_MODEL_BYTES >> 30
        )),
        e => EpcaError::Format(format!("the body is truncated or corrupted ({e})")),
    })
}

/// Writes through a temporary file in the same directory (`tempfile`),
/// syncs it and renames it over `path` (`NamedTempFile::persist`), so a
/// crash never leaves a half-written model; on failure the temporary file
/// is removed. I/O errors name the file.
pub(crate) fn save_file(
    path: &Path,
    write: impl FnOnce(&mut std::io::BufWriter<tempfile::NamedTempFile>) -> Result<(), EpcaError>,
) -> Result<(), EpcaError> {
    let named = |e: std::io::Error| {
        EpcaError::Io(std::io::Error::new(
            e.kind(),
            format!("{}: {e}", path.display()),
        ))
    };
    let parent = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let mut builder = tempfile::Builder::new();
    let prefix = format!(".{name}.");
    builder.prefix(&prefix).suffix(".tmp");
    // tempfile creates 0600 files; a model is an ordinary file (0666 less
    // the umask, as `File::create` gives).
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        builder.permissions(std::fs::Permissions::from_mode(0o666));
    }
    let tmp = builder.tempfile_in(parent).map_err(named)?;
    let mut w = std::io::BufWriter::new(tmp);
    write(&mut w)?;
    let tmp = w.into_inner().map_err(|e| named(e.into_error()))?;
    tmp.as_file().sync_all().map_err(named)?;
    tmp.persist(path).map_err(|e| named(e.error))?;
    Ok(())
}

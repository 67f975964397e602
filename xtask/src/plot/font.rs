//! The TrueType font plotters needs to rasterise text: plotters is built with
//! `ab_glyph` (no system font lookup), so the font is registered once per
//! process as the `sans-serif` family.
//!
//! The font ships with the project: DejaVu Sans 2.37 (`xtask/assets/fonts/`,
//! its licence beside it) is compiled into the binary, so figures need no
//! system font. The environment variable [`FONT_ENV`] names another `.ttf`
//! to use instead; when it is set, that file must load (no silent fallback).

use anyhow::{Result, anyhow};
use plotters::style::FontStyle;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// Environment variable naming a TrueType font to use instead of the
/// bundled DejaVu Sans.
pub(super) const FONT_ENV: &str = "BELIEFCOMP_PLOT_FONT";

/// The family name the renderer asks plotters for.
pub(super) const FAMILY: &str = "sans-serif";

/// DejaVu Sans 2.37 (Bitstream Vera licence, `xtask/assets/fonts/LICENSE`).
const BUNDLED: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");

/// Where the font comes from.
#[derive(Debug, Clone, PartialEq, Eq)]
enum Source {
    /// The font compiled into the binary.
    Bundled,
    /// A file named by [`FONT_ENV`].
    File(PathBuf),
}

impl Source {
    /// `$BELIEFCOMP_PLOT_FONT` when set (and not empty), else the bundled font.
    fn from_env(value: Option<std::ffi::OsString>) -> Self {
        match value {
            Some(v) if !v.is_empty() => Self::File(PathBuf::from(v)),
            _ => Self::Bundled,
        }
    }

    /// The font's bytes and a name for messages. A file is read once per
    /// process and kept for its lifetime (plotters holds `&'static` fonts).
    fn load(&self) -> Result<(String, &'static [u8])> {
        match self {
            Self::Bundled => Ok(("the bundled DejaVu Sans".into(), BUNDLED)),
            Self::File(path) => std::fs::read(path)
                .map(|bytes| {
                    let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
                    (path.display().to_string(), bytes)
                })
                .map_err(|e| {
                    anyhow!(
                        "{FONT_ENV}={} cannot be read: {e}; unset it to use the bundled DejaVu Sans",
                        path.display()
                    )
                }),
        }
    }
}

/// Registers the font with plotters the first time it is called; later calls
/// return the first outcome. Called before any long computation, so a bad
/// [`FONT_ENV`] is reported at once.
pub(super) fn ensure_registered() -> Result<()> {
    static REGISTERED: OnceLock<Result<(), String>> = OnceLock::new();
    REGISTERED
        .get_or_init(|| {
            let (name, bytes) = Source::from_env(std::env::var_os(FONT_ENV))
                .load()
                .map_err(|e| e.to_string())?;
            register(Path::new(&name), bytes)
        })
        .clone()
        .map_err(|message| anyhow!(message))
}

/// Registers the font contents `bytes` (read from `path`) as [`FAMILY`];
/// plotters parses them here, so a file that is not a font fails now.
fn register(path: &Path, bytes: &'static [u8]) -> Result<(), String> {
    plotters::style::register_font(FAMILY, FontStyle::Normal, bytes).map_err(|_| {
        format!(
            "{} is not a TrueType/OpenType font plotters can read; point {FONT_ENV} at a .ttf file",
            path.display()
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn without_the_variable_the_bundled_font_is_used() {
        assert_eq!(Source::from_env(None), Source::Bundled);
        assert_eq!(Source::from_env(Some("".into())), Source::Bundled);
        let (name, bytes) = Source::Bundled.load().unwrap();
        assert!(name.contains("bundled"));
        // A TrueType file starts with the sfnt version 0x00010000.
        assert_eq!(&bytes[..4], &[0, 1, 0, 0]);
    }

    #[test]
    fn a_missing_override_is_an_error_naming_it() {
        let source = Source::from_env(Some("/nonexistent/a/Font.ttf".into()));
        let err = source.load().unwrap_err().to_string();
        assert!(err.contains("/nonexistent/a/Font.ttf"), "{err}");
        assert!(err.contains(FONT_ENV), "{err}");
    }

    #[test]
    fn a_file_that_is_not_a_font_is_refused() {
        let err = register(Path::new("/tmp/garbage.ttf"), b"not a font").unwrap_err();
        assert!(
            err.contains("/tmp/garbage.ttf") && err.contains("not a TrueType"),
            "{err}"
        );
    }
}

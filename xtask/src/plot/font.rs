//! The TrueType font plotters needs to rasterise text: plotters is built with
//! `ab_glyph` (no system font lookup), so a font file is read from the system
//! once per process and registered as the `sans-serif` family.

use anyhow::{Result, anyhow};
use plotters::style::FontStyle;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// Environment variable naming a TrueType font to use instead of the
/// system fonts searched by default.
pub(super) const FONT_ENV: &str = "BELIEFCOMP_PLOT_FONT";

/// The family name the renderer asks plotters for.
pub(super) const FAMILY: &str = "sans-serif";

/// System locations of a regular sans-serif TTF, most likely first
/// (Debian/Ubuntu, Fedora, Arch, macOS, Windows).
const CANDIDATES: &[&str] = &[
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu-sans-fonts/DejaVuSans.ttf",
    "/usr/share/fonts/truetype/liberation/LiberationSans-Regular.ttf",
    "/usr/share/fonts/liberation-sans/LiberationSans-Regular.ttf",
    "/usr/share/fonts/truetype/freefont/FreeSans.ttf",
    "/Library/Fonts/Arial.ttf",
    "/System/Library/Fonts/Supplemental/Arial.ttf",
    "C:\\Windows\\Fonts\\arial.ttf",
];

/// Registers the font with plotters the first time it is called; later calls
/// return the first outcome. The error names every path tried.
pub(super) fn ensure_registered() -> Result<()> {
    static REGISTERED: OnceLock<Result<(), String>> = OnceLock::new();
    REGISTERED
        .get_or_init(|| {
            let (path, bytes) = load_first(&candidate_paths()).map_err(|e| e.to_string())?;
            register(&path, bytes)
        })
        .clone()
        .map_err(|message| anyhow!(message))
}

/// Registers the font file contents `bytes` (read from `path`) as [`FAMILY`].
fn register(path: &Path, bytes: Vec<u8>) -> Result<(), String> {
    // plotters keeps a `&'static` reference to the font; this runs once per process.
    let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
    plotters::style::register_font(FAMILY, FontStyle::Normal, bytes).map_err(|_| {
        format!(
            "{} is not a TrueType/OpenType font plotters can read; point {FONT_ENV} at a .ttf file",
            path.display()
        )
    })
}

/// The font paths to try: `$BELIEFCOMP_PLOT_FONT` if set, then [`CANDIDATES`].
fn candidate_paths() -> Vec<PathBuf> {
    std::env::var_os(FONT_ENV)
        .map(PathBuf::from)
        .into_iter()
        .chain(CANDIDATES.iter().map(PathBuf::from))
        .collect()
}

/// Reads the first file of `paths` that exists, or explains that none did.
fn load_first(paths: &[PathBuf]) -> Result<(PathBuf, Vec<u8>)> {
    let mut tried = Vec::with_capacity(paths.len());
    for path in paths {
        match std::fs::read(path) {
            Ok(bytes) => return Ok((path.clone(), bytes)),
            Err(e) => tried.push(format!("  {}: {e}", path.display())),
        }
    }
    Err(anyhow!(
        "no font for PNG text; tried:\n{}\nInstall DejaVu Sans (e.g. `apt install fonts-dejavu-core`) \
         or set {FONT_ENV} to a .ttf file",
        tried.join("\n")
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn missing_fonts_error_names_every_path() {
        let paths = [
            PathBuf::from("/nonexistent/a/Font.ttf"),
            PathBuf::from("/nonexistent/b/Other.ttf"),
        ];
        let err = load_first(&paths).unwrap_err().to_string();
        assert!(err.contains("/nonexistent/a/Font.ttf"), "{err}");
        assert!(err.contains("/nonexistent/b/Other.ttf"), "{err}");
        assert!(err.contains(FONT_ENV), "{err}");
    }

    #[test]
    fn a_file_that_is_not_a_font_is_refused() {
        let err = register(Path::new("/tmp/garbage.ttf"), b"not a font".to_vec()).unwrap_err();
        assert!(
            err.contains("/tmp/garbage.ttf") && err.contains("not a TrueType"),
            "{err}"
        );
    }

    #[test]
    fn first_existing_path_wins() {
        let dir = std::env::temp_dir().join(format!("xtask-plot-font-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("fake.ttf");
        std::fs::write(&file, b"not really a font").unwrap();
        let paths = [dir.join("missing.ttf"), file.clone()];
        let (found, bytes) = load_first(&paths).unwrap();
        assert_eq!(found, file);
        assert_eq!(bytes, b"not really a font");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

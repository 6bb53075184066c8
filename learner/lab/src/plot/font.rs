//! The TrueType font the plots' text is laid out and drawn with.
//!
//! plotters' `ab_glyph` text backend loads no system fonts itself (and the
//! `ttf` one needs fontconfig): it is given one font file's bytes, here found
//! at run time: `$SKILLMEM_FONT` when set, else the first of
//! [`CANDIDATES`] that exists (DejaVu Sans and its like on Linux, Arial or
//! Helvetica elsewhere). The font is read once per process and kept for its
//! lifetime (plotters keeps a `'static` reference to it).

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use plotters::style::FontStyle;

/// The environment variable naming a `.ttf`/`.otf` file to use.
pub const FONT_ENV: &str = "SKILLMEM_FONT";

/// Where a sans-serif font is looked for when `$SKILLMEM_FONT` is not set.
pub const CANDIDATES: &[&str] = &[
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu-sans-fonts/DejaVuSans.ttf",
    "/usr/share/fonts/truetype/liberation/LiberationSans-Regular.ttf",
    "/usr/share/fonts/liberation-sans/LiberationSans-Regular.ttf",
    "/usr/share/fonts/truetype/freefont/FreeSans.ttf",
    "/Library/Fonts/Arial.ttf",
    "/System/Library/Fonts/Supplemental/Arial.ttf",
    "C:\\Windows\\Fonts\\arial.ttf",
];

/// Why no plot could be drawn.
#[derive(Clone, Debug, thiserror::Error)]
pub enum FontError {
    /// Neither `$SKILLMEM_FONT` nor any candidate path.
    #[error(
        "no TrueType font found (looked for {}); set {FONT_ENV}=/path/to/a/sans-serif.ttf",
        CANDIDATES[0]
    )]
    Missing,
    /// The file could not be read or is not a font.
    #[error("{path}: {message}")]
    Unusable {
        /// The font file.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
}

fn find() -> Result<PathBuf, FontError> {
    if let Some(p) = std::env::var_os(FONT_ENV) {
        return Ok(PathBuf::from(p));
    }
    CANDIDATES
        .iter()
        .map(PathBuf::from)
        .find(|p| p.is_file())
        .ok_or(FontError::Missing)
}

fn load(path: &Path) -> Result<(), FontError> {
    let unusable = |message: String| FontError::Unusable {
        path: path.to_path_buf(),
        message,
    };
    let bytes = std::fs::read(path).map_err(|e| unusable(e.to_string()))?;
    // Leaked once per process: plotters' font table holds `&'static [u8]`.
    let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
    plotters::style::register_font("sans-serif", FontStyle::Normal, bytes)
        .map_err(|_| unusable("not a TrueType or OpenType font".into()))
}

/// Registers the font as plotters' `sans-serif` on first use; the same
/// outcome every later call.
pub fn ensure() -> Result<(), FontError> {
    static LOADED: OnceLock<Result<(), FontError>> = OnceLock::new();
    LOADED.get_or_init(|| load(&find()?)).clone()
}

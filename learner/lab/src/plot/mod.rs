//! The experiments' plots, drawn in Rust with plotters: each figure once as
//! SVG (text as text, for papers and browsers) and once as PNG (for
//! READMEs and quick looks), from one drawing function ([`Chart::draw`])
//! generic over the backend.
//!
//! * [`bootstrap`] — Fig. 7 / Fig. 9: test MSE (relative to zero
//!   feed-forward, log scale) and ILC rollouts against training samples, the
//!   mean over repetitions with its 95 % band;
//! * [`paths`] — Fig. 5c–k / Fig. 8c–k: the 3 × 3 panel of end-effector
//!   paths, target against played;
//! * [`transfer`] — Fig. 6: one optimised feed-forward's MSE on every shape;
//! * [`grid`] — Fig. 8b: the ILC window × gain grid as a heat map;
//! * [`font`] — the TrueType font the text needs, found at run time.
//!
//! A missing font is the one failure that does not fail an experiment: its
//! CSV and markdown are written first, and [`save_or_warn`] says on stderr
//! how to get the plots. Any other drawing or file error is returned.

pub mod bootstrap;
pub mod font;
pub mod grid;
pub mod paths;
pub mod transfer;

use std::path::{Path, PathBuf};

use anyhow::Context;
use plotters::coord::Shift;
use plotters::prelude::*;

/// What a drawing function returns on a backend `DB`.
pub type DrawResult<DB> = Result<(), DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

/// A figure that can be drawn on any plotters backend.
pub trait Chart {
    /// Size in pixels (SVG user units).
    fn size(&self) -> (u32, u32);
    /// Draws the whole figure on `root` (already filled white).
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB>;
}

/// Writes `dir/<stem>.svg` and `dir/<stem>.png`; returns their paths.
///
/// # Errors
/// No font ([`font::FontError`], downcastable), a drawing error, or a file
/// that cannot be written (named).
pub fn save(chart: &impl Chart, dir: &Path, stem: &str) -> anyhow::Result<Vec<PathBuf>> {
    font::ensure()?;
    let size = chart.size();
    let svg = dir.join(format!("{stem}.svg"));
    {
        let root = SVGBackend::new(&svg, size).into_drawing_area();
        root.fill(&WHITE)
            .and_then(|()| chart.draw(&root))
            .and_then(|()| root.present())
            .map_err(|e| anyhow::anyhow!("{e}"))
            .with_context(|| format!("cannot draw {}", svg.display()))?;
    }
    let png = dir.join(format!("{stem}.png"));
    let mut rgb = vec![0u8; size.0 as usize * size.1 as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, size).into_drawing_area();
        root.fill(&WHITE)
            .and_then(|()| chart.draw(&root))
            .and_then(|()| root.present())
            .map_err(|e| anyhow::anyhow!("{e}"))
            .with_context(|| format!("cannot draw {}", png.display()))?;
    }
    write_png(&png, size, &rgb).with_context(|| format!("cannot write {}", png.display()))?;
    Ok(vec![svg, png])
}

/// [`save`], but a missing font only prints a warning (the figure's data
/// files are already written); returns the files written.
///
/// # Errors
/// Any error of [`save`] but the font's.
pub fn save_or_warn(chart: &impl Chart, dir: &Path, stem: &str) -> anyhow::Result<Vec<PathBuf>> {
    match save(chart, dir, stem) {
        Err(e) if e.downcast_ref::<font::FontError>().is_some() => {
            eprintln!("warning: {stem}: no plot drawn: {e}");
            Ok(Vec::new())
        }
        other => other,
    }
}

fn write_png(path: &Path, (w, h): (u32, u32), rgb: &[u8]) -> anyhow::Result<()> {
    let file = std::io::BufWriter::new(std::fs::File::create(path)?);
    let mut encoder = png::Encoder::new(file, w, h);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    encoder.set_compression(png::Compression::High);
    let mut writer = encoder.write_header()?;
    writer.write_image_data(rgb)?;
    writer.finish()?;
    Ok(())
}

/// The series colours, in order (Tableau's first four: blue, orange, green, red).
pub const PALETTE: [RGBColor; 4] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
];

/// An axis label for a log-scale tick: plain decimals from 0.001 to 1000
/// ("0.01", "2", "500"), powers of ten outside ("1e-5").
#[must_use]
pub fn log_label(v: &f64) -> String {
    let v = *v;
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    if (1e-3..1e4).contains(&v.abs()) {
        // Four significant digits, trailing zeros dropped.
        let digits = (3 - v.abs().log10().floor() as i32).max(0) as usize;
        let s = format!("{v:.digits$}");
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    } else {
        format!("{v:.0e}")
    }
}

/// An axis label for a count: the integer, or nothing between integers.
#[must_use]
pub fn integer_label(v: &f64) -> String {
    if (v - v.round()).abs() < 1e-9 {
        format!("{}", v.round())
    } else {
        String::new()
    }
}

/// A closed polygon between `upper` and `lower` over the same abscissae: a band.
#[must_use]
pub fn band(upper: &[(f64, f64)], lower: &[(f64, f64)]) -> Vec<(f64, f64)> {
    upper
        .iter()
        .copied()
        .chain(lower.iter().rev().copied())
        .collect()
}

#[cfg(test)]
mod tests {
    use super::bootstrap::{BootstrapChart, Stat};
    use super::{integer_label, log_label, save};

    #[test]
    fn a_chart_is_written_as_svg_with_its_text_and_as_a_drawn_png() {
        let dir = std::env::temp_dir().join(format!("skillmem-plot-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("temp dir");
        let stat = |n: usize, mean: f64| Stat {
            n: n as f64,
            mean,
            half: Some(mean * 0.3),
        };
        let chart = BootstrapChart {
            title: "bootstrapping test chart".into(),
            test: (0..=5).map(|n| stat(n, 0.5f64.powi(n as i32))).collect(),
            rollouts: (1..=5).map(|n| stat(n, 10.0 / n as f64)).collect(),
            mean_label: "mean".into(),
            oracle: Some(0.01),
        };
        let files = save(&chart, &dir, "t").expect("this machine has a font");
        assert_eq!(files, vec![dir.join("t.svg"), dir.join("t.png")]);
        let svg = std::fs::read_to_string(dir.join("t.svg")).expect("svg");
        assert!(svg.starts_with("<svg"), "{}", &svg[..40.min(svg.len())]);
        assert!(svg.contains("bootstrapping test chart"));
        assert!(svg.contains("training samples n"));
        assert!(svg.contains("oracle: ILC alone per test task"));
        let decoder = png::Decoder::new(std::io::BufReader::new(
            std::fs::File::open(dir.join("t.png")).expect("png"),
        ));
        let mut reader = decoder.read_info().expect("a PNG header");
        let mut buf = vec![0; reader.output_buffer_size().expect("size")];
        let info = reader.next_frame(&mut buf).expect("a PNG image");
        assert_eq!((info.width, info.height), (1100, 460));
        let pixels = &buf[..info.buffer_size()];
        // Drawn: a white page with dark text and the series' colours on it.
        let white = pixels.chunks(3).filter(|p| p == &[255, 255, 255]).count();
        let dark = pixels
            .chunks(3)
            .filter(|p| p.iter().all(|c| *c < 80))
            .count();
        let blue = pixels.chunks(3).filter(|p| p == &[31, 119, 180]).count();
        let n = pixels.len() / 3;
        assert!(white > n / 2 && white < n, "{white} of {n} white");
        assert!(dark > 500, "{dark} dark pixels: no text or axes");
        assert!(blue > 300, "{blue} pixels of the mean's colour");
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn tick_labels_read_as_numbers() {
        assert_eq!(log_label(&1.0), "1");
        assert_eq!(log_label(&0.01), "0.01");
        assert_eq!(log_label(&0.002), "0.002");
        assert_eq!(log_label(&500.0), "500");
        assert_eq!(log_label(&1e-5), "1e-5");
        assert_eq!(integer_label(&10.0), "10");
        assert_eq!(integer_label(&2.5), "");
    }
}

//! Fig. 8b: a parameter grid as a heat map — one cell per (row value,
//! column value), coloured by log₁₀ of its ratio (viridis: dark = low = good),
//! annotated with the ratio and a count; cells flagged (the ILC's divergence
//! guard fired) carry a `*`.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::{Chart, DrawResult};

/// One cell.
#[derive(Clone, Copy, Debug)]
pub struct GridCell {
    /// Row index.
    pub row: usize,
    /// Column index.
    pub col: usize,
    /// The coloured value (a ratio, > 0).
    pub ratio: f64,
    /// The number printed beside it (e.g. rollouts).
    pub count: usize,
    /// Flagged with `*`.
    pub flagged: bool,
}

/// The heat map.
#[derive(Clone, Debug)]
pub struct GridChart {
    /// Title.
    pub title: String,
    /// Second title line (e.g. the task).
    pub subtitle: String,
    /// Column axis description and value labels (left to right).
    pub cols: (String, Vec<String>),
    /// Row axis description and value labels (bottom to top).
    pub rows: (String, Vec<String>),
    /// The cells.
    pub cells: Vec<GridCell>,
}

impl Chart for GridChart {
    fn size(&self) -> (u32, u32) {
        (
            (140 * self.cols.1.len().max(1) as u32 + 140).max(640),
            80 * self.rows.1.len().max(1) as u32 + 130,
        )
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        let (nc, nr) = (self.cols.1.len().max(1), self.rows.1.len().max(1));
        let logs = || {
            self.cells
                .iter()
                .filter(|c| c.ratio > 0.0)
                .map(|c| c.ratio.log10())
        };
        let lo = logs().fold(f64::INFINITY, f64::min);
        let hi = logs().fold(f64::NEG_INFINITY, f64::max);
        let (lo, hi) = if lo.is_finite() && hi > lo {
            (lo, hi)
        } else {
            (lo.min(0.0) - 1.0, lo.min(0.0) + 1.0)
        };
        let root = root.titled(&self.title, ("sans-serif", 20))?;
        let mut chart = ChartBuilder::on(&root)
            .caption(&self.subtitle, ("sans-serif", 15))
            .margin(14)
            .x_label_area_size(50)
            .y_label_area_size(70)
            .build_cartesian_2d(0.0..nc as f64, 0.0..nr as f64)?;
        let cols = &self.cols.1;
        let rows = &self.rows.1;
        let col_label = |v: &f64| cols.get(*v as usize).cloned().unwrap_or_default();
        let row_label = |v: &f64| rows.get(*v as usize).cloned().unwrap_or_default();
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(self.cols.0.as_str())
            .y_desc(self.rows.0.as_str())
            .x_labels(nc * 2 + 1)
            .y_labels(nr * 2 + 1)
            .x_label_formatter(&|v| {
                if (v.fract() - 0.5).abs() < 1e-6 {
                    col_label(v)
                } else {
                    String::new()
                }
            })
            .y_label_formatter(&|v| {
                if (v.fract() - 0.5).abs() < 1e-6 {
                    row_label(v)
                } else {
                    String::new()
                }
            })
            .draw()?;
        chart.draw_series(self.cells.iter().map(|c| {
            let v = if c.ratio > 0.0 { c.ratio.log10() } else { lo };
            let colour = ViridisRGB::get_color_normalized(v, lo, hi);
            Rectangle::new(
                [
                    (c.col as f64, c.row as f64),
                    (c.col as f64 + 1.0, c.row as f64 + 1.0),
                ],
                colour.filled(),
            )
        }))?;
        chart.draw_series(self.cells.iter().map(|c| {
            let v = if c.ratio > 0.0 { c.ratio.log10() } else { lo };
            // Light text on the dark half of the map.
            let ink = if (v - lo) / (hi - lo) < 0.55 {
                WHITE
            } else {
                BLACK
            };
            let text = format!(
                "{:.4} ({}{})",
                c.ratio,
                c.count,
                if c.flagged { "*" } else { "" }
            );
            Text::new(
                text,
                (c.col as f64 + 0.12, c.row as f64 + 0.58),
                ("sans-serif", 15).into_font().color(&ink),
            )
        }))?;
        Ok(())
    }
}

//! Fig. 5c–k / Fig. 8c–k: end-effector paths, one panel per (row, shape).
//!
//! Each panel draws the target path (the reference's forward kinematics,
//! grey, dashed) and the played one (coloured), in a plane in metres, with
//! the panel's RMS distance from the target in its caption. All panels share
//! one set of axis limits, with a metre as long on both axes, so that shapes
//! and sizes compare across the grid.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::{Chart, DrawResult, PALETTE};

/// One panel's paths, (horizontal, vertical) in metres.
#[derive(Clone, Debug)]
pub struct PathCell {
    /// The target path.
    pub target: Vec<(f64, f64)>,
    /// The played path.
    pub played: Vec<(f64, f64)>,
    /// RMS distance from the target, mm.
    pub rms_mm: f64,
}

/// The grid.
#[derive(Clone, Debug)]
pub struct PathsChart {
    /// Title over the grid.
    pub title: String,
    /// Axis descriptions, e.g. "x (m)", "y (m)".
    pub axes: [String; 2],
    /// Row names, top to bottom (e.g. "zero feed-forward", "2 samples").
    pub rows: Vec<String>,
    /// Column names, left to right (e.g. "shape #1").
    pub cols: Vec<String>,
    /// `cells[row][col]`.
    pub cells: Vec<Vec<PathCell>>,
}

impl PathsChart {
    fn limits(&self) -> ((f64, f64), (f64, f64)) {
        let mut x = (f64::INFINITY, f64::NEG_INFINITY);
        let mut y = x;
        for c in self.cells.iter().flatten() {
            for &(a, b) in c.target.iter().chain(&c.played) {
                x = (x.0.min(a), x.1.max(a));
                y = (y.0.min(b), y.1.max(b));
            }
        }
        if !x.0.is_finite() {
            return ((0.0, 1.0), (0.0, 1.0));
        }
        let pad = |(lo, hi): (f64, f64)| {
            let m = ((hi - lo) * 0.06).max(1e-3);
            (lo - m, hi + m)
        };
        // One metre the same length on both axes: widen the narrower range
        // to the plotting area's aspect (height / width, label areas out).
        let (x, y) = (pad(x), pad(y));
        let aspect = f64::from(PANEL.1 - 70) / f64::from(PANEL.0 - 56);
        let (dx, dy) = (x.1 - x.0, y.1 - y.0);
        let widen = |(lo, hi): (f64, f64), to: f64| {
            let mid = 0.5 * (lo + hi);
            (mid - 0.5 * to, mid + 0.5 * to)
        };
        if dy / dx < aspect {
            (x, widen(y, dx * aspect))
        } else {
            (widen(x, dy / aspect), y)
        }
    }
}

/// One panel's size in pixels.
const PANEL: (u32, u32) = (300, 270);

impl Chart for PathsChart {
    fn size(&self) -> (u32, u32) {
        (
            PANEL.0 * self.cols.len().max(1) as u32,
            PANEL.1 * self.rows.len().max(1) as u32 + 40,
        )
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        let root = root.titled(&self.title, ("sans-serif", 22))?;
        let (xr, yr) = self.limits();
        let panels = root.split_evenly((self.rows.len().max(1), self.cols.len().max(1)));
        for (r, row) in self.cells.iter().enumerate() {
            for (c, cell) in row.iter().enumerate() {
                let area = &panels[r * self.cols.len() + c];
                let caption = format!(
                    "{}, {}: {:.1} mm",
                    self.cols.get(c).map_or("", String::as_str),
                    self.rows.get(r).map_or("", String::as_str),
                    cell.rms_mm
                );
                let mut chart = ChartBuilder::on(area)
                    .caption(caption, ("sans-serif", 14))
                    .margin(6)
                    .x_label_area_size(32)
                    .y_label_area_size(44)
                    .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)?;
                chart
                    .configure_mesh()
                    .x_desc(self.axes[0].as_str())
                    .y_desc(self.axes[1].as_str())
                    .x_labels(4)
                    .y_labels(4)
                    .label_style(("sans-serif", 11))
                    .axis_desc_style(("sans-serif", 12))
                    .x_label_formatter(&|v| format!("{v:.2}"))
                    .y_label_formatter(&|v| format!("{v:.2}"))
                    .light_line_style(WHITE.mix(0.0))
                    .draw()?;
                chart.draw_series(DashedLineSeries::new(
                    cell.target.iter().copied(),
                    5,
                    3,
                    RGBColor(90, 90, 90).stroke_width(2),
                ))?;
                let colour = if r == 0 { PALETTE[3] } else { PALETTE[0] };
                chart.draw_series(LineSeries::new(
                    cell.played.iter().copied(),
                    colour.stroke_width(2),
                ))?;
            }
        }
        Ok(())
    }
}

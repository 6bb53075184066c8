//! Fig. 6: how one ILC-optimised feed-forward carries over a task family —
//! its tracking MSE on every shape of the family (log scale), beside zero
//! feed-forward's, with a marker on the shape it was optimised for.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::{integer_label, log_label, Chart, DrawResult, PALETTE};

/// One curve: a name, the index it was optimised for (none for zero
/// feed-forward), and (shape index, MSE) points.
#[derive(Clone, Debug)]
pub struct Curve {
    /// Legend text.
    pub label: String,
    /// Shape the signal was optimised for.
    pub own: Option<usize>,
    /// (shape index, MSE).
    pub points: Vec<(f64, f64)>,
}

/// The figure.
#[derive(Clone, Debug)]
pub struct TransferChart {
    /// Title.
    pub title: String,
    /// y axis description with the unit, e.g. "joint MSE (rad²)".
    pub y_desc: String,
    /// Zero feed-forward first (drawn black), then the optimised ones.
    pub curves: Vec<Curve>,
}

impl Chart for TransferChart {
    fn size(&self) -> (u32, u32) {
        (900, 480)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        let all = || self.curves.iter().flat_map(|c| c.points.iter());
        let x_max = all().map(|p| p.0).fold(1.0_f64, f64::max);
        let y_lo = all()
            .map(|p| p.1)
            .filter(|v| *v > 0.0)
            .fold(f64::INFINITY, f64::min);
        let y_hi = all().map(|p| p.1).fold(0.0_f64, f64::max);
        let (y_lo, y_hi) = if y_lo.is_finite() && y_hi > 0.0 {
            (y_lo * 0.6, y_hi * 1.8)
        } else {
            (1e-6, 1.0)
        };
        let mut chart = ChartBuilder::on(root)
            .caption(&self.title, ("sans-serif", 20))
            .margin(14)
            .x_label_area_size(45)
            .y_label_area_size(75)
            .build_cartesian_2d(0.0..x_max + 1.0, (y_lo..y_hi).log_scale())?;
        chart
            .configure_mesh()
            .x_desc("shape played (index in the family)")
            .y_desc(self.y_desc.as_str())
            .y_label_formatter(&log_label)
            .x_label_formatter(&integer_label)
            .light_line_style(WHITE.mix(0.0))
            .draw()?;
        let mut colours = PALETTE.iter();
        for curve in &self.curves {
            let colour = match curve.own {
                None => BLACK,
                Some(_) => *colours.next().unwrap_or(&PALETTE[0]),
            };
            let width = if curve.own.is_none() { 1 } else { 2 };
            chart
                .draw_series(LineSeries::new(
                    curve.points.iter().copied(),
                    colour.stroke_width(width),
                ))?
                .label(curve.label.as_str())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(width))
                });
            if let Some(own) = curve.own {
                if let Some(p) = curve.points.iter().find(|p| p.0 as usize == own) {
                    chart.draw_series(std::iter::once(TriangleMarker::new(
                        *p,
                        8,
                        colour.filled(),
                    )))?;
                }
            }
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerRight)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK.mix(0.4))
            .label_font(("sans-serif", 14))
            .draw()
    }
}

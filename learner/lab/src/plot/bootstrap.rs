//! Fig. 7 / Fig. 9: what bootstrapping buys, against training samples n.
//!
//! Left: the test-set MSE after n consolidated samples divided by the test
//! set's zero-feed-forward MSE (log scale; the dotted line is the oracle,
//! ILC alone on each test task; the dashed line at 1 is zero
//! feed-forward). Right: the ILC rollouts the n-th training task needed. Both
//! the mean over repetitions and its 95 % confidence band (Student's t, see
//! `experiment::bootstrap::confidence_95`); with one repetition, no band.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::{band, integer_label, log_label, Chart, DrawResult, PALETTE};

/// A mean over repetitions at one n, with the band's half-width.
#[derive(Clone, Copy, Debug)]
pub struct Stat {
    /// Training samples consolidated.
    pub n: f64,
    /// Mean over repetitions.
    pub mean: f64,
    /// Half-width of the 95 % band (`None` for one repetition).
    pub half: Option<f64>,
}

/// The two panels' data.
#[derive(Clone, Debug)]
pub struct BootstrapChart {
    /// Title over both panels.
    pub title: String,
    /// Test MSE / zero feed-forward, n = 0..=M.
    pub test: Vec<Stat>,
    /// ILC rollouts of task n, n = 1..=M.
    pub rollouts: Vec<Stat>,
    /// Legend text of the mean, e.g. "mean of 10 repetitions".
    pub mean_label: String,
    /// The oracle / zero feed-forward (ILC alone on each test task), drawn
    /// as a dotted line; `None`: not drawn.
    pub oracle: Option<f64>,
}

fn lower(s: &Stat) -> f64 {
    s.mean - s.half.unwrap_or(0.0)
}

fn upper(s: &Stat) -> f64 {
    s.mean + s.half.unwrap_or(0.0)
}

/// The 95 % band of `stats` as a polygon, its lower edge clipped at
/// `floor`; `None` with one repetition.
fn band_of(stats: &[Stat], floor: f64) -> Option<Vec<(f64, f64)>> {
    stats.iter().any(|s| s.half.is_some()).then(|| {
        let up: Vec<(f64, f64)> = stats.iter().map(|s| (s.n, upper(s))).collect();
        let down: Vec<(f64, f64)> = stats.iter().map(|s| (s.n, lower(s).max(floor))).collect();
        band(&up, &down)
    })
}

impl BootstrapChart {
    fn panel_test<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        let m = self.test.last().map_or(1.0, |s| s.n.max(1.0));
        let lo = self
            .test
            .iter()
            .map(|s| lower(s).max(s.mean * 0.2))
            // The oracle's line well above the axis' foot, clear of the legend.
            .chain(self.oracle.map(|o| o * 0.15))
            // At least a decade below zero feed-forward, so that the
            // log axis has two labelled decades.
            .fold(0.1_f64, f64::min)
            .max(1e-6)
            * 0.7;
        let mut chart = ChartBuilder::on(area)
            .caption("test MSE / zero feed-forward", ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(70)
            .build_cartesian_2d(0.0..m, (lo..1.6).log_scale())?;
        chart
            .configure_mesh()
            .x_desc("training samples n")
            .y_desc("test MSE / zero-feed-forward MSE")
            .y_label_formatter(&log_label)
            .x_label_formatter(&integer_label)
            .light_line_style(WHITE.mix(0.0))
            .draw()?;
        let colour = PALETTE[0];
        if let Some(points) = band_of(&self.test, lo) {
            chart
                .draw_series(std::iter::once(Polygon::new(
                    points,
                    colour.mix(0.25).filled(),
                )))?
                .label("95 % band")
                .legend(move |(x, y)| {
                    Rectangle::new([(x, y - 5), (x + 20, y + 5)], colour.mix(0.25).filled())
                });
        }
        chart
            .draw_series(LineSeries::new(
                self.test.iter().map(|s| (s.n, s.mean)),
                colour.stroke_width(2),
            ))?
            .label(self.mean_label.as_str())
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
            });
        chart
            .draw_series(DashedLineSeries::new(
                [(0.0, 1.0), (m, 1.0)],
                6,
                4,
                BLACK.stroke_width(1),
            ))?
            .label("zero feed-forward")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.stroke_width(1)));
        if let Some(o) = self.oracle {
            let c = PALETTE[1];
            chart
                .draw_series(DashedLineSeries::new(
                    [(0.0, o), (m, o)],
                    2,
                    3,
                    c.stroke_width(2),
                ))?
                .label("oracle: ILC alone per test task")
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2))
                });
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerLeft)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK.mix(0.4))
            .label_font(("sans-serif", 15))
            .draw()
    }

    fn panel_rollouts<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        let m = self.rollouts.last().map_or(1.0, |s| s.n.max(1.0));
        let hi = self.rollouts.iter().map(upper).fold(1.0_f64, f64::max) * 1.1;
        let mut chart = ChartBuilder::on(area)
            .caption("ILC rollouts per training task", ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(55)
            .build_cartesian_2d(0.0..m, 0.0..hi)?;
        chart
            .configure_mesh()
            .x_desc("training task n")
            .y_desc("rollouts")
            .x_label_formatter(&integer_label)
            .y_label_formatter(&integer_label)
            .light_line_style(WHITE.mix(0.0))
            .draw()?;
        let colour = PALETTE[1];
        if let Some(points) = band_of(&self.rollouts, 0.0) {
            chart.draw_series(std::iter::once(Polygon::new(
                points,
                colour.mix(0.25).filled(),
            )))?;
        }
        chart.draw_series(LineSeries::new(
            self.rollouts.iter().map(|s| (s.n, s.mean)),
            colour.stroke_width(2),
        ))?;
        chart.draw_series(
            self.rollouts
                .iter()
                .map(|s| Circle::new((s.n, s.mean), 3, colour.filled())),
        )?;
        Ok(())
    }
}

impl Chart for BootstrapChart {
    fn size(&self) -> (u32, u32) {
        (1100, 460)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        let root = root.titled(&self.title, ("sans-serif", 24))?;
        let panels = root.split_evenly((1, 2));
        self.panel_test(&panels[0])?;
        self.panel_rollouts(&panels[1])
    }
}

//! Line and dot charts with tiny-skia: the results doc's learning curves and per-task divergence
//! and the trainer's `learning_curve.png`, drawn by one module. Tick labels and legends use the
//! built-in pixel font ([`crate::pixel_font`]); titles and units go in a doc's caption, where
//! real text reads better.

use crate::pixel_font::{draw_text_on, text_width_px, Rgba, TEXT_COLOUR};
use thiserror::Error;
use tiny_skia::{Color, FillRule, PathBuilder, Pixmap, PixmapPaint, Stroke, StrokeDash, Transform};

#[derive(Debug, Error)]
pub enum ChartError {
    #[error("cannot allocate a {width_px} × {height_px} px chart")]
    Allocate { width_px: u32, height_px: u32 },
}

/// How a series is drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mark {
    /// A polyline with a dot on every point.
    LineAndDots,
    /// A thin polyline, no dots (dense curves such as a validation log).
    Line,
    /// Dots only.
    Dots,
    /// Hollow rings only (a second quantity of the same method).
    Rings,
}

#[derive(Clone, Debug)]
pub struct Series {
    pub points: Vec<(f64, f64)>,
    pub colour: Rgba,
    pub mark: Mark,
}

/// A straight reference line across the plot.
#[derive(Clone, Copy, Debug)]
pub struct RefLine {
    pub at: f64,
    pub colour: Rgba,
    pub dashed: bool,
}

#[derive(Clone, Debug)]
pub struct Chart {
    pub width_px: u32,
    pub height_px: u32,
    pub x_range: (f64, f64),
    pub y_range: (f64, f64),
    pub series: Vec<Series>,
    /// Horizontal lines at y values.
    pub hlines: Vec<RefLine>,
    /// Vertical lines at x values.
    pub vlines: Vec<RefLine>,
    /// Tick label of an x value (e.g. `300K`), and of a y value.
    pub x_label: fn(f64) -> String,
    pub y_label: fn(f64) -> String,
}

/// Colours for series that have no meaning of their own (sounds in an overlay, runs of a study),
/// in order; callers repeat them past the list.
pub const CATEGORICAL: [Rgba; 6] = [
    Rgba::rgb(31, 119, 180),
    Rgba::rgb(230, 85, 13),
    Rgba::rgb(117, 80, 180),
    Rgba::rgb(20, 160, 160),
    Rgba::rgb(214, 39, 160),
    Rgba::rgb(140, 86, 45),
];

/// The names of [`CATEGORICAL`]'s colours, for captions.
pub const CATEGORICAL_NAMES: [&str; 6] = ["blue", "orange", "purple", "teal", "magenta", "brown"];

const LEFT_PX: f32 = 64.0;
const RIGHT_PX: f32 = 16.0;
const TOP_PX: f32 = 14.0;
const BOTTOM_PX: f32 = 34.0;
const GRID: Rgba = Rgba::rgb(225, 225, 225);
const FRAME: Rgba = Rgba::rgb(90, 90, 90);

/// About `target` round tick values spanning `lo..=hi` (steps of 1, 2 or 5 × 10ⁿ).
pub fn ticks(lo: f64, hi: f64, target: u32) -> Vec<f64> {
    if hi <= lo || !lo.is_finite() || !hi.is_finite() {
        return vec![lo];
    }
    let raw = (hi - lo) / f64::from(target.max(1));
    let magnitude = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0].iter().map(|m| m * magnitude).find(|s| *s >= raw).unwrap_or(10.0 * magnitude);
    let first = (lo / step).ceil() as i64;
    let last = (hi / step + 1e-9).floor() as i64;
    (first..=last).map(|k| k as f64 * step).collect()
}

/// Env steps as the tick labels write them: `0`, `250K`, `1.5M`.
pub fn steps_label(v: f64) -> String {
    if v.abs() >= 1e6 {
        let m = v / 1e6;
        if (m - m.round()).abs() < 1e-9 {
            format!("{m:.0}M")
        } else {
            format!("{m:.1}M")
        }
    } else if v.abs() >= 1e3 {
        format!("{:.0}K", v / 1e3)
    } else {
        format!("{v:.0}")
    }
}

/// A value in [0, 1]-ish units: `0.25`.
pub fn fraction_label(v: f64) -> String {
    format!("{v:.2}")
}

/// An integer label (task numbers).
pub fn integer_label(v: f64) -> String {
    format!("{v:.0}")
}

impl Chart {
    fn px(&self, x: f64, y: f64) -> (f32, f32) {
        let (w, h) = (self.width_px as f32 - LEFT_PX - RIGHT_PX, self.height_px as f32 - TOP_PX - BOTTOM_PX);
        let fx = ((x - self.x_range.0) / (self.x_range.1 - self.x_range.0).max(f64::MIN_POSITIVE)) as f32;
        let fy = ((y - self.y_range.0) / (self.y_range.1 - self.y_range.0).max(f64::MIN_POSITIVE)) as f32;
        (LEFT_PX + w * fx, TOP_PX + h * (1.0 - fy))
    }

    fn line(&self, pixmap: &mut Pixmap, a: (f32, f32), b: (f32, f32), colour: Rgba, width: f32, dashed: bool) {
        let mut pb = PathBuilder::new();
        pb.move_to(a.0, a.1);
        pb.line_to(b.0, b.1);
        if let Some(path) = pb.finish() {
            let stroke = Stroke {
                width,
                dash: if dashed { StrokeDash::new(vec![7.0, 5.0], 0.0) } else { None },
                ..Stroke::default()
            };
            pixmap.stroke_path(&path, &colour.paint(), &stroke, Transform::identity(), None);
        }
    }

    /// Draws the chart: grid, frame, tick labels, reference lines, then the series in order.
    pub fn draw(&self) -> Result<Pixmap, ChartError> {
        let mut pixmap = Pixmap::new(self.width_px, self.height_px)
            .ok_or(ChartError::Allocate { width_px: self.width_px, height_px: self.height_px })?;
        pixmap.fill(Color::WHITE);
        let (x0, x1) = self.x_range;
        let (y0, y1) = self.y_range;
        for y in ticks(y0, y1, 5) {
            let (a, b) = (self.px(x0, y), self.px(x1, y));
            self.line(&mut pixmap, a, b, GRID, 1.0, false);
            let label = (self.y_label)(y);
            draw_text_on(&mut pixmap, a.0 - 8.0 - text_width_px(&label, 2.0), a.1 - 5.0, &label, 2.0, TEXT_COLOUR);
        }
        for x in ticks(x0, x1, 6) {
            let (a, b) = (self.px(x, y0), self.px(x, y1));
            self.line(&mut pixmap, a, b, GRID, 1.0, false);
            let label = (self.x_label)(x);
            draw_text_on(&mut pixmap, a.0 - text_width_px(&label, 2.0) / 2.0, a.1 + 8.0, &label, 2.0, TEXT_COLOUR);
        }
        let corners = [self.px(x0, y0), self.px(x1, y0), self.px(x1, y1), self.px(x0, y1)];
        for k in 0..4 {
            self.line(&mut pixmap, corners[k], corners[(k + 1) % 4], FRAME, 1.0, false);
        }
        for h in &self.hlines {
            let (a, b) = (self.px(x0, h.at), self.px(x1, h.at));
            self.line(&mut pixmap, a, b, h.colour, 1.5, h.dashed);
        }
        for v in &self.vlines {
            let (a, b) = (self.px(v.at, y0), self.px(v.at, y1));
            self.line(&mut pixmap, a, b, v.colour, 1.5, v.dashed);
        }
        for s in &self.series {
            let pts: Vec<(f32, f32)> = s.points.iter().map(|&(x, y)| self.px(x, y)).collect();
            if matches!(s.mark, Mark::Line | Mark::LineAndDots) {
                let width = if s.mark == Mark::Line { 1.5 } else { 2.5 };
                for w in pts.windows(2) {
                    self.line(&mut pixmap, w[0], w[1], s.colour, width, false);
                }
            }
            for &(x, y) in &pts {
                let Some(circle) = PathBuilder::from_circle(x, y, 4.0) else { continue };
                match s.mark {
                    Mark::LineAndDots | Mark::Dots => {
                        pixmap.fill_path(&circle, &s.colour.paint(), FillRule::Winding, Transform::identity(), None)
                    }
                    Mark::Rings => {
                        let stroke = Stroke { width: 2.0, ..Stroke::default() };
                        pixmap.stroke_path(&circle, &s.colour.paint(), &stroke, Transform::identity(), None)
                    }
                    Mark::Line => {}
                }
            }
        }
        Ok(pixmap)
    }
}

/// `chart` with a legend strip under it in the pixel font: a coloured `=` and the label per item.
pub fn with_legend(chart: Pixmap, items: &[(&str, Rgba)]) -> Result<Pixmap, ChartError> {
    let (width_px, height_px) = (chart.width(), chart.height() + 22);
    let mut out = Pixmap::new(width_px, height_px).ok_or(ChartError::Allocate { width_px, height_px })?;
    out.fill(Color::WHITE);
    out.draw_pixmap(0, 0, chart.as_ref(), &PixmapPaint::default(), Transform::identity(), None);
    let mut x = 64.0;
    for (label, colour) in items {
        draw_text_on(&mut out, x, chart.height() as f32 + 4.0, "=", 2.0, *colour);
        draw_text_on(&mut out, x + 12.0, chart.height() as f32 + 4.0, label, 2.0, TEXT_COLOUR);
        x += 12.0 + text_width_px(label, 2.0) + 24.0;
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_round_and_inside_the_range() {
        assert_eq!(ticks(0.0, 1.0, 5), vec![0.0, 0.2, 0.4, 0.6000000000000001, 0.8, 1.0]);
        assert_eq!(
            ticks(0.0, 300_000.0, 6),
            vec![0.0, 50_000.0, 100_000.0, 150_000.0, 200_000.0, 250_000.0, 300_000.0]
        );
        assert_eq!(ticks(1.0, 1.0, 5), vec![1.0]);
    }

    #[test]
    fn step_labels_are_short() {
        assert_eq!(steps_label(0.0), "0");
        assert_eq!(steps_label(250_000.0), "250K");
        assert_eq!(steps_label(1_500_000.0), "1.5M");
        assert_eq!(steps_label(6_000_000.0), "6M");
    }
}

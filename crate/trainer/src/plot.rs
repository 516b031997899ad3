//! The learning-curve PNG a training run keeps up to date (`learning_curve.png`), drawn with the
//! results doc's chart ([`sasavan_results::chart`]): x = env steps, y ∈ [0, 1]; training-window
//! SR in green, training-window SPL in blue, validation SPL in red (line with dots), with tick
//! labels and a legend strip. The numbers themselves are in `metrics.jsonl`.

use crate::runlog::{LearningCurve, UpdateRecord};
use sasavan_results::chart::{fraction_label, steps_label, with_legend, Chart, Mark, Series};
use sasavan_results::pixel_font::Rgba;
use std::path::Path;

const TRAIN_SR: Rgba = Rgba::rgb(40, 160, 60);
const TRAIN_SPL: Rgba = Rgba::rgb(40, 90, 200);
const VAL_SPL: Rgba = Rgba::rgb(210, 40, 40);

/// The chart of `records` as PNG bytes.
fn learning_curve_png(records: &[UpdateRecord]) -> Result<Vec<u8>, String> {
    let curve = LearningCurve::of(records);
    let chart = Chart {
        width_px: 900,
        height_px: 420,
        x_range: (0.0, curve.max_env_steps as f64),
        y_range: (0.0, 1.0),
        series: vec![
            Series { points: curve.train_success, colour: TRAIN_SR, mark: Mark::Line },
            Series { points: curve.train_spl, colour: TRAIN_SPL, mark: Mark::Line },
            Series { points: curve.val_spl, colour: VAL_SPL, mark: Mark::LineAndDots },
        ],
        hlines: Vec::new(),
        vlines: Vec::new(),
        x_label: steps_label,
        y_label: fraction_label,
    };
    let legend = [("TRAIN SR", TRAIN_SR), ("TRAIN SPL", TRAIN_SPL), ("VALIDATION SPL", VAL_SPL)];
    let pixmap = with_legend(chart.draw().map_err(|e| e.to_string())?, &legend).map_err(|e| e.to_string())?;
    pixmap.encode_png().map_err(|e| e.to_string())
}

/// Draws the curves of `records` into a PNG at `path` (written atomically).
pub fn learning_curve(records: &[UpdateRecord], path: &Path) -> Result<(), String> {
    let png = learning_curve_png(records)?;
    crate::checkpoint::write_atomic(path, &png).map_err(|e| e.to_string())
}

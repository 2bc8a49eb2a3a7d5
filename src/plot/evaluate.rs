//! `irmodel evaluate --png`: the reliability diagram of one or more models
//! (observed fraction occupied against the mean prediction, per bin of p;
//! the diagonal is perfect calibration) and, per model, its error map over
//! the local disc (each cell's MSE, white 0 to dark red ≥ 0.15; cells
//! inside the body grey), robot frame, heading to the right.

use super::local_maps::{draw_disc, grid_png};
use super::{draw_legend, xy_chart, Canvas, DrawResult, PALETTE};
use crate::model::{LocalMapSpec, Report};
use crate::support::error::Result;
use crate::world::geometry::Vec2;
use plotters::prelude::*;
use std::path::Path;

/// MSE at which the error map's colour saturates.
const MSE_SCALE: f64 = 0.15;

/// One evaluated model: its label, report and per-cell MSE.
pub struct Evaluated<'a> {
    pub label: &'a str,
    pub report: &'a Report,
    /// Each cell (robot frame) and its MSE (None: inside the body).
    pub cells: &'a [(Vec2, Option<f64>)],
}

/// White (0) to dark red (≥ [`MSE_SCALE`]); NaN (no score) light grey.
fn heat(mse: f64) -> RGBColor {
    if mse.is_nan() {
        return RGBColor(200, 200, 200);
    }
    let t = (mse / MSE_SCALE).clamp(0.0, 1.0);
    let lerp = |a: f64, b: f64| (a + (b - a) * t).round() as u8;
    RGBColor(lerp(255.0, 150.0), lerp(255.0, 0.0), lerp(255.0, 0.0))
}

fn reliability(area: &Canvas, models: &[Evaluated]) -> DrawResult {
    let mut c = xy_chart(
        area,
        "reliability",
        0.0..1.0,
        0.0..1.0,
        ("mean predicted P(occupied)", "fraction occupied"),
    )?;
    c.draw_series(std::iter::once(PathElement::new(
        vec![(0.0, 0.0), (1.0, 1.0)],
        BLACK.mix(0.4).stroke_width(1),
    )))?;
    for (k, m) in models.iter().enumerate() {
        let colour = PALETTE[k % PALETTE.len()];
        let pts: Vec<(f64, f64)> = m
            .report
            .reliability
            .iter()
            .filter_map(|b| Some((b.mean_p?, b.observed?)))
            .collect();
        c.draw_series(LineSeries::new(pts.clone(), colour.stroke_width(2)))?
            .label(format!("{} (ECE {:.3})", m.label, m.report.overall.ece))
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 15, y)], colour.stroke_width(2))
            });
        c.draw_series(pts.iter().map(|p| Circle::new(*p, 3, colour.filled())))?;
    }
    draw_legend(&mut c, SeriesLabelPosition::LowerRight)
}

/// Writes the reliability diagram of `models` and each one's error map.
pub fn plot_evaluation(spec: &LocalMapSpec, models: &[Evaluated], path: &Path) -> Result<()> {
    let title = format!("reliability | MSE per cell: white 0 … dark red ≥ {MSE_SCALE}");
    grid_png(
        path,
        &title,
        1 + models.len(),
        1 + models.len(),
        |k, area| {
            if k == 0 {
                return reliability(area, models);
            }
            let m = &models[k - 1];
            let cells: Vec<Vec2> = m.cells.iter().map(|c| c.0).collect();
            let mse: Vec<f64> = m.cells.iter().map(|c| c.1.unwrap_or(f64::NAN)).collect();
            let title = format!(
                "{}: MSE {:.4} (R = {} mm)",
                m.label,
                m.report.overall.mse,
                spec.radius_m * 1000.0
            );
            draw_disc(area, &title, spec, &cells, &mse, 0.0, heat)
        },
    )
}

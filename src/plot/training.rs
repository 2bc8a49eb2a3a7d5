//! The training curve of the inverse sensor model: block MSE against the
//! step (log scale: log10 drawn on a linear axis, labelled in MSE), with
//! the stopping target (paper Sec. 4: 0.03).

use super::{font, render_png, Canvas, PALETTE};
use crate::support::error::Result;
use plotters::prelude::*;
use std::path::Path;

/// Writes the curve `(step, block MSE)` with a dashed line at `target`.
pub fn plot_training_curve(curve: &[(usize, f64)], target: f64, path: &Path) -> Result<()> {
    let pts: Vec<(f64, f64)> = curve
        .iter()
        .filter(|(_, m)| m.is_finite() && *m > 0.0)
        .map(|(s, m)| (*s as f64, m.log10()))
        .collect();
    let x_max = pts.last().map_or(1.0, |p| p.0).max(1.0);
    let t = target.max(1e-6).log10();
    let lo = pts.iter().map(|p| p.1).fold(t, f64::min) - 0.15;
    let hi = pts.iter().map(|p| p.1).fold(t, f64::max) + 0.15;
    render_png(path, 900, 550, |root: &Canvas| {
        let mut c = ChartBuilder::on(root)
            .caption(
                "inverse sensor model: MSE of each random block of D samples",
                font(18),
            )
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(0.0..x_max * 1.02, lo..hi)?;
        c.configure_mesh()
            .x_desc("training step (one sample each)")
            .y_desc("block MSE")
            .label_style(font(12))
            .y_labels(8)
            .x_label_formatter(&|v| format!("{v:.0}"))
            .y_label_formatter(&|v| format!("{:.3}", 10f64.powf(*v)))
            .draw()?;
        c.draw_series(LineSeries::new(pts.clone(), PALETTE[0].stroke_width(2)))?
            .label("block MSE")
            .legend(|(x, y)| {
                PathElement::new(vec![(x, y), (x + 15, y)], PALETTE[0].stroke_width(2))
            });
        if target > 0.0 {
            let dashes = (0..60).map(|k| {
                let a = x_max * 1.02 * k as f64 / 60.0;
                PathElement::new(
                    vec![(a, t), (a + x_max * 1.02 / 120.0, t)],
                    PALETTE[1].stroke_width(2),
                )
            });
            c.draw_series(dashes)?
                .label(format!("target {target}"))
                .legend(|(x, y)| {
                    PathElement::new(vec![(x, y), (x + 15, y)], PALETTE[1].stroke_width(2))
                });
        }
        super::draw_legend(&mut c, SeriesLabelPosition::MiddleRight)?;
        Ok(())
    })
}

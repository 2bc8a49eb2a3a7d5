//! `irmodel plot ir-response`: the simulated reading against distance (a
//! white wall straight ahead) and against the incidence angle, per sensor.

use super::{render_png, xy_chart, Canvas, PALETTE};
use crate::robot::khepera::ir::IrSensors;
use crate::robot::khepera::N_SENSORS;
use plotters::prelude::*;
use std::path::Path;

/// Writes the two-panel IR response PNG.
pub fn plot_ir_response(sensors: &IrSensors, path: &Path) -> crate::Result<()> {
    render_png(path, 1200, 500, |root: &Canvas| {
        let (left, right) = root.split_horizontally(620);
        let mut c = xy_chart(
            &left,
            "IR reading vs distance to a white wall",
            0.0..70.0,
            0.0..1100.0,
            ("distance from the body edge (mm)", "reading (0–1023)"),
        )?;
        for (i, color) in PALETTE.iter().enumerate().take(N_SENSORS) {
            let color = *color;
            let pts: Vec<(f64, f64)> = (0..=700)
                .map(|k| k as f64 / 10.0)
                .map(|mm| (mm, sensors.wall_curve(i, mm / 1000.0, 0.0)))
                .collect();
            c.draw_series(LineSeries::new(pts, color.stroke_width(2)))?
                .label(format!("sensor {i}"))
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 15, y)], color.stroke_width(2))
                });
        }
        super::draw_legend(&mut c, SeriesLabelPosition::MiddleRight)?;
        let mut c = xy_chart(
            &right,
            "relative reading vs incidence angle (at d½)",
            -60.0..60.0,
            0.0..1.1,
            (
                "angle between sensor axis and wall normal (°)",
                "reading / reading at 0°",
            ),
        )?;
        for (i, color) in PALETTE.iter().enumerate().take(N_SENSORS) {
            let d = sensors.model.half_distance_mm[i] / 1000.0;
            let bg = sensors.model.background_mean;
            let peak = sensors.wall_curve(i, d, 0.0) - bg;
            let pts: Vec<(f64, f64)> = (-600..=600)
                .map(|k| k as f64 / 10.0)
                .map(|a| (a, (sensors.wall_curve(i, d, a) - bg) / peak))
                .collect();
            c.draw_series(LineSeries::new(pts, color.stroke_width(2)))?;
        }
        Ok(())
    })
}

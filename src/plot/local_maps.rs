//! Local maps of the inverse sensor model (the paper's Fig. 16): for test
//! positions, the network's local map beside the true one, each with the
//! outer circle (the local-map limit), the body outline and a line for the
//! heading. Panels are drawn in world orientation (north up), in mm around
//! the robot centre; white = free, black = occupied.

use super::{font, grey, render_png, Canvas, DrawResult};
use crate::model::{InverseSensorModel, LocalMapSpec};
use crate::robot::khepera::{IrReading, Pose, BODY_RADIUS};
use crate::support::error::{Error, Result};
use crate::world::arena::Arena;
use crate::world::geometry::Vec2;
use plotters::prelude::*;
use std::path::Path;

const PANEL_W: u32 = 260;
const PANEL_H: u32 = 280;
const TITLE_H: u32 = 40;

/// Draws one local map: `cells` (robot frame) with probabilities `p`,
/// turned by `heading` (rad); white free, black occupied.
fn draw_panel(
    area: &Canvas,
    title: &str,
    spec: &LocalMapSpec,
    cells: &[Vec2],
    p: &[f64],
    heading: f64,
) -> DrawResult {
    draw_disc(area, title, spec, cells, p, heading, grey)
}

/// Draws values over the cells of a local map (robot frame), each cell
/// filled with `colour(value)`, turned by `heading` (rad), with the outer
/// circle (the local-map limit), the body outline and the heading.
pub fn draw_disc(
    area: &Canvas,
    title: &str,
    spec: &LocalMapSpec,
    cells: &[Vec2],
    values: &[f64],
    heading: f64,
    colour: impl Fn(f64) -> RGBColor,
) -> DrawResult {
    let r = spec.radius_m * 1000.0;
    let lim = r * 1.05;
    let mut chart = ChartBuilder::on(area)
        .caption(title, font(12))
        .margin(6)
        .x_label_area_size(18)
        .y_label_area_size(30)
        .build_cartesian_2d(-lim..lim, -lim..lim)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_labels(5)
        .y_labels(5)
        .label_style(font(10))
        .draw()?;
    let half = spec.cell_m * 500.0;
    let corners = [(-half, -half), (half, -half), (half, half), (-half, half)];
    chart.draw_series(cells.iter().zip(values).map(|(c, v)| {
        let pts: Vec<(f64, f64)> = corners
            .iter()
            .map(|(dx, dy)| {
                let q = Vec2::new(c.x * 1000.0 + dx, c.y * 1000.0 + dy).rotate(heading);
                (q.x, q.y)
            })
            .collect();
        Polygon::new(pts, colour(*v).filled())
    }))?;
    let circle = |radius: f64| -> Vec<(f64, f64)> {
        (0..=96)
            .map(|k| {
                let a = k as f64 / 96.0 * std::f64::consts::TAU;
                (radius * a.cos(), radius * a.sin())
            })
            .collect()
    };
    chart.draw_series(std::iter::once(PathElement::new(
        circle(r),
        RED.stroke_width(2),
    )))?;
    chart.draw_series(std::iter::once(PathElement::new(
        circle(BODY_RADIUS * 1000.0),
        BLUE.mix(0.6).stroke_width(1),
    )))?;
    let tip = Vec2::from_angle(heading) * r;
    chart.draw_series(std::iter::once(PathElement::new(
        vec![(0.0, 0.0), (tip.x, tip.y)],
        BLUE.stroke_width(2),
    )))?;
    Ok(())
}

/// Draws `n` panels on a grid of `columns`, below a title; `panel(k, area)` draws panel k.
pub fn grid_png<F>(path: &Path, title: &str, n: usize, columns: usize, mut panel: F) -> Result<()>
where
    F: FnMut(usize, &Canvas) -> DrawResult,
{
    let columns = columns.clamp(1, n.max(1));
    let rows = n.div_ceil(columns).max(1);
    let (w, h) = (PANEL_W * columns as u32, PANEL_H * rows as u32 + TITLE_H);
    render_png(path, w, h, |root: &Canvas| {
        let (top, body) = root.split_vertically(TITLE_H);
        top.titled(title, font(16))?;
        for (k, area) in body
            .split_evenly((rows, columns))
            .iter()
            .enumerate()
            .take(n)
        {
            panel(k, area)?;
        }
        Ok(())
    })
}

/// Fig. 16 analogue: for each pose, the network's local map of its reading
/// beside the true local map from the arena (2 positions per row).
pub fn plot_local_maps(
    model: &InverseSensorModel,
    arena: &Arena,
    poses: &[Pose],
    readings: &[IrReading],
    path: &Path,
) -> Result<()> {
    if poses.len() != readings.len() || poses.is_empty() {
        return Err(Error::invalid(format!(
            "local maps: {} poses but {} readings (need the same number, at least 1)",
            poses.len(),
            readings.len()
        )));
    }
    let spec = model.spec();
    let cells = spec.cells();
    let maps: Vec<(Vec<f64>, Vec<f64>)> = poses
        .iter()
        .zip(readings)
        .map(|(pose, ir)| {
            let truth = cells
                .iter()
                .map(|c| f64::from(u8::from(arena.is_occupied(pose.to_world(*c)))))
                .collect();
            (model.predict(ir, &cells), truth)
        })
        .collect();
    let title = format!(
        "network local map | true local map, {} test positions in `{}` (R = {} mm, cells {} mm)",
        poses.len(),
        arena.name,
        spec.radius_m * 1000.0,
        spec.cell_m * 1000.0
    );
    grid_png(path, &title, 2 * poses.len(), 4, |k, area| {
        let (i, pose) = (k / 2, &poses[k / 2]);
        let (net, truth) = &maps[i];
        if k % 2 == 0 {
            let mse = net
                .iter()
                .zip(truth)
                .map(|(a, b)| (a - b).powi(2))
                .sum::<f64>()
                / net.len() as f64;
            draw_panel(
                area,
                &format!("#{} network (MSE {mse:.3})", i + 1),
                &spec,
                &cells,
                net,
                pose.theta,
            )
        } else {
            let label = format!(
                "#{} true ({:.0}, {:.0}) mm, {:.0}°",
                i + 1,
                pose.x * 1000.0,
                pose.y * 1000.0,
                pose.theta.to_degrees()
            );
            draw_panel(area, &label, &spec, &cells, truth, pose.theta)
        }
    })
}

/// Draws network local maps without ground truth (`irmodel local-map --png`),
/// in the robot frame (heading = +x, to the right).
pub fn plot_predicted_local_maps(
    spec: &LocalMapSpec,
    cells: &[Vec2],
    maps: &[(String, Vec<f64>)],
    path: &Path,
) -> Result<()> {
    // Short: a single panel is only 260 px wide.
    let title = format!("local maps, R = {} mm", spec.radius_m * 1000.0);
    grid_png(path, &title, maps.len(), 4, |k, area| {
        draw_panel(area, &maps[k].0, spec, cells, &maps[k].1, 0.0)
    })
}

//! `irmodel plot arena`: the arena, its obstacles and the training points.

use super::{font, render_png, Canvas, PALETTE};
use crate::robot::khepera::BODY_RADIUS;
use crate::world::arena::{Arena, Shape};
use crate::world::geometry::Vec2;
use plotters::prelude::*;
use std::path::Path;

/// Draws the arena's walls and obstacles on `area`, in metres, with an
/// optional caption; returns the chart so callers can add to it.
pub fn draw_arena_outline<DB: DrawingBackend>(
    chart: &mut ChartContext<
        '_,
        DB,
        Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
    >,
    arena: &Arena,
    style: ShapeStyle,
) -> std::result::Result<(), Box<dyn std::error::Error>>
where
    DB::ErrorType: 'static,
{
    let [w, h] = arena.size;
    chart.draw_series(std::iter::once(PathElement::new(
        vec![(0.0, 0.0), (w, 0.0), (w, h), (0.0, h), (0.0, 0.0)],
        style,
    )))?;
    for o in &arena.obstacles {
        chart.draw_series(std::iter::once(PathElement::new(outline(&o.shape), style)))?;
    }
    Ok(())
}

/// A closed ring of `n` + 1 points around a circle.
fn circle(center: Vec2, radius: f64, n: usize) -> Vec<(f64, f64)> {
    (0..=n)
        .map(|k| {
            let p = center + Vec2::from_angle(k as f64 / n as f64 * std::f64::consts::TAU) * radius;
            (p.x, p.y)
        })
        .collect()
}

/// The boundary of an obstacle as a closed ring of points.
fn outline(shape: &Shape) -> Vec<(f64, f64)> {
    match shape {
        Shape::Polygon(poly) => poly
            .iter()
            .chain(poly.first())
            .map(|p| (p.x, p.y))
            .collect(),
        Shape::Circle { center, radius } => circle(*center, *radius, 48),
    }
}

/// Writes a PNG of the arena with `points` (e.g. the training points) as robot outlines.
pub fn plot_arena(arena: &Arena, points: &[Vec2], path: &Path) -> crate::Result<()> {
    let [w, h] = arena.size;
    let px = 800u32;
    let height = ((px as f64) * h / w).round() as u32 + 60;
    render_png(path, px, height.max(300), |root: &Canvas| {
        let mut chart = ChartBuilder::on(root)
            .caption(
                format!("arena `{}` ({} × {} m)", arena.name, w, h),
                font(20),
            )
            .margin(10)
            .x_label_area_size(30)
            .y_label_area_size(40)
            .build_cartesian_2d(-0.02..w + 0.02, -0.02..h + 0.02)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc("x (m)")
            .y_desc("y (m)")
            .label_style(font(12))
            .draw()?;
        for o in &arena.obstacles {
            let fill = RGBColor(200, 200, 200).mix(o.reflectance).filled();
            chart.draw_series(std::iter::once(Polygon::new(outline(&o.shape), fill)))?;
        }
        draw_arena_outline(&mut chart, arena, BLACK.stroke_width(2))?;
        if !points.is_empty() {
            chart
                .draw_series(
                    points.iter().map(|p| {
                        PathElement::new(circle(*p, BODY_RADIUS, 24), PALETTE[0].mix(0.5))
                    }),
                )?
                .label(format!(
                    "{} training points (robot body outline)",
                    points.len()
                ))
                .legend(|(x, y)| Circle::new((x, y), 5, PALETTE[0]));
            chart.draw_series(
                points
                    .iter()
                    .map(|p| Circle::new((p.x, p.y), 2, PALETTE[1].filled())),
            )?;
            super::draw_legend(&mut chart, SeriesLabelPosition::UpperRight)?;
        }
        Ok(())
    })
}

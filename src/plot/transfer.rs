//! `experiment transfer`: skill on held-out robots by training regime, one
//! panel per target; per architecture, each robot's skill (small dots) and
//! the mean ± 95 % CI over robots (large dot and bar); the zero line is
//! the base rate.

use super::{draw_legend, font, render_png, xy_chart, DrawResult, PALETTE};
use crate::evaluation::stats::mean_ci95;
use crate::support::error::Result;
use plotters::prelude::*;
use std::path::Path;

/// One architecture's skills: per regime, one value per robot.
pub struct Series {
    pub label: String,
    pub skills: Vec<Vec<f64>>,
}

/// One target's panel.
pub struct Panel {
    pub title: String,
    pub series: Vec<Series>,
}

/// Draws the panels side by side over the `regimes` (x axis) into `path`.
pub fn plot_transfer(panels: &[Panel], regimes: &[&str], path: &Path) -> Result<()> {
    let width = 560 * panels.len().max(1) as u32;
    render_png(path, width, 460, |root| {
        let areas = root.split_evenly((1, panels.len().max(1)));
        for (panel, area) in panels.iter().zip(&areas) {
            draw_panel(area, panel, regimes)?;
        }
        Ok(())
    })
}

fn draw_panel(area: &super::Canvas, panel: &Panel, regimes: &[&str]) -> DrawResult {
    let all: Vec<f64> = panel
        .series
        .iter()
        .flat_map(|s| s.skills.iter().flatten().copied())
        .filter(|v| v.is_finite())
        .collect();
    // The skills' own range (a margin each side), so small gaps show.
    let lo = all.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = all.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let (lo, hi) = if lo.is_finite() {
        (lo - 0.05, hi + 0.05)
    } else {
        (-0.05, 0.05)
    };
    let n = regimes.len() as f64;
    let mut c = xy_chart(
        area,
        &panel.title,
        -0.5..n - 0.5,
        lo..hi,
        ("training regime", "skill vs the base rate"),
    )?;
    // Regime names under the axis (the mesh labels are numbers).
    for (k, name) in regimes.iter().enumerate() {
        c.draw_series(std::iter::once(Text::new(
            name.to_string(),
            (k as f64 - 0.3, lo + 0.02 * (hi - lo)),
            font(11),
        )))?;
    }
    c.draw_series(std::iter::once(PathElement::new(
        vec![(-0.5, 0.0), (n - 0.5, 0.0)],
        BLACK.mix(0.4).stroke_width(1),
    )))?;
    let m = panel.series.len().max(1) as f64;
    for (j, s) in panel.series.iter().enumerate() {
        let colour = PALETTE[j % PALETTE.len()];
        let dx = (j as f64 - (m - 1.0) / 2.0) * 0.2;
        for (k, v) in s.skills.iter().enumerate() {
            let x = k as f64 + dx;
            c.draw_series(
                v.iter()
                    .map(|y| Circle::new((x, *y), 2, colour.mix(0.5).filled())),
            )?;
            let (mean, half) = mean_ci95(v);
            if mean.is_finite() {
                if half.is_finite() {
                    c.draw_series(std::iter::once(PathElement::new(
                        vec![(x, mean - half), (x, mean + half)],
                        colour.stroke_width(2),
                    )))?;
                }
                let dot = Circle::new((x, mean), 5, colour.filled());
                if k == 0 {
                    c.draw_series(std::iter::once(dot))?
                        .label(s.label.clone())
                        .legend(move |(x, y)| Circle::new((x + 7, y), 5, colour.filled()));
                } else {
                    c.draw_series(std::iter::once(dot))?;
                }
            }
        }
    }
    draw_legend(&mut c, SeriesLabelPosition::UpperLeft)
}

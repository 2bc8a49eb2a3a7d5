//! `persistence.png`: wall recall against iterations (log axis), one panel
//! per pose source, one line per rule and prior (the paper's prior dashed),
//! with the 95 % CI of each checkpoint as a bar.

use super::{draw_legend, font, render_png, Canvas, DrawResult, PALETTE};
use plotters::prelude::*;
use std::path::Path;

/// One rule under one prior and pose: (iterations, mean, CI half-width) per checkpoint.
#[derive(Clone, Debug, PartialEq)]
pub struct Curve {
    pub label: String,
    /// The prior's label (`paper` is drawn dashed).
    pub prior: String,
    /// The pose source (one panel each).
    pub pose: String,
    pub points: Vec<(f64, f64, f64)>,
}

/// Draws `curves` into `path`.
pub fn plot_persistence(curves: &[Curve], title: &str, path: &Path) -> crate::Result<()> {
    let mut poses: Vec<&str> = Vec::new();
    for c in curves {
        if !poses.contains(&c.pose.as_str()) {
            poses.push(&c.pose);
        }
    }
    let panels = poses.len().max(1);
    render_png(path, 700 * panels as u32, 620, |root: &Canvas| {
        let (top, body) = root.split_vertically(36);
        top.titled(title, font(18))?;
        for (area, pose) in body.split_evenly((1, panels)).iter().zip(&poses) {
            let mine: Vec<&Curve> = curves.iter().filter(|c| c.pose == *pose).collect();
            panel(area, &mine, &format!("{pose} pose"))?;
        }
        Ok(())
    })
}

fn panel(area: &Canvas, curves: &[&Curve], caption: &str) -> DrawResult {
    let xs = curves.iter().flat_map(|c| c.points.iter().map(|p| p.0));
    let (lo, hi) = xs.fold((f64::INFINITY, 0.0f64), |a, x| (a.0.min(x), a.1.max(x)));
    let (lo, hi) = if lo.is_finite() && lo > 0.0 {
        (lo * 0.8, hi * 1.25)
    } else {
        (100.0, 20000.0)
    };
    let mut c = ChartBuilder::on(area)
        .caption(caption, font(15))
        .margin(10)
        .x_label_area_size(35)
        .y_label_area_size(50)
        .build_cartesian_2d((lo..hi).log_scale(), 0.0..1.0)?;
    c.configure_mesh()
        .x_desc("sensing iterations (log)")
        .y_desc("wall recall")
        .label_style(font(12))
        .draw()?;
    let mut methods: Vec<String> = Vec::new();
    for cv in curves {
        let method = cv.label.split(',').next().unwrap_or("").to_string();
        if !methods.contains(&method) {
            methods.push(method);
        }
    }
    for cv in curves {
        let method = cv.label.split(',').next().unwrap_or("");
        let k = methods.iter().position(|m| m == method).unwrap_or(0);
        let color = PALETTE[k % PALETTE.len()];
        let dashed = cv.prior == "paper";
        let pts: Vec<(f64, f64)> = cv
            .points
            .iter()
            .filter(|p| p.1.is_finite())
            .map(|p| (p.0, p.1))
            .collect();
        c.draw_series(cv.points.iter().filter(|p| p.1.is_finite()).map(|&(x, m, h)| {
            PathElement::new(vec![(x, m - h), (x, m + h)], color.mix(0.4))
        }))?;
        let style = ShapeStyle::from(color).stroke_width(2);
        let series = if dashed {
            c.draw_series(DashedLineSeries::new(pts.clone(), 6, 4, style))?
        } else {
            c.draw_series(LineSeries::new(pts.clone(), style))?
        };
        series.label(cv.label.clone()).legend(move |(x, y)| {
            PathElement::new(vec![(x, y), (x + 16, y)], color.stroke_width(2))
        });
        c.draw_series(pts.iter().map(|&p| Circle::new(p, 3, color.filled())))?;
    }
    draw_legend(&mut c, SeriesLabelPosition::LowerRight)
}

//! `frontier.png`: the P^−q frontier. Top: Σ Len against Σ α_d (mean over
//! seeds with 95 % CI bars on both axes), the pow:q points joined in q order
//! and labelled by q, tempered Bayes joined in w order, Bayes, J2, J5 and J6
//! marked. Bottom: each metric against q (log axis), Bayes (q → 0) as a
//! dashed line.

use super::{draw_legend, font, render_png, xy_chart, Canvas, DrawResult, PALETTE};
use crate::fusion::Rule;
use plotters::prelude::*;
use std::path::Path;

/// One rule on the frontier: its q (if it has one) and the mean and 95 %
/// CI half-width over seeds of each plotted metric.
#[derive(Clone, Debug, PartialEq)]
pub struct FrontierPoint {
    pub method: String,
    pub rule: Rule,
    pub q: Option<f64>,
    pub len: (f64, f64),
    pub alpha: (f64, f64),
    pub fitness: (f64, f64),
    pub augmented_occupancy: (f64, f64),
}

type Point = FrontierPoint;

/// Padded range of `v ± h` over the points.
fn span(vals: impl Iterator<Item = (f64, f64)>) -> std::ops::Range<f64> {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for (v, h) in vals {
        let h = if h.is_finite() { h } else { 0.0 };
        lo = lo.min(v - h);
        hi = hi.max(v + h);
    }
    if !lo.is_finite() {
        return 0.0..1.0;
    }
    let pad = ((hi - lo) * 0.08).max(1e-9);
    (lo - pad)..(hi + pad)
}

/// The family parameter a point is labelled with (q or w), if any.
type Label = fn(&Rule) -> Option<f64>;

/// One plotted metric of a point.
type Metric = fn(&Point) -> (f64, f64);

/// Draws `frontier.png` for the points of one λ.
pub fn plot_frontier(pts: &[FrontierPoint], title: &str, path: &Path) -> crate::Result<()> {
    render_png(path, 1200, 1100, |root: &Canvas| {
        let (top, bottom) = root.split_vertically(620);
        frontier_panel(&top, pts, title)?;
        let panels = bottom.split_evenly((1, 4));
        let metrics: [(&str, Metric); 4] = [
            ("Σ Len (m)", |p| p.len),
            ("Σ α_d", |p| p.alpha),
            ("fitness", |p| p.fitness),
            ("a_O", |p| p.augmented_occupancy),
        ];
        for (area, (name, f)) in panels.iter().zip(metrics) {
            metric_panel(area, pts, name, f)?;
        }
        Ok(())
    })
}

fn frontier_panel(area: &Canvas, pts: &[Point], title: &str) -> DrawResult {
    let xr = span(pts.iter().map(|p| p.len));
    let yr = span(pts.iter().map(|p| p.alpha));
    let mut c = xy_chart(
        area,
        title,
        xr,
        yr,
        ("Σ Len over the routes (m)", "Σ α_d (lower is safer)"),
    )?;
    let finite = |h: f64| if h.is_finite() { h } else { 0.0 };
    let bar = |p: &Point, color: RGBColor| {
        let ((x, hx), (y, hy)) = (p.len, p.alpha);
        let (hx, hy) = (finite(hx), finite(hy));
        vec![
            PathElement::new(vec![(x - hx, y), (x + hx, y)], color.mix(0.5)),
            PathElement::new(vec![(x, y - hy), (x, y + hy)], color.mix(0.5)),
        ]
    };
    let families: [(&str, RGBColor, Label); 2] = [
        ("pow:q (labelled by q)", PALETTE[0], |r| match r {
            Rule::Pow(q) => Some(*q),
            Rule::J2 => Some(1.0),
            _ => None,
        }),
        ("tempered Bayes (labelled by w)", PALETTE[2], |r| match r {
            Rule::TBayes(w) => Some(*w),
            Rule::Bayes { prior: 0.5 } => Some(1.0),
            _ => None,
        }),
    ];
    for (label, color, key) in families {
        let mut fam: Vec<(&Point, f64)> = pts
            .iter()
            .filter_map(|p| Some((p, key(&p.rule)?)))
            .collect();
        fam.sort_by(|a, b| a.1.total_cmp(&b.1));
        for (p, _) in &fam {
            c.draw_series(bar(p, color))?;
        }
        c.draw_series(LineSeries::new(
            fam.iter().map(|(p, _)| (p.len.0, p.alpha.0)),
            color,
        ))?
        .label(label)
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], color));
        c.draw_series(fam.iter().map(|(p, k)| {
            EmptyElement::at((p.len.0, p.alpha.0))
                + Circle::new((0, 0), 4, color.filled())
                + Text::new(format!("{k}"), (6, -14), font(11))
        }))?;
    }
    let marked: [(&str, Rule, RGBColor); 4] = [
        ("Bayes", Rule::Bayes { prior: 0.5 }, PALETTE[1]),
        ("J2 (q = 1)", Rule::J2, PALETTE[3]),
        ("J5", Rule::J5, PALETTE[4]),
        ("J6", Rule::J6, PALETTE[5]),
    ];
    for (label, rule, color) in marked {
        if let Some(p) = pts.iter().find(|p| p.rule == rule) {
            c.draw_series(bar(p, color))?;
            c.draw_series(std::iter::once(
                EmptyElement::at((p.len.0, p.alpha.0))
                    + Cross::new((0, 0), 9, color.stroke_width(3)),
            ))?
            .label(format!("{label} ({})", p.method))
            .legend(move |(x, y)| Cross::new((x + 8, y), 6, color.stroke_width(3)));
        }
    }
    draw_legend(&mut c, SeriesLabelPosition::UpperRight)
}

fn metric_panel(area: &Canvas, points: &[Point], name: &str, f: Metric) -> DrawResult {
    let mut pts: Vec<(f64, f64, f64)> = points
        .iter()
        .filter_map(|p| {
            let q = p.q?;
            (q > 0.0).then(|| {
                let (v, h) = f(p);
                (q, v, if h.is_finite() { h } else { 0.0 })
            })
        })
        .collect();
    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
    let bayes = points
        .iter()
        .find(|p| p.method == "bayes")
        .map_or(f64::NAN, |p| f(p).0);
    let yr = span(
        pts.iter()
            .map(|p| (p.1, p.2))
            .chain(std::iter::once((bayes, 0.0))),
    );
    let (qlo, qhi) = pts
        .iter()
        .fold((f64::INFINITY, 0.0f64), |a, p| (a.0.min(p.0), a.1.max(p.0)));
    let (qlo, qhi) = if qlo.is_finite() {
        (qlo * 0.8, qhi * 1.25)
    } else {
        (0.01, 10.0)
    };
    let mut c = ChartBuilder::on(area)
        .caption(format!("{name} vs q"), font(14))
        .margin(8)
        .x_label_area_size(30)
        .y_label_area_size(55)
        .build_cartesian_2d((qlo..qhi).log_scale(), yr)?;
    c.configure_mesh()
        .x_desc("q (log)")
        .label_style(font(11))
        .draw()?;
    let color = PALETTE[0];
    c.draw_series(
        pts.iter()
            .map(|&(q, v, h)| PathElement::new(vec![(q, v - h), (q, v + h)], color.mix(0.5))),
    )?;
    c.draw_series(LineSeries::new(pts.iter().map(|p| (p.0, p.1)), color))?;
    c.draw_series(
        pts.iter()
            .map(|p| Circle::new((p.0, p.1), 3, color.filled())),
    )?;
    if bayes.is_finite() {
        c.draw_series(LineSeries::new(
            vec![(qlo, bayes), (qhi, bayes)],
            PALETTE[1].mix(0.7),
        ))?;
    }
    Ok(())
}

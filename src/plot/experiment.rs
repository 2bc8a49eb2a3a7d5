//! Comparison plots of the experiments: Σ Len against Σ α_d, one point per
//! method and seed, so the trade-off between short and safe routes shows.

use super::{render_png, Canvas, PALETTE};
use plotters::prelude::*;
use std::path::Path;

/// Writes the length-vs-safety scatter of `pts`: (method, Σ Len, Σ α_d),
/// one point per map.
pub fn plot_length_vs_safety(
    pts: &[(&str, f64, f64)],
    title: &str,
    path: &Path,
) -> crate::Result<()> {
    let mut methods: Vec<&str> = Vec::new();
    for (m, _, _) in pts {
        if !methods.contains(m) {
            methods.push(m);
        }
    }
    let span = |f: fn(&(&str, f64, f64)) -> f64| {
        let lo = pts.iter().map(f).fold(f64::INFINITY, f64::min);
        let hi = pts.iter().map(f).fold(f64::NEG_INFINITY, f64::max);
        if lo.is_finite() {
            let pad = ((hi - lo) * 0.1).max(hi.abs() * 0.01).max(1e-9);
            (lo - pad)..(hi + pad)
        } else {
            0.0..1.0
        }
    };
    let (xr, yr) = (span(|p| p.1), span(|p| p.2));
    render_png(path, 800, 600, |root: &Canvas| {
        let mut c = super::xy_chart(
            root,
            title,
            xr,
            yr,
            ("Σ Len over the routes (m)", "Σ α_d (lower is safer)"),
        )?;
        for (i, m) in methods.iter().enumerate() {
            let color = PALETTE[i % PALETTE.len()];
            c.draw_series(
                pts.iter()
                    .filter(|p| p.0 == *m)
                    .map(|p| Circle::new((p.1, p.2), 6, color.filled())),
            )?
            .label(m.to_string())
            .legend(move |(x, y)| Circle::new((x, y), 5, color.filled()));
        }
        super::draw_legend(&mut c, SeriesLabelPosition::MiddleRight)?;
        Ok(())
    })
}

//! The text report of an assessment: the table a calibrated profile keeps
//! in its comments and `sweep check` prints.

use crate::calibration::assess::{Assessment, INFORMATIVE};

/// A fixed-width text table of an assessment (for profile comments and reports).
pub fn describe(a: &Assessment) -> String {
    let mut out = format!(
        "all rows: {} readings, {} informative (≥ {INFORMATIVE}): RMSE {:.1}, MAE {:.1} counts\n",
        a.overall.readings, a.overall.informative, a.overall.rmse, a.overall.mae
    );
    for t in &a.targets {
        let med = |k: usize| {
            t.median_crossing_error(k)
                .map_or("n/a".into(), |e| format!("{e:.2} mm"))
        };
        out.push_str(&format!(
            "{} ({} rows): MAE {:.1} counts; median |d@500 error| {}, |d@60 error| {}\n",
            t.target.label(),
            t.rows,
            t.residuals.mae,
            med(0),
            med(1)
        ));
        out.push_str("  sensor  bearing  d@500 meas/model   d@60 meas/model   MAE\n");
        for (i, s) in t.sensors.iter().enumerate() {
            let mm = |v: Option<f64>| v.map_or("  -  ".into(), |v| format!("{v:5.1}"));
            let [c5, c6] = s.crossings;
            out.push_str(&format!(
                "  {i}     {:7.1}   {} / {}      {} / {}     {:5.1}\n",
                s.best_bearing_deg,
                mm(c5.measured_mm),
                mm(c5.model_mm),
                mm(c6.measured_mm),
                mm(c6.model_mm),
                t.residuals.sensor_mae[i]
            ));
        }
    }
    out
}

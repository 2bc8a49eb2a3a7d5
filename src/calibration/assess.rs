//! How well a profile reproduces sweeps: residuals over all readings and
//! the informative ones, and per target and sensor the distances where the
//! reading crosses 500 and 60 at the sensor's best bearing, measured
//! (interpolated from the sweep) against the model's. Saturated and zero
//! readings are censored: they only count on the wrong side.

use crate::calibration::sweep::SweepRow;
use crate::calibration::target::{Scene, Target};
use crate::robot::khepera::ir::IrSensors;
use crate::robot::khepera::profile::IrProfile;
use crate::robot::khepera::{IR_MAX, N_SENSORS};

/// Reading levels whose crossing distances are reported (d@500, d@60).
pub const CROSSING_LEVELS: [f64; 2] = [500.0, 60.0];
/// A reading counts as informative when it or the model's is at least this.
pub const INFORMATIVE: f64 = 50.0;

/// Reading errors on informative readings (measured or modelled ≥ 50).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Residuals {
    pub readings: usize,
    pub informative: usize,
    pub rmse: f64,
    pub mae: f64,
    pub sensor_mae: [f64; N_SENSORS],
}

/// Distances (mm, from the body edge) where a sensor's reading crosses a
/// level at its best bearing, measured (interpolated from the sweep) and
/// modelled; `None` when the curve does not cross within the swept gaps.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Crossing {
    pub level: f64,
    pub measured_mm: Option<f64>,
    pub model_mm: Option<f64>,
}

impl Crossing {
    /// Model minus measured (mm), when both exist.
    pub fn error_mm(&self) -> Option<f64> {
        Some(self.model_mm? - self.measured_mm?)
    }
}

/// One sensor against one target.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SensorAssessment {
    /// The swept bearing at which this sensor reads the most (summed over gaps).
    pub best_bearing_deg: f64,
    /// One per [`CROSSING_LEVELS`].
    pub crossings: [Crossing; 2],
}

/// How a profile reproduces the rows of one target.
#[derive(Clone, Debug, PartialEq)]
pub struct TargetAssessment {
    pub target: Target,
    pub rows: usize,
    pub residuals: Residuals,
    pub sensors: [SensorAssessment; N_SENSORS],
}

impl TargetAssessment {
    /// Median over sensors of |model − measured| crossing distance, for level `k`.
    pub fn median_crossing_error(&self, k: usize) -> Option<f64> {
        let mut e: Vec<f64> = self
            .sensors
            .iter()
            .filter_map(|s| s.crossings[k].error_mm().map(f64::abs))
            .collect();
        if e.is_empty() {
            return None;
        }
        e.sort_by(f64::total_cmp);
        let n = e.len();
        Some(if n % 2 == 1 {
            e[n / 2]
        } else {
            0.5 * (e[n / 2 - 1] + e[n / 2])
        })
    }
}

/// How a profile reproduces a set of sweep rows: overall and per target.
#[derive(Clone, Debug, PartialEq)]
pub struct Assessment {
    pub overall: Residuals,
    pub targets: Vec<TargetAssessment>,
}

/// The noise-free model readings (mean + background, not clamped) of a scene.
pub fn model_readings(sensors: &IrSensors, scene: &Scene) -> [f64; N_SENSORS] {
    std::array::from_fn(|i| scene.mean_response(sensors, i) + sensors.model.background_mean)
}

/// The simulator's noise-free reading for a model value: rounded, 0–1023.
pub fn as_reading(v: f64) -> f64 {
    v.round().clamp(0.0, f64::from(IR_MAX))
}

/// Residual of a prediction against a measured reading, with 0 and 1023
/// read as censored ("≤ 0", "≥ 1023").
pub fn residual(y: u16, pred: f64) -> f64 {
    if y >= IR_MAX {
        (pred - f64::from(IR_MAX)).min(0.0)
    } else if y == 0 {
        pred.max(0.0)
    } else {
        pred - f64::from(y)
    }
}

fn residuals_of(rows: &[SweepRow], preds: &[[f64; N_SENSORS]]) -> Residuals {
    let (mut n, mut se, mut ae) = (0usize, 0.0, 0.0);
    let mut sensor = [(0usize, 0.0f64); N_SENSORS];
    for (r, p) in rows.iter().zip(preds) {
        for i in 0..N_SENSORS {
            let (y, sim) = (f64::from(r.ir[i]), as_reading(p[i]));
            if y.max(sim) >= INFORMATIVE {
                let e = sim - y;
                n += 1;
                se += e * e;
                ae += e.abs();
                sensor[i].0 += 1;
                sensor[i].1 += e.abs();
            }
        }
    }
    let mean = |s: f64, k: usize| if k == 0 { 0.0 } else { s / k as f64 };
    Residuals {
        readings: rows.len() * N_SENSORS,
        informative: n,
        rmse: mean(se, n).sqrt(),
        mae: mean(ae, n),
        sensor_mae: sensor.map(|(k, s)| mean(s, k)),
    }
}

/// The first distance at which the curve `(gap, reading)` (sorted by gap)
/// falls through `level`, linearly interpolated.
pub fn crossing(curve: &[(f64, f64)], level: f64) -> Option<f64> {
    curve.windows(2).find_map(|w| {
        let ((ga, ya), (gb, yb)) = (w[0], w[1]);
        (ya >= level && yb < level).then(|| ga + (ya - level) / (ya - yb) * (gb - ga))
    })
}

/// Distinct values, sorted.
pub fn distinct(mut v: Vec<f64>) -> Vec<f64> {
    v.sort_by(f64::total_cmp);
    v.dedup();
    v
}

/// The model's reading curve against gap for sensor `i` at `bearing_deg`,
/// every 0.05 mm over `[lo, hi]`.
pub fn model_curve(
    sensors: &IrSensors,
    target: Target,
    bearing_deg: f64,
    i: usize,
    lo: f64,
    hi: f64,
) -> Vec<(f64, f64)> {
    crate::calibration::sweep::steps(lo, hi, 0.05)
        .into_iter()
        .map(|g| (g, model_reading(sensors, target, g, bearing_deg, i)))
        .collect()
}

/// The simulator's noise-free reading of sensor `i` with `target` at
/// `gap_mm` and `bearing_deg` (rounded, 0–1023).
pub fn model_reading(
    sensors: &IrSensors,
    target: Target,
    gap_mm: f64,
    bearing_deg: f64,
    i: usize,
) -> f64 {
    let v =
        target.scene(gap_mm, bearing_deg).mean_response(sensors, i) + sensors.model.background_mean;
    as_reading(v)
}

/// The rows of one target, grouped in order of first appearance.
pub fn by_target(rows: &[SweepRow]) -> Vec<(Target, Vec<SweepRow>)> {
    let mut groups: Vec<(Target, Vec<SweepRow>)> = Vec::new();
    for r in rows {
        match groups.iter_mut().find(|(t, _)| *t == r.target) {
            Some((_, v)) => v.push(*r),
            None => groups.push((r.target, vec![*r])),
        }
    }
    groups
}

/// The swept bearing where sensor `i` reads the most, summed over gaps
/// (the lowest such bearing on ties).
pub fn best_bearing(rows: &[SweepRow], i: usize) -> f64 {
    let bearings = distinct(rows.iter().map(|r| r.bearing_deg).collect());
    let total = |b: f64| -> u64 {
        rows.iter()
            .filter(|r| r.bearing_deg == b)
            .map(|r| u64::from(r.ir[i]))
            .sum()
    };
    let mut best = (bearings[0], total(bearings[0]));
    for &b in &bearings[1..] {
        let t = total(b);
        if t > best.1 {
            best = (b, t);
        }
    }
    best.0
}

/// Measured `(gap, reading)` of sensor `i` at `bearing_deg`, sorted by gap
/// (readings at a repeated gap are averaged).
pub fn measured_curve(rows: &[SweepRow], bearing_deg: f64, i: usize) -> Vec<(f64, f64)> {
    let at: Vec<&SweepRow> = rows
        .iter()
        .filter(|r| r.bearing_deg == bearing_deg)
        .collect();
    distinct(at.iter().map(|r| r.gap_mm).collect())
        .into_iter()
        .map(|g| {
            let v: Vec<f64> = at
                .iter()
                .filter(|r| r.gap_mm == g)
                .map(|r| f64::from(r.ir[i]))
                .collect();
            (g, v.iter().sum::<f64>() / v.len() as f64)
        })
        .collect()
}

/// How `profile` reproduces `rows`: reading errors overall and per target,
/// and each sensor's crossing distances at its best bearing.
pub fn assess(profile: &IrProfile, rows: &[SweepRow]) -> Assessment {
    let sensors = IrSensors::new(profile.clone());
    let (mut all_rows, mut all_preds) = (Vec::new(), Vec::new());
    let mut targets = Vec::new();
    for (target, group) in by_target(rows) {
        let preds: Vec<[f64; N_SENSORS]> = group
            .iter()
            .map(|r| model_readings(&sensors, &r.scene()))
            .collect();
        let gaps = distinct(group.iter().map(|r| r.gap_mm).collect());
        let (lo, hi) = (gaps[0], gaps[gaps.len() - 1]);
        let sensor = |i: usize| {
            let b = best_bearing(&group, i);
            let measured = measured_curve(&group, b, i);
            let model = model_curve(&sensors, target, b, i, lo, hi);
            SensorAssessment {
                best_bearing_deg: b,
                crossings: CROSSING_LEVELS.map(|level| Crossing {
                    level,
                    measured_mm: crossing(&measured, level),
                    model_mm: crossing(&model, level),
                }),
            }
        };
        targets.push(TargetAssessment {
            target,
            rows: group.len(),
            residuals: residuals_of(&group, &preds),
            sensors: std::array::from_fn(sensor),
        });
        all_rows.extend(group);
        all_preds.extend(preds);
    }
    Assessment {
        overall: residuals_of(&all_rows, &all_preds),
        targets,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn censored_residuals_penalise_one_side_only() {
        assert_eq!(residual(1023, 1500.0), 0.0);
        assert_eq!(residual(1023, 1000.0), -23.0);
        assert_eq!(residual(0, -4.0), 0.0);
        assert_eq!(residual(0, 3.0), 3.0);
        assert_eq!(residual(500, 480.0), -20.0);
    }

    #[test]
    fn crossings_interpolate_the_first_fall() {
        let c = [
            (5.0, 1023.0),
            (10.0, 800.0),
            (15.0, 400.0),
            (20.0, 100.0),
            (25.0, 20.0),
        ];
        assert_eq!(crossing(&c, 500.0), Some(13.75));
        assert!((crossing(&c, 60.0).unwrap() - 22.5).abs() < 1e-12);
        assert_eq!(crossing(&c, 2000.0), None);
        assert_eq!(crossing(&c, 10.0), None);
    }
}

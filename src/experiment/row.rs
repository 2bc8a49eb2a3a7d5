//! The one metrics row. Every number an experiment reports about one map
//! and its routes is a [`Metric`]; [`COLUMNS`] is the one list of them (CSV
//! key, markdown header, decimals), in CSV order. Adding a metric is one
//! variant of [`Metric`] and one entry of [`COLUMNS`]: every results CSV,
//! and every markdown table that lists all metrics, follows.
//!
//! A [`ResultRow`] is one map of one seed (`table1.csv`, `table2.csv`); a
//! [`UnitRow`] adds where in a sweep the map comes from (its unit, regime
//! and base cost λ; `regimes.csv` and the shards' `rows.csv`).

use crate::evaluation::diagnostics::Diagnostics;
use crate::evaluation::metrics::{MapScores, RouteTotals};
use crate::mapping::config::{ExplorePolicy, PoseSource};
use crate::support::error::{Error, Result};
use crate::support::table::{self, Cell};
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use std::path::Path;

/// One reported quantity of a map and its routes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Metric {
    /// Σ Len over the routes (m).
    SumLen,
    /// Σ α_d over the routes (eq. 36).
    SumAlphaD,
    /// Eq. (34).
    Fitness,
    /// Eq. (35).
    AugmentedOccupancy,
    /// Share of B ∪ P observed ([`crate::evaluation::diagnostics`]).
    Coverage,
    UpdatesMedian,
    ConflictShare,
    FitnessObserved,
    /// Of the observed true perimeter cells, the share above 1/2.
    WallRecall,
    /// Of the observed true free cells, the share below 1/2.
    FreeAccuracy,
    CrossEntropy,
    RoutesThroughObstacles,
    RouteUnobservedShare,
    /// Start/goal pairs planned on.
    Routes,
    /// Routes the planner found.
    Found,
    /// Found routes whose body, swept along them, overlaps a true obstacle.
    Collide,
    /// Found routes the simulated robot drove to the goal without a collision.
    Arrived,
    /// Drives that ended against a wall.
    DriveCollided,
    /// Drives still under way at the time limit.
    TimedOut,
    /// Mean simulated time of the drives that arrived (s).
    DriveSeconds,
    /// Mean of each found route's length over the oracle's.
    LengthRatio,
    /// Median over the found routes of each one's smallest gap between the
    /// swept body and a true surface (m; negative: a collision).
    MinClearance,
}

/// How a metric is written: a real number, or a count (an integer).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    Real,
    Count,
}

/// A metric's column: its CSV key, markdown header and decimals.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Column {
    pub metric: Metric,
    pub key: &'static str,
    pub header: &'static str,
    /// Decimals in the markdown tables (a table may choose others).
    pub digits: usize,
    pub kind: Kind,
}

const fn column(
    metric: Metric,
    key: &'static str,
    header: &'static str,
    digits: usize,
    kind: Kind,
) -> Column {
    Column {
        metric,
        key,
        header,
        digits,
        kind,
    }
}

/// Every metric, in CSV order; `COLUMNS[m as usize].metric == m`.
pub const COLUMNS: [Column; 22] = [
    column(Metric::SumLen, "sum_len_m", "Σ Len (m)", 2, Kind::Real),
    column(Metric::SumAlphaD, "sum_alpha_d", "Σ α_d", 1, Kind::Real),
    column(Metric::Fitness, "fitness", "fitness", 4, Kind::Real),
    column(
        Metric::AugmentedOccupancy,
        "augmented_occupancy",
        "a_O",
        0,
        Kind::Real,
    ),
    column(Metric::Coverage, "coverage", "coverage", 3, Kind::Real),
    column(
        Metric::UpdatesMedian,
        "updates_median",
        "updates (median)",
        1,
        Kind::Real,
    ),
    column(
        Metric::ConflictShare,
        "conflict_share",
        "conflict share",
        3,
        Kind::Real,
    ),
    column(
        Metric::FitnessObserved,
        "fitness_observed",
        "fitness (observed)",
        4,
        Kind::Real,
    ),
    column(
        Metric::WallRecall,
        "wall_recall",
        "wall recall",
        3,
        Kind::Real,
    ),
    column(
        Metric::FreeAccuracy,
        "free_accuracy",
        "free accuracy",
        3,
        Kind::Real,
    ),
    column(
        Metric::CrossEntropy,
        "cross_entropy",
        "cross-entropy",
        4,
        Kind::Real,
    ),
    column(
        Metric::RoutesThroughObstacles,
        "routes_through_obstacles",
        "routes through obstacles",
        1,
        Kind::Count,
    ),
    column(
        Metric::RouteUnobservedShare,
        "route_unobserved_share",
        "route unobserved share",
        3,
        Kind::Real,
    ),
    column(Metric::Routes, "routes", "routes", 0, Kind::Count),
    column(Metric::Found, "found", "found", 1, Kind::Count),
    column(Metric::Collide, "collide", "collide", 1, Kind::Count),
    column(Metric::Arrived, "arrived", "arrived", 1, Kind::Count),
    column(
        Metric::DriveCollided,
        "drive_collided",
        "drive collided",
        1,
        Kind::Count,
    ),
    column(Metric::TimedOut, "timed_out", "timed out", 1, Kind::Count),
    column(
        Metric::DriveSeconds,
        "drive_s",
        "drive time (s)",
        1,
        Kind::Real,
    ),
    column(
        Metric::LengthRatio,
        "length_ratio",
        "length ratio",
        3,
        Kind::Real,
    ),
    column(
        Metric::MinClearance,
        "min_clearance_m",
        "min clearance (m)",
        4,
        Kind::Real,
    ),
];

impl Metric {
    /// Its column.
    pub fn column(self) -> &'static Column {
        &COLUMNS[self as usize]
    }
}

/// The paper's four numbers (Table 1 and 2): Σ Len, Σ α_d, fitness, a_O.
pub const PAPER_METRICS: [Metric; 4] = [
    Metric::SumLen,
    Metric::SumAlphaD,
    Metric::Fitness,
    Metric::AugmentedOccupancy,
];

/// The diagnostics (what the paper's numbers rest on).
pub const DIAGNOSTICS: [Metric; 9] = [
    Metric::Coverage,
    Metric::UpdatesMedian,
    Metric::ConflictShare,
    Metric::FitnessObserved,
    Metric::WallRecall,
    Metric::FreeAccuracy,
    Metric::CrossEntropy,
    Metric::RoutesThroughObstacles,
    Metric::RouteUnobservedShare,
];

/// The value of every metric of one map; `None` where it was not measured
/// (the route metrics of a map not planned on).
#[derive(Clone, Debug, PartialEq)]
pub struct Metrics([Option<f64>; COLUMNS.len()]);

impl Metrics {
    /// No metric measured.
    pub fn empty() -> Metrics {
        Metrics([None; COLUMNS.len()])
    }

    /// The metrics of a map from its scores and diagnostics; `totals` is
    /// `None` for a map not planned on (its route metrics stay empty).
    pub fn of_map(totals: Option<RouteTotals>, scores: &MapScores, d: &Diagnostics) -> Metrics {
        let planned = totals.is_some();
        let mut m = Metrics::empty();
        m.set(Metric::SumLen, totals.map(|t| t.sum_len_m));
        m.set(Metric::SumAlphaD, totals.map(|t| t.sum_alpha_d));
        m.set(Metric::Fitness, Some(scores.fitness));
        m.set(Metric::AugmentedOccupancy, Some(scores.augmented_occupancy));
        m.set(Metric::Coverage, Some(d.coverage));
        m.set(Metric::UpdatesMedian, Some(d.updates_median));
        m.set(Metric::ConflictShare, Some(d.conflict_share));
        m.set(Metric::FitnessObserved, Some(d.fitness_observed));
        m.set(Metric::WallRecall, Some(d.wall_recall));
        m.set(Metric::FreeAccuracy, Some(d.free_accuracy));
        m.set(Metric::CrossEntropy, Some(d.cross_entropy));
        m.set(
            Metric::RoutesThroughObstacles,
            planned.then_some(d.routes_through_obstacles as f64),
        );
        m.set(
            Metric::RouteUnobservedShare,
            planned.then_some(d.route_unobserved_share),
        );
        m
    }

    pub fn get(&self, metric: Metric) -> Option<f64> {
        self.0[metric as usize]
    }

    /// The route judgement of a map's `routes` pairs: routes, found,
    /// collide, length ratio and minimum clearance.
    pub fn set_judgement(&mut self, routes: usize, j: &crate::evaluation::routes::Judgement) {
        self.set(Metric::Routes, Some(routes as f64));
        self.set(Metric::Found, Some(j.found as f64));
        self.set(Metric::Collide, Some(j.collide as f64));
        self.set(Metric::LengthRatio, j.length_ratio);
        self.set(Metric::MinClearance, j.min_clearance_m);
    }

    pub fn set(&mut self, metric: Metric, value: Option<f64>) {
        self.0[metric as usize] = value;
    }

    /// The CSV cells, in [`COLUMNS`] order.
    fn cells(&self) -> impl Iterator<Item = Cell> + '_ {
        COLUMNS.iter().map(|c| match (self.get(c.metric), c.kind) {
            (None, _) => Cell::Empty,
            (Some(v), Kind::Real) => Cell::Real(v),
            (Some(v), Kind::Count) => Cell::Count(v as u64),
        })
    }

    /// The metrics of a CSV record read back (by column key); an error
    /// names the column.
    fn parse(fields: &HashMap<&str, &str>) -> std::result::Result<Metrics, String> {
        let mut m = Metrics::empty();
        for c in &COLUMNS {
            let s = field(fields, c.key)?;
            let v = if s.is_empty() {
                None
            } else {
                Some(match c.kind {
                    Kind::Real => s.parse::<f64>().map_err(|_| bad(c.key, s))?,
                    Kind::Count => s.parse::<u64>().map_err(|_| bad(c.key, s))? as f64,
                })
            };
            m.set(c.metric, v);
        }
        Ok(m)
    }

    /// The first metric that is NaN or infinite, if any.
    pub fn first_non_finite(&self) -> Option<(Metric, f64)> {
        COLUMNS.iter().find_map(|c| {
            self.get(c.metric)
                .filter(|v| !v.is_finite())
                .map(|v| (c.metric, v))
        })
    }
}

fn field<'a>(fields: &HashMap<&str, &'a str>, key: &str) -> std::result::Result<&'a str, String> {
    fields
        .get(key)
        .copied()
        .ok_or_else(|| format!("no `{key}` column"))
}

fn bad(key: &str, s: &str) -> String {
    format!("`{key}`: not a number: `{}`", s.escape_debug())
}

/// One map of one seed and the routes one planner found on it: the rule
/// (or method) it was fused with, the prior its readings were fused under
/// (`paper`, `model` or a number), the planner, the seed of its robot run,
/// and its metrics.
#[derive(Clone, Debug, PartialEq)]
pub struct ResultRow {
    pub method: String,
    pub prior: String,
    /// The planner its routes come from (`paper`, `costmap`; `none`).
    pub planner: String,
    pub seed: u64,
    pub metrics: Metrics,
}

impl ResultRow {
    pub fn get(&self, metric: Metric) -> Option<f64> {
        self.metrics.get(metric)
    }
}

/// One combination of the run axes: where in a sweep a row comes from.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Regime {
    pub calibrate_every: usize,
    pub iterations: usize,
    pub slip_scale: f64,
    pub pose: PoseSource,
    pub explore: ExplorePolicy,
}

/// One rule's map of one unit of a sweep, planned with one base cost λ.
#[derive(Clone, Debug, PartialEq)]
pub struct UnitRow {
    pub unit: usize,
    pub regime: Regime,
    pub base_cost: f64,
    pub row: ResultRow,
}

/// One unit's coverage curve: (iteration, share of the scored cells observed).
#[derive(Clone, Debug, PartialEq)]
pub struct CoverageCurve {
    pub unit: usize,
    pub regime: Regime,
    pub seed: u64,
    pub points: Vec<(usize, f64)>,
}

/// `coverage.csv` bytes: unit, explore, seed, iteration, coverage; one
/// line per sample, the units in order.
pub fn coverage_csv(path: &Path, curves: &[CoverageCurve]) -> Result<Vec<u8>> {
    let rows = curves.iter().flat_map(|c| {
        c.points.iter().map(move |&(it, share)| {
            vec![
                Cell::Count(c.unit as u64),
                Cell::Text(c.regime.explore.name().into()),
                Cell::Count(c.seed),
                Cell::Count(it as u64),
                Cell::Real(share),
            ]
        })
    });
    table::write_cells(
        path,
        &["unit", "explore", "seed", "iteration", "coverage"],
        rows,
    )
}

/// Reads `coverage.csv` back (a shard's) for the sweep's `units`: an error
/// names the file, the line and the column, or a unit the sweep lacks.
pub fn read_coverage(path: &Path, units: &[(Regime, u64)]) -> Result<Vec<CoverageCurve>> {
    let samples = table::read_records(path, |fields| {
        let count = |k: &str| -> std::result::Result<u64, String> {
            let s = field(fields, k)?;
            s.parse::<u64>().map_err(|_| bad(k, s))
        };
        let s = field(fields, "coverage")?;
        let share: f64 = s.parse().map_err(|_| bad("coverage", s))?;
        if !(0.0..=1.0).contains(&share) {
            return Err(format!("`coverage` must be in [0, 1], got {s}"));
        }
        let unit = usize::try_from(count("unit")?).map_err(|_| "`unit`: too large".to_string())?;
        if unit >= units.len() {
            return Err(format!(
                "`unit` {unit}: the sweep has {} units",
                units.len()
            ));
        }
        let it = usize::try_from(count("iteration")?)
            .map_err(|_| "`iteration`: too large".to_string())?;
        Ok((unit, it, share))
    })?;
    let mut out: Vec<CoverageCurve> = Vec::new();
    for (unit, it, share) in samples {
        match out.last_mut() {
            Some(c) if c.unit == unit => c.points.push((it, share)),
            _ => out.push(CoverageCurve {
                unit,
                regime: units[unit].0,
                seed: units[unit].1,
                points: vec![(it, share)],
            }),
        }
    }
    Ok(out)
}

/// A key column of a results CSV: its name and its cell of a row.
pub type Key<R> = (&'static str, fn(&R) -> Cell);

/// `table1.csv` and `table2.csv`: method, prior, planner, seed, then every metric.
pub const RESULT_KEYS: [Key<ResultRow>; 4] = [
    ("method", |r| Cell::Text(r.method.clone())),
    ("prior", |r| Cell::Text(r.prior.clone())),
    ("planner", |r| Cell::Text(r.planner.clone())),
    ("seed", |r| Cell::Count(r.seed)),
];

/// `regimes.csv` and a shard's `rows.csv`: the unit, its regime and λ,
/// method, prior, planner, seed, then every metric.
pub const UNIT_KEYS: [Key<UnitRow>; 11] = [
    ("unit", |r| Cell::Count(r.unit as u64)),
    ("calibrate_every", |r| {
        Cell::Count(r.regime.calibrate_every as u64)
    }),
    ("iterations", |r| Cell::Count(r.regime.iterations as u64)),
    ("slip_scale", |r| Cell::Real(r.regime.slip_scale)),
    ("pose", |r| Cell::Text(r.regime.pose.name().into())),
    ("explore", |r| Cell::Text(r.regime.explore.name().into())),
    ("base_cost", |r| Cell::Real(r.base_cost)),
    ("method", |r| Cell::Text(r.row.method.clone())),
    ("prior", |r| Cell::Text(r.row.prior.clone())),
    ("planner", |r| Cell::Text(r.row.planner.clone())),
    ("seed", |r| Cell::Count(r.row.seed)),
];

/// Rows as CSV bytes: the `keys` columns, then every metric of `metrics(row)`.
pub fn rows_csv<R>(
    path: &Path,
    rows: &[R],
    keys: &[Key<R>],
    metrics: fn(&R) -> &Metrics,
) -> Result<Vec<u8>> {
    let mut header: Vec<&str> = keys.iter().map(|k| k.0).collect();
    header.extend(COLUMNS.iter().map(|c| c.key));
    let records = rows.iter().map(|r| {
        keys.iter()
            .map(|k| (k.1)(r))
            .chain(metrics(r).cells())
            .collect::<Vec<Cell>>()
    });
    table::write_cells(path, &header, records)
}

/// `table1.csv`/`table2.csv` bytes.
pub fn result_csv(path: &Path, rows: &[ResultRow]) -> Result<Vec<u8>> {
    rows_csv(path, rows, &RESULT_KEYS, |r| &r.metrics)
}

/// `regimes.csv`/`rows.csv` bytes.
pub fn unit_csv(path: &Path, rows: &[UnitRow]) -> Result<Vec<u8>> {
    rows_csv(path, rows, &UNIT_KEYS, |r| &r.row.metrics)
}

/// Reads unit rows back (a shard's `rows.csv`); an error names the file,
/// the line and the column.
pub fn read_unit_rows(path: &Path) -> Result<Vec<UnitRow>> {
    table::read_records(path, |fields| {
        let count = |k: &str| -> std::result::Result<u64, String> {
            let s = field(fields, k)?;
            s.parse::<u64>().map_err(|_| bad(k, s))
        };
        let real = |k: &str| -> std::result::Result<f64, String> {
            let s = field(fields, k)?;
            s.parse::<f64>().map_err(|_| bad(k, s))
        };
        let size = |k: &str| -> std::result::Result<usize, String> {
            usize::try_from(count(k)?).map_err(|_| format!("`{k}`: too large"))
        };
        Ok(UnitRow {
            unit: size("unit")?,
            regime: Regime {
                calibrate_every: size("calibrate_every")?,
                iterations: size("iterations")?,
                slip_scale: real("slip_scale")?,
                pose: field(fields, "pose")?
                    .parse()
                    .map_err(|e: Error| format!("`pose`: {e}"))?,
                explore: field(fields, "explore")?
                    .parse()
                    .map_err(|e: Error| format!("`explore`: {e}"))?,
            },
            base_cost: real("base_cost")?,
            row: ResultRow {
                method: field(fields, "method")?.to_string(),
                prior: field(fields, "prior")?.to_string(),
                planner: field(fields, "planner")?.to_string(),
                seed: count("seed")?,
                metrics: Metrics::parse(fields)?,
            },
        })
    })
}

/// Reads result rows back (`table1.csv`, `table2.csv`).
pub fn read_result_rows(path: &Path) -> Result<Vec<ResultRow>> {
    table::read_records(path, |fields| {
        let s = field(fields, "seed")?;
        Ok(ResultRow {
            method: field(fields, "method")?.to_string(),
            prior: field(fields, "prior")?.to_string(),
            planner: field(fields, "planner")?.to_string(),
            seed: s.parse::<u64>().map_err(|_| bad("seed", s))?,
            metrics: Metrics::parse(fields)?,
        })
    })
}

/// Rows that are not finite where they must be are refused: an error
/// names the file, the row's method and seed, and the metric.
pub fn check_finite(path: &Path, rows: &[UnitRow]) -> Result<()> {
    for r in rows {
        if let Some((m, v)) = r.row.metrics.first_non_finite() {
            // A share or median over an empty set is NaN by design.
            if matches!(
                m,
                Metric::UpdatesMedian
                    | Metric::ConflictShare
                    | Metric::FitnessObserved
                    | Metric::WallRecall
                    | Metric::FreeAccuracy
                    | Metric::RouteUnobservedShare
            ) && v.is_nan()
            {
                continue;
            }
            return Err(Error::format(
                path,
                format!(
                    "unit {}, {} seed {}: `{}` is {v}; a shard's rows must be finite",
                    r.unit,
                    r.row.method,
                    r.row.seed,
                    m.column().key
                ),
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(method: &str, seed: u64, len: Option<f64>, fitness: f64) -> ResultRow {
        let mut m = Metrics::empty();
        m.set(Metric::SumLen, len);
        m.set(Metric::SumAlphaD, len);
        m.set(Metric::Fitness, Some(fitness));
        m.set(Metric::AugmentedOccupancy, Some(10.0));
        m.set(Metric::Coverage, Some(0.5));
        m.set(Metric::UpdatesMedian, Some(3.0));
        m.set(Metric::ConflictShare, Some(0.25));
        m.set(Metric::FitnessObserved, Some(fitness));
        m.set(Metric::WallRecall, Some(0.6));
        m.set(Metric::FreeAccuracy, Some(0.97));
        m.set(Metric::CrossEntropy, Some(0.3));
        m.set(Metric::RoutesThroughObstacles, len.map(|_| 1.0));
        m.set(Metric::RouteUnobservedShare, len.map(|_| 0.1));
        ResultRow {
            method: method.into(),
            prior: "paper".into(),
            planner: "paper".into(),
            seed,
            metrics: m,
        }
    }

    #[test]
    fn columns_are_indexed_by_their_metric() {
        for (i, c) in COLUMNS.iter().enumerate() {
            assert_eq!(c.metric as usize, i, "{}", c.key);
        }
    }

    #[test]
    fn rows_round_trip_with_empty_route_columns() {
        let dir = tempfile::tempdir().unwrap();
        let rows = vec![
            row("bayes", 1, Some(1.5), 0.8),
            row("fuzzy-dombi", 1, None, 0.7),
        ];
        let p = dir.path().join("t.csv");
        crate::support::io::write_atomic(&p, &result_csv(&p, &rows).unwrap()).unwrap();
        let text = std::fs::read_to_string(&p).unwrap();
        assert!(
            text.starts_with(
                "method,prior,planner,seed,sum_len_m,sum_alpha_d,fitness,augmented_occupancy,\
                 coverage,updates_median,conflict_share,fitness_observed,wall_recall,\
                 free_accuracy,cross_entropy,routes_through_obstacles,route_unobserved_share,\
                 routes,found,collide,arrived,drive_collided,timed_out,drive_s,length_ratio,\
                 min_clearance_m\n"
            ),
            "{text}"
        );
        assert!(text.contains(
            "bayes,paper,paper,1,1.5,1.5,0.8,10.0,0.5,3.0,0.25,0.8,0.6,0.97,0.3,1,0.1,,,,,,,,,\n"
        ));
        assert!(
            text.contains(
                "fuzzy-dombi,paper,paper,1,,,0.7,10.0,0.5,3.0,0.25,0.7,0.6,0.97,0.3,,,,,,,,,,,\n"
            ),
            "{text}"
        );
        assert_eq!(read_result_rows(&p).unwrap(), rows);
    }

    #[test]
    fn unit_rows_round_trip_and_non_finite_rows_are_refused() {
        let dir = tempfile::tempdir().unwrap();
        let regime = Regime {
            calibrate_every: 50,
            iterations: 1000,
            slip_scale: 1.0,
            pose: PoseSource::Truth,
            explore: ExplorePolicy::Frontier,
        };
        let mut rows = vec![UnitRow {
            unit: 3,
            regime,
            base_cost: 0.01,
            row: row("j2", 4, Some(2.0), 0.9),
        }];
        let p = dir.path().join("rows.csv");
        crate::support::io::write_atomic(&p, &unit_csv(&p, &rows).unwrap()).unwrap();
        assert_eq!(read_unit_rows(&p).unwrap(), rows);
        assert!(check_finite(&p, &rows).is_ok());
        rows[0].row.metrics.set(Metric::Fitness, Some(f64::NAN));
        let e = check_finite(&p, &rows).unwrap_err().to_string();
        assert!(e.contains("`fitness`") && e.contains("rows.csv"), "{e}");
        std::fs::write(&p, "unit,method\n1,x\n").unwrap();
        let e = read_unit_rows(&p).unwrap_err().to_string();
        assert!(e.contains("line 2") && e.contains("calibrate_every"), "{e}");
    }
}

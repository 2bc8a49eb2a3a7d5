//! Work-size limits: the one place that checks how much memory or work an
//! input asks for *before* anything is allocated, so a hostile or mistyped
//! input (a PGM header of 2^32 × 2^32 pixels, `resolution = 1e-300`,
//! `iterations = 10^12`) is a one-line error instead of an abort.
//!
//! Every limit has a default that is generous for real use and can be
//! raised (or lowered) with an environment variable, read once by the
//! command layer ([`Limits::from_env`], [`install`]); library code asks
//! [`current`]. Exceeding a limit gives an error naming the quantity, the
//! value, the limit and the variable that raises it.
//!
//! | quantity | default | env variable | why this default |
//! |---|---|---|---|
//! | cells of one grid, raster or image | 2^26 = 67 108 864 | `IRMODEL_MAX_GRID_CELLS` | 8192² cells: a 400 m × 400 m building at 5 cm, or the 15 m × 20 m lab at 2.5 mm; one f64 layer is 512 MiB, and a run keeps a few layers (map, evidence, ideal map, distances) |
//! | cells of one local map | 2^20 = 1 048 576 | `IRMODEL_MAX_LOCAL_CELLS` | the default disc has 441 cells; 2^20 is R/cell ≈ 500, and one network call then needs 48 MiB of inputs |
//! | cell updates of one run (iterations × local cells, poses × sonars × cells) | 2^28 = 268 435 456 | `IRMODEL_MAX_UPDATES` | the paper's 1000 iterations × 441 cells is 441 000; a survey stores 16 bytes per update (4 GiB at the limit) |
//! | samples of one training MSE block | 2^22 = 4 194 304 | `IRMODEL_MAX_BLOCK` | 200× the default D = 20 000; 48 bytes of inputs per sample (200 MiB) |
//! | rows of a training set (points × rotations) | 2^24 = 16 777 216 | `IRMODEL_MAX_DATASET_ROWS` | 3000× the paper's 5616 poses; about 1 GiB of `poses.csv` |
//! | start/goal pairs of an experiment | 10 000 | `IRMODEL_MAX_PAIRS` | the paper plans 30; each pair costs up to 200 A* searches to draw |
//! | vertices of one polygon obstacle | 10 000 | `IRMODEL_MAX_POLYGON_VERTICES` | the self-intersection check is quadratic (5·10^7 edge pairs at the limit) |
//! | bytes of one input file | 2^28 = 256 MiB | `IRMODEL_MAX_INPUT_BYTES` | a 2^26-cell binary PGM with 16-bit pixels is 128 MiB |
//! | bytes of the arrays one run holds (all grid layers of all concurrent runs, a fit's Jacobian, a table's rows) | 2^30 = 1 GiB | `IRMODEL_MAX_MEMORY_BYTES` | a map run holds about 96 bytes per cell (11 M cells at the limit: the 1 m × 0.8 m arena at 0.27 mm); work that would not fit in a small machine's memory is refused before it starts, not aborted midway |
//! | seeds of one experiment | 10 000 | `IRMODEL_MAX_SEEDS` | the paper averages 5 runs, our experiments 5–10; each seed is a full robot run per regime |
//! | worker threads | 8 × the cores | `IRMODEL_MAX_THREADS` | more threads than cores only add stacks and switching; results never depend on the count |
//! | training samples of one run (steps × batch) | 2^30 ≈ 1.07 · 10^9 | `IRMODEL_MAX_TRAINING_SAMPLES` | 350× the default 3 · 10^6 online steps (about 9 h at 34 000 steps/s); the reference network's 256-sample Adam steps count 256 each |
//!
//! Ranges that are not about size but rule out meaningless values live
//! here too: [`RESOLUTION_M`] for any cell side, [`MAX_COORDINATE_M`] for
//! arena sizes, obstacle coordinates and map origins, and
//! [`MAX_HEADING_DEG`] for headings.

use crate::support::error::{Error, Result};
use std::fmt;
use std::ops::RangeInclusive;
use std::sync::OnceLock;

/// The cell sides (m) any grid may have: 0.1 mm to 10 m. Finer cells than
/// 0.1 mm are far below any IR or sonar resolution; coarser than 10 m
/// cannot show an obstacle the robots of this crate meet.
pub const RESOLUTION_M: RangeInclusive<f64> = 1e-4..=10.0;

/// Largest magnitude (m) of an arena size, obstacle coordinate or map
/// origin: 1000 km, far beyond any robot arena, and small enough that f64
/// keeps sub-nanometre precision and squared distances stay finite.
pub const MAX_COORDINATE_M: f64 = 1e6;

/// Largest magnitude of a heading (degrees): about 2800 turns, more than
/// any unwrapped odometry heading; beyond ~1e15 degrees f64 cannot even
/// tell headings a full turn apart, so sin/cos would be meaningless.
pub const MAX_HEADING_DEG: f64 = 1e6;

/// A quantity with a limit.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Quantity {
    GridCells,
    LocalCells,
    Updates,
    Block,
    DatasetRows,
    Pairs,
    PolygonVertices,
    InputBytes,
    MemoryBytes,
    Seeds,
    Threads,
    TrainingSamples,
}

impl Quantity {
    /// Every quantity, in the order of the table above.
    pub const ALL: [Quantity; 12] = [
        Quantity::GridCells,
        Quantity::LocalCells,
        Quantity::Updates,
        Quantity::Block,
        Quantity::DatasetRows,
        Quantity::Pairs,
        Quantity::PolygonVertices,
        Quantity::InputBytes,
        Quantity::MemoryBytes,
        Quantity::Seeds,
        Quantity::Threads,
        Quantity::TrainingSamples,
    ];

    /// The environment variable that sets this limit.
    pub fn env_var(self) -> &'static str {
        match self {
            Quantity::GridCells => "IRMODEL_MAX_GRID_CELLS",
            Quantity::LocalCells => "IRMODEL_MAX_LOCAL_CELLS",
            Quantity::Updates => "IRMODEL_MAX_UPDATES",
            Quantity::Block => "IRMODEL_MAX_BLOCK",
            Quantity::DatasetRows => "IRMODEL_MAX_DATASET_ROWS",
            Quantity::Pairs => "IRMODEL_MAX_PAIRS",
            Quantity::PolygonVertices => "IRMODEL_MAX_POLYGON_VERTICES",
            Quantity::InputBytes => "IRMODEL_MAX_INPUT_BYTES",
            Quantity::MemoryBytes => "IRMODEL_MAX_MEMORY_BYTES",
            Quantity::Seeds => "IRMODEL_MAX_SEEDS",
            Quantity::Threads => "IRMODEL_MAX_THREADS",
            Quantity::TrainingSamples => "IRMODEL_MAX_TRAINING_SAMPLES",
        }
    }

    /// The unit a value of this quantity is counted in.
    pub fn unit(self) -> &'static str {
        match self {
            Quantity::GridCells | Quantity::LocalCells => "cells",
            Quantity::Updates => "cell updates",
            Quantity::Block => "samples",
            Quantity::DatasetRows => "rows",
            Quantity::Pairs => "pairs",
            Quantity::PolygonVertices => "vertices",
            Quantity::InputBytes | Quantity::MemoryBytes => "bytes",
            Quantity::Seeds => "seeds",
            Quantity::Threads => "threads",
            Quantity::TrainingSamples => "samples",
        }
    }
}

/// The limits in force (see the module docs for the defaults and why).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Limits {
    pub grid_cells: u64,
    pub local_cells: u64,
    pub updates: u64,
    pub block: u64,
    pub dataset_rows: u64,
    pub pairs: u64,
    pub polygon_vertices: u64,
    pub input_bytes: u64,
    pub memory_bytes: u64,
    pub seeds: u64,
    pub threads: u64,
    pub training_samples: u64,
}

impl Default for Limits {
    fn default() -> Self {
        Limits {
            grid_cells: 1 << 26,
            local_cells: 1 << 20,
            updates: 1 << 28,
            block: 1 << 22,
            dataset_rows: 1 << 24,
            pairs: 10_000,
            polygon_vertices: 10_000,
            input_bytes: 1 << 28,
            memory_bytes: 1 << 30,
            seeds: 10_000,
            threads: 8 * cores().max(1),
            training_samples: 1 << 30,
        }
    }
}

/// A size that may have overflowed while it was computed (`None`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Size(pub Option<u128>);

impl fmt::Display for Size {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.0 {
            Some(v) => write!(f, "{v}"),
            None => write!(f, "more than {}", u128::MAX),
        }
    }
}

impl From<u64> for Size {
    fn from(v: u64) -> Self {
        Size(Some(u128::from(v)))
    }
}

impl From<usize> for Size {
    fn from(v: usize) -> Self {
        Size(Some(v as u128))
    }
}

impl Size {
    /// The product of some counts, `None` on overflow.
    pub fn product(factors: &[u64]) -> Size {
        Size(
            factors
                .iter()
                .try_fold(1u128, |acc, &f| acc.checked_mul(u128::from(f))),
        )
    }
}

impl Limits {
    /// The limit of `q`.
    pub fn get(&self, q: Quantity) -> u64 {
        match q {
            Quantity::GridCells => self.grid_cells,
            Quantity::LocalCells => self.local_cells,
            Quantity::Updates => self.updates,
            Quantity::Block => self.block,
            Quantity::DatasetRows => self.dataset_rows,
            Quantity::Pairs => self.pairs,
            Quantity::PolygonVertices => self.polygon_vertices,
            Quantity::InputBytes => self.input_bytes,
            Quantity::MemoryBytes => self.memory_bytes,
            Quantity::Seeds => self.seeds,
            Quantity::Threads => self.threads,
            Quantity::TrainingSamples => self.training_samples,
        }
    }

    fn slot(&mut self, q: Quantity) -> &mut u64 {
        match q {
            Quantity::GridCells => &mut self.grid_cells,
            Quantity::LocalCells => &mut self.local_cells,
            Quantity::Updates => &mut self.updates,
            Quantity::Block => &mut self.block,
            Quantity::DatasetRows => &mut self.dataset_rows,
            Quantity::Pairs => &mut self.pairs,
            Quantity::PolygonVertices => &mut self.polygon_vertices,
            Quantity::InputBytes => &mut self.input_bytes,
            Quantity::MemoryBytes => &mut self.memory_bytes,
            Quantity::Seeds => &mut self.seeds,
            Quantity::Threads => &mut self.threads,
            Quantity::TrainingSamples => &mut self.training_samples,
        }
    }

    /// The defaults, overridden by any `IRMODEL_MAX_*` variable that is
    /// set; a value that is not a positive integer is an error naming it.
    pub fn from_env() -> Result<Limits> {
        Limits::from_vars(|name| std::env::var(name).ok())
    }

    /// As [`Limits::from_env`], reading variables through `var`.
    pub fn from_vars(var: impl Fn(&str) -> Option<String>) -> Result<Limits> {
        let mut limits = Limits::default();
        for q in Quantity::ALL {
            if let Some(text) = var(q.env_var()) {
                let v = text
                    .trim()
                    .replace('_', "")
                    .parse::<u64>()
                    .ok()
                    .filter(|v| *v > 0)
                    .ok_or_else(|| {
                        Error::invalid(format!(
                            "{}=`{text}`: expected a positive integer ({})",
                            q.env_var(),
                            q.unit()
                        ))
                    })?;
                *limits.slot(q) = v;
            }
        }
        Ok(limits)
    }

    /// Checks that `value` (of `what`) is within the limit of `q` and
    /// returns it as a `usize` ready to allocate with.
    pub fn check(&self, q: Quantity, what: &str, value: impl Into<Size>) -> Result<usize> {
        self.within_limit(q, value.into())
            .map_err(|why| Error::invalid(format!("{what}: {why}")))
    }

    /// `value` as a `usize` if it is within the limit of `q`, else the
    /// message saying it is not (the value, the limit, the variable).
    fn within_limit(&self, q: Quantity, value: Size) -> std::result::Result<usize, String> {
        let limit = self.get(q);
        match value.0 {
            Some(v) if v <= u128::from(limit) && usize::try_from(v).is_ok() => Ok(v as usize),
            _ => Err(format!(
                "{value} {} exceeds the limit of {limit} (set {} to raise it)",
                q.unit(),
                q.env_var()
            )),
        }
    }

    /// Checks the bytes of the product of `factors` (cells × bytes per
    /// cell × concurrent runs, say) against the memory limit.
    pub fn memory(&self, what: &str, factors: &[u64]) -> Result<usize> {
        self.check(Quantity::MemoryBytes, what, Size::product(factors))
    }

    /// [`Limits::memory`] of a `width × height` grid whose run holds
    /// `bytes_per_cell` bytes of layers per cell; the error names `what`
    /// and the three factors.
    pub fn grid_memory(
        &self,
        what: &str,
        width: usize,
        height: usize,
        bytes_per_cell: u64,
    ) -> Result<usize> {
        self.memory(
            &format!("{what} ({width} × {height} cells × {bytes_per_cell} bytes per cell)"),
            &[width as u64, height as u64, bytes_per_cell],
        )
    }

    /// As [`Limits::check`], the error naming config field `field` (so the
    /// command layer can rename it to its flag), `detail` after it.
    pub fn check_field(
        &self,
        q: Quantity,
        field: &str,
        detail: &str,
        value: impl Into<Size>,
    ) -> Result<usize> {
        self.within_limit(q, value.into())
            .map_err(|why| Error::field(field, format!("{detail}{why}")))
    }

    /// Checks a `width × height` grid; returns the number of cells.
    pub fn grid(&self, what: &str, width: u64, height: u64) -> Result<usize> {
        if width == 0 || height == 0 {
            return Err(Error::invalid(format!(
                "{what}: {width} × {height} cells, expected at least 1 × 1"
            )));
        }
        self.check(
            Quantity::GridCells,
            &format!("{what} ({width} × {height})"),
            Size::product(&[width, height]),
        )
    }
}

/// The cores this process may use (1 if the system cannot tell).
pub fn cores() -> u64 {
    std::thread::available_parallelism().map_or(1, |n| n.get() as u64)
}

/// Checks a count of `q` given as `flag` (`--seeds`, `--threads`): at
/// least 1 and within the limit, before anything is listed or started;
/// returns it.
pub fn check_count(q: Quantity, flag: &str, n: usize) -> Result<usize> {
    if n == 0 {
        return Err(Error::invalid(format!("{flag} must be at least 1")));
    }
    current().check(q, flag, n)
}

static CURRENT: OnceLock<Limits> = OnceLock::new();

/// Sets the limits for the rest of the process (the command layer calls
/// this once, with [`Limits::from_env`]). Returns false if they were
/// already set or already read.
pub fn install(limits: Limits) -> bool {
    CURRENT.set(limits).is_ok()
}

/// The limits in force: those [`install`]ed, else the defaults.
pub fn current() -> &'static Limits {
    CURRENT.get_or_init(Limits::default)
}

/// How many cells of side `resolution` cover `extent` metres (rounded up,
/// with a 1e-9 tolerance so an exact multiple is not one cell too many),
/// or `None` if that is not a finite count below 2^53.
pub fn cells_along(extent: f64, resolution: f64) -> Option<u64> {
    let n = (extent / resolution - 1e-9).ceil();
    if n.is_nan() {
        return None;
    }
    count(n.max(0.0))
}

/// A non-negative finite float that is a whole count below 2^53, as an integer.
pub fn count(x: f64) -> Option<u64> {
    (0.0..9_007_199_254_740_992.0)
        .contains(&x)
        .then_some(x as u64)
}

/// Checks a cell side `value` (m) given as `field`.
pub fn check_resolution(field: &str, value: f64) -> Result<f64> {
    if value.is_finite() && RESOLUTION_M.contains(&value) {
        Ok(value)
    } else {
        Err(Error::field(
            field,
            format!(
                "must be a cell side in [{}, {}] m, got {value:?}",
                RESOLUTION_M.start(),
                RESOLUTION_M.end()
            ),
        ))
    }
}

/// `value` if it is finite and within ±`max`, else an error on `field` saying `what` it must be.
fn within(field: &str, value: f64, max: f64, what: &str) -> Result<f64> {
    if value.is_finite() && value.abs() <= max {
        Ok(value)
    } else {
        Err(Error::field(
            field,
            format!("must be {what}, got {value:?}"),
        ))
    }
}

/// Checks a coordinate or length `value` (m) given as `field`.
pub fn check_coordinate(field: &str, value: f64) -> Result<f64> {
    let what = format!("a finite number of metres within ±{MAX_COORDINATE_M}");
    within(field, value, MAX_COORDINATE_M, &what)
}

/// Checks a heading `value` (degrees) given as `field`.
pub fn check_heading_deg(field: &str, value: f64) -> Result<f64> {
    let what = format!("a finite heading within ±{MAX_HEADING_DEG} degrees (larger values lose the precision that makes sin/cos meaningful)");
    within(field, value, MAX_HEADING_DEG, &what)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_checks_overflow_and_limit() {
        let l = Limits::default();
        assert_eq!(l.grid("map", 200, 300).unwrap(), 60_000);
        let e = l.grid("PGM", 1 << 32, 1 << 32).unwrap_err().to_string();
        assert!(
            e.contains("18446744073709551616 cells")
                && e.contains("67108864")
                && e.contains("IRMODEL_MAX_GRID_CELLS"),
            "{e}"
        );
        let e = l.grid("PGM", u64::MAX, u64::MAX).unwrap_err().to_string();
        assert!(e.contains("cells exceeds"), "{e}");
        assert!(l.grid("map", 0, 3).is_err());
        let tiny = Limits {
            grid_cells: 100,
            ..l
        };
        assert!(tiny.grid("map", 10, 10).is_ok());
        assert!(tiny.grid("map", 10, 11).is_err());
        assert_eq!(Size::product(&[u64::MAX, u64::MAX, 2]), Size(None));
    }

    #[test]
    fn env_overrides_and_bad_values() {
        let l = Limits::from_vars(|k| (k == "IRMODEL_MAX_BLOCK").then(|| "1_000".into())).unwrap();
        assert_eq!(l.block, 1000);
        assert_eq!(l.grid_cells, Limits::default().grid_cells);
        for bad in ["0", "-1", "abc", "1e9", ""] {
            let e = Limits::from_vars(|k| (k == "IRMODEL_MAX_PAIRS").then(|| bad.into()))
                .unwrap_err()
                .to_string();
            assert!(e.contains("IRMODEL_MAX_PAIRS"), "{e}");
        }
    }

    #[test]
    fn float_counts_are_guarded() {
        assert_eq!(cells_along(1.0, 0.005), Some(200));
        assert_eq!(cells_along(1.0, 0.3), Some(4));
        assert_eq!(cells_along(1.0, 1e-300), None);
        assert_eq!(cells_along(f64::NAN, 0.1), None);
        assert_eq!(cells_along(1.0, 0.0), None);
        assert_eq!(count(-1.0), None);
        assert!(check_resolution("resolution", 0.0).is_err());
        assert!(check_resolution("resolution", f64::NAN).is_err());
        assert!(check_resolution("resolution", 1e300).is_err());
        assert!(check_resolution("resolution", 0.05).is_ok());
        assert!(check_heading_deg("theta", 1e308).is_err());
        assert!(check_heading_deg("theta", -720.0).is_ok());
        assert!(check_coordinate("size", 1e9).is_err());
    }
}

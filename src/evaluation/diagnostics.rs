//! Per-map diagnostics: what a map's scores rest on and where its routes go.
//!
//! Fitness (eq. 34) is averaged over every free and perimeter cell of the
//! ideal map, observed or not, so on a half-explored arena it mostly measures
//! coverage, which is the same under every rule. These numbers separate the
//! two: how much of B ∪ P the robot observed, how often, how much of it got
//! conflicting readings, eq. (34) on the observed cells alone, and whether
//! the routes cross true obstacles or unobserved space.
//!
//! "Observed" means fused at least once ([`CellCounters`]), whatever P the
//! cell holds; the cell sets B (free) and P (perimeter) are those of
//! eq. (34), inside cells excluded. Wall recall and free accuracy say on
//! which side of 1/2 the map puts the observed P and B cells.

use crate::evaluation::metrics::{cross_entropy, ideal_value};
use crate::fusion::CellCounters;
use crate::support::error::{Error, Result};
use crate::world::grid::{Grid, ProbabilityGrid};
use crate::world::ideal::CellClass;
use serde::{Deserialize, Serialize};

/// The diagnostics of one map and its routes, in the order of the CSV columns.
/// A share or median over an empty set is NaN.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Diagnostics {
    /// Fraction of the ideal map's B ∪ P cells updated at least once.
    pub coverage: f64,
    /// Median number of updates of the observed B ∪ P cells.
    pub updates_median: f64,
    /// Share of the observed B ∪ P cells that got readings with P > 1/2 and
    /// readings with P < 1/2.
    pub conflict_share: f64,
    /// Eq. (34) over the observed B ∪ P cells only.
    pub fitness_observed: f64,
    /// Wall recall: of the observed perimeter cells (P), the share the map
    /// puts above 1/2.
    pub wall_recall: f64,
    /// Free accuracy: of the observed free cells (B), the share the map
    /// puts below 1/2.
    pub free_accuracy: f64,
    /// Mean binary cross-entropy over B ∪ P, nats per cell
    /// ([`crate::evaluation::metrics::cross_entropy`]).
    pub cross_entropy: f64,
    /// Routes with at least one cell occupied in the true map (P or inside).
    pub routes_through_obstacles: usize,
    /// Route cells never observed, over all route cells (all routes pooled).
    pub route_unobserved_share: f64,
}

/// `part / whole`, NaN for an empty whole.
fn share(part: usize, whole: usize) -> f64 {
    if whole == 0 {
        f64::NAN
    } else {
        part as f64 / whole as f64
    }
}

/// The median of `values` (mean of the two middle ones for an even count),
/// NaN if empty. Reorders `values`.
pub fn median(values: &mut [u32]) -> f64 {
    let n = values.len();
    if n == 0 {
        return f64::NAN;
    }
    let (_, &mut hi, _) = values.select_nth_unstable(n / 2);
    if n % 2 == 1 {
        return f64::from(hi);
    }
    let lo = values[..n / 2].iter().copied().max().unwrap_or(hi);
    0.5 * (f64::from(lo) + f64::from(hi))
}

/// How many of `routes` enter a cell that is occupied in the true map.
pub fn routes_through_obstacles(routes: &[Vec<(usize, usize)>], ideal: &Grid<CellClass>) -> usize {
    routes
        .iter()
        .filter(|r| r.iter().any(|&(c, row)| ideal.get(c, row).is_occupied()))
        .count()
}

/// Coverage as a run goes: the share of the scored cells (B ∪ P) observed,
/// the same share as [`Diagnostics::coverage`], with the cells found once.
#[derive(Clone, Debug, PartialEq)]
pub struct CoverageTrack {
    scored: Vec<usize>,
}

impl CoverageTrack {
    pub fn new(ideal: &Grid<CellClass>) -> CoverageTrack {
        CoverageTrack {
            scored: (0..ideal.data.len())
                .filter(|&i| ideal_value(ideal.data[i]).is_some())
                .collect(),
        }
    }

    /// The share observed in `counters` (NaN when no cell is scored).
    ///
    /// # Panics
    /// If `counters` is of a smaller grid than the ideal map.
    pub fn share(&self, counters: &CellCounters) -> f64 {
        let seen = self
            .scored
            .iter()
            .filter(|&&i| counters.observed(i))
            .count();
        share(seen, self.scored.len())
    }
}

/// The diagnostics of `map` (built from the readings counted in `counters`)
/// and its `routes` against the true `ideal` map.
///
/// Errors if the three grids differ in size, or a route cell is off the grid.
pub fn diagnose(
    map: &ProbabilityGrid,
    ideal: &Grid<CellClass>,
    counters: &CellCounters,
    routes: &[Vec<(usize, usize)>],
) -> Result<Diagnostics> {
    let n = ideal.data.len();
    if map.data.len() != n || counters.len() != n || ideal.spec.len() != n {
        return Err(Error::invalid(format!(
            "cannot diagnose the map: {} map cells, {} counted cells, {} ideal cells",
            map.data.len(),
            counters.len(),
            n
        )));
    }
    let (mut scored, mut observed, mut conflicted) = (0usize, 0usize, 0usize);
    // (observed, right side of 1/2) for the perimeter and the free cells
    let (mut walls, mut free) = ((0usize, 0usize), (0usize, 0usize));
    let mut sq_err = 0.0;
    let mut updates = Vec::new();
    for (i, &class) in ideal.data.iter().enumerate() {
        let Some(target) = ideal_value(class) else {
            continue;
        };
        scored += 1;
        if !counters.observed(i) {
            continue;
        }
        observed += 1;
        conflicted += usize::from(counters.conflicted(i));
        updates.push(counters.updates(i));
        let p = map.data[i];
        sq_err += (p - target).powi(2);
        match class {
            CellClass::Perimeter => walls = (walls.0 + 1, walls.1 + usize::from(p > 0.5)),
            _ => free = (free.0 + 1, free.1 + usize::from(p < 0.5)),
        }
    }
    let spec = ideal.spec;
    let mut route_cells = 0usize;
    let mut unobserved = 0usize;
    for &(c, r) in routes.iter().flatten() {
        if c >= spec.width || r >= spec.height {
            return Err(Error::invalid(format!(
                "route cell ({c}, {r}) is outside the {}×{} map",
                spec.width, spec.height
            )));
        }
        route_cells += 1;
        unobserved += usize::from(!counters.observed(spec.index(c, r)));
    }
    Ok(Diagnostics {
        coverage: share(observed, scored),
        updates_median: median(&mut updates),
        conflict_share: share(conflicted, observed),
        fitness_observed: 1.0 - sq_err / observed as f64,
        wall_recall: share(walls.1, walls.0),
        free_accuracy: share(free.1, free.0),
        cross_entropy: cross_entropy(map, ideal),
        routes_through_obstacles: routes_through_obstacles(routes, ideal),
        route_unobserved_share: share(unobserved, route_cells),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::geometry::Vec2;
    use crate::world::grid::GridSpec;
    use CellClass::{Free as F, Inside as I, Perimeter as P};

    /// Rows bottom first:
    ///   row 2:  P P I
    ///   row 1:  F F P
    ///   row 0:  F F P
    fn ideal() -> Grid<CellClass> {
        Grid {
            spec: GridSpec {
                width: 3,
                height: 3,
                resolution: 0.1,
                origin: Vec2::new(0.0, 0.0),
            },
            data: vec![F, F, P, F, F, P, P, P, I],
        }
    }

    #[test]
    fn median_by_hand() {
        assert!(median(&mut []).is_nan());
        assert_eq!(median(&mut [7]), 7.0);
        assert_eq!(median(&mut [9, 1, 4]), 4.0);
        assert_eq!(median(&mut [9, 1, 4, 2]), 3.0);
        assert_eq!(median(&mut [5, 5, 1, 8, 5, 2]), 5.0);
    }

    #[test]
    fn diagnostics_by_hand() {
        let ideal = ideal();
        let mut counters = CellCounters::new(9);
        // cell 0 (F): 3 readings, both sides  -> observed, conflicted
        for p in [0.2, 0.8, 0.3] {
            counters.record(0, p);
        }
        // cell 1 (F): 1 reading               -> observed
        counters.record(1, 0.1);
        // cell 2 (P): 2 readings, one side    -> observed
        counters.record(2, 0.9);
        counters.record(2, 0.7);
        // cell 6 (P): 5 readings, both sides  -> observed, conflicted
        for p in [0.9, 0.9, 0.4, 0.9, 0.5] {
            counters.record(6, p);
        }
        // cell 8 (inside): observed but not scored
        counters.record(8, 0.9);
        // cells 3, 4, 5, 7 (F, F, P, P) never observed
        let map = Grid {
            spec: ideal.spec,
            data: vec![0.4, 0.1, 0.8, 0.5, 0.5, 0.5, 0.7, 0.5, 0.9],
        };
        // routes: (0,0)→(1,0)→(1,1)  all free, (1,1) unobserved;
        //         (1,0)→(2,1)→(2,2)  (2,1) is P and unobserved, (2,2) is inside
        let routes = vec![vec![(0, 0), (1, 0), (1, 1)], vec![(1, 0), (2, 1), (2, 2)]];
        let d = diagnose(&map, &ideal, &counters, &routes).unwrap();
        // B ∪ P = 8 cells; observed: 0, 1, 2, 6
        assert_eq!(d.coverage, 0.5);
        // updates 3, 1, 2, 5 -> median (2 + 3)/2
        assert_eq!(d.updates_median, 2.5);
        // conflicted: cells 0 and 6 of 4
        assert_eq!(d.conflict_share, 0.5);
        // eq. (34) on cells 0, 1 (targets 0) and 2, 6 (targets 1):
        // 1 − (0.16 + 0.01 + 0.04 + 0.09)/4 = 1 − 0.3/4 = 0.925
        assert!(
            (d.fitness_observed - 0.925).abs() < 1e-12,
            "{}",
            d.fitness_observed
        );
        assert_eq!(d.cross_entropy, cross_entropy(&map, &ideal));
        // observed P cells 2 (0.8) and 6 (0.7): both above 1/2;
        // observed B cells 0 (0.4) and 1 (0.1): both below
        assert_eq!((d.wall_recall, d.free_accuracy), (1.0, 1.0));
        // a wall cell at 0.45 is missed, a free cell at exactly 1/2 is not free
        let mut worse = map.clone();
        worse.data[6] = 0.45;
        worse.data[1] = 0.5;
        let d2 = diagnose(&worse, &ideal, &counters, &routes).unwrap();
        assert_eq!((d2.wall_recall, d2.free_accuracy), (0.5, 0.5));
        assert_eq!(d.routes_through_obstacles, 1);
        // route cells: 6, unobserved: (1,1) and (2,1) -> 2/6
        assert_eq!(d.route_unobserved_share, 2.0 / 6.0);
    }

    #[test]
    fn empty_sets_are_nan_and_sizes_are_checked() {
        let ideal = ideal();
        let blank = Grid::filled(ideal.spec, 0.5);
        let d = diagnose(&blank, &ideal, &CellCounters::new(9), &[]).unwrap();
        assert_eq!(d.coverage, 0.0);
        assert!(d.updates_median.is_nan() && d.conflict_share.is_nan());
        assert!(d.fitness_observed.is_nan() && d.route_unobserved_share.is_nan());
        assert!(d.wall_recall.is_nan() && d.free_accuracy.is_nan());
        assert_eq!(d.routes_through_obstacles, 0);
        assert!(diagnose(&blank, &ideal, &CellCounters::new(8), &[]).is_err());
        let off = vec![vec![(3, 0)]];
        let e = diagnose(&blank, &ideal, &CellCounters::new(9), &off).unwrap_err();
        assert!(e.to_string().contains("(3, 0)"), "{e}");
    }
}

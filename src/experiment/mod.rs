//! The paper's experiments: Table 1 (ultrasonic simulation) and Table 2
//! (Khepera IR mapping), with what they share: start/goal pairs in the true
//! free space, route evaluation on a built map, result rows, and the
//! renderer of their tables ([`report`]).

pub mod frontier;
pub mod regimes;
pub mod report;
pub mod sweep;
pub mod table1;
pub mod table2;

pub use report::read_rows;

use crate::arena::Arena;
use crate::error::{Error, Result};
use crate::geometry::Vec2;
use crate::grid::{Grid, GridSpec, ProbabilityGrid};
use crate::metrics::{perimeter_distances, safety, SAFETY_GAMMA};
use crate::planning::{astar, astar_with, route_length_m, Connectivity, PlanOptions};
use rand::Rng;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// One start/goal pair (world coordinates, m).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Pair {
    pub start: [f64; 2],
    pub goal: [f64; 2],
}

/// How start/goal pairs are drawn.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PairRules {
    /// How many pairs.
    pub count: usize,
    /// Free distance every start and goal keeps from the true obstacles (m).
    pub clearance_m: f64,
    /// Smallest straight-line distance between start and goal, as a fraction of the arena diagonal.
    pub min_separation: f64,
    /// The shortest collision-free route must be at least this many times the straight line.
    pub min_detour: f64,
}

/// Draws `rules.count` pairs reproducibly from `rng`: both ends in free space
/// with the given clearance, far apart, and such that the shortest route in
/// the true free space (cells closer than the clearance to an obstacle are
/// blocked) is a real detour.
pub fn generate_pairs<R: Rng>(
    arena: &Arena,
    spec: GridSpec,
    rules: &PairRules,
    rng: &mut R,
) -> Result<Vec<Pair>> {
    let ideal = arena.ideal_map(spec);
    let dist = perimeter_distances(&ideal);
    // Configuration space: μ = 1 (blocked) near obstacles, tiny elsewhere.
    let cspace = Grid {
        spec,
        data: ideal
            .data
            .iter()
            .zip(&dist.data)
            .map(|(c, d)| {
                if c.is_occupied() || *d < rules.clearance_m {
                    1.0
                } else {
                    0.01
                }
            })
            .collect(),
    };
    let free: Vec<usize> = (0..spec.len()).filter(|&i| cspace.data[i] < 1.0).collect();
    if free.is_empty() {
        return Err(Error::invalid(format!(
            "arena `{}`: no free cell with {} m clearance",
            arena.name, rules.clearance_m
        )));
    }
    let diag = arena.size[0].hypot(arena.size[1]);
    let opts = PlanOptions {
        conn: Connectivity::Eight,
        blocked_above: Some(0.5),
        ..Default::default()
    };
    let mut pairs = Vec::with_capacity(rules.count);
    let mut tries = 0;
    while pairs.len() < rules.count {
        tries += 1;
        if tries > 200 * rules.count.max(1) {
            return Err(Error::invalid(format!(
                "arena `{}`: found only {} of {} start/goal pairs that are far apart and need detours",
                arena.name,
                pairs.len(),
                rules.count
            )));
        }
        let a = spec.col_row(free[rng.random_range(0..free.len())]);
        let b = spec.col_row(free[rng.random_range(0..free.len())]);
        let (pa, pb) = (spec.center(a.0, a.1), spec.center(b.0, b.1));
        let straight = (pa - pb).norm();
        if straight < rules.min_separation * diag {
            continue;
        }
        let Ok(route) = astar_with(&cspace, a, b, &opts) else {
            continue; // not connected through free space
        };
        if route_length_m(&route, spec.resolution) < rules.min_detour * straight {
            continue;
        }
        pairs.push(Pair {
            start: [pa.x, pa.y],
            goal: [pb.x, pb.y],
        });
    }
    Ok(pairs)
}

/// Where an experiment's start/goal pairs come from (its `[pairs]` table;
/// each experiment has its own defaults).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PairsConfig {
    /// Number of pairs (30 in the paper).
    pub count: usize,
    /// Seed of the pair draw (independent of the experiment seeds).
    pub seed: u64,
    /// Free distance every start and goal keeps from the true obstacles (m).
    pub clearance_m: f64,
    /// Smallest start–goal distance, as a fraction of the arena diagonal.
    pub min_separation: f64,
    /// The shortest collision-free route must be at least this many times the straight line.
    pub min_detour: f64,
    /// Read the pairs from this JSON file (e.g. an earlier `pairs.json`) instead of drawing them.
    pub file: Option<PathBuf>,
}

impl PairsConfig {
    /// The drawing rules of [`generate_pairs`].
    pub fn rules(&self) -> PairRules {
        PairRules {
            count: self.count,
            clearance_m: self.clearance_m,
            min_separation: self.min_separation,
            min_detour: self.min_detour,
        }
    }

    /// Checks every setting; errors name the field (`pairs.count`, …).
    pub fn validate(&self) -> Result<()> {
        if self.count == 0 {
            return Err(Error::field("pairs.count", "must be at least 1"));
        }
        crate::limits::current().check(
            crate::limits::Quantity::Pairs,
            "`pairs.count`",
            self.count,
        )?;
        crate::error::require_non_negative("pairs.clearance_m", self.clearance_m)?;
        if !(0.0..1.0).contains(&self.min_separation) {
            return Err(Error::field(
                "pairs.min_separation",
                format!("must be in [0, 1), got {}", self.min_separation),
            ));
        }
        if !(self.min_detour >= 1.0 && self.min_detour.is_finite()) {
            return Err(Error::field(
                "pairs.min_detour",
                format!("must be >= 1, got {}", self.min_detour),
            ));
        }
        Ok(())
    }

    /// The start/goal pairs: read from `file` when given, else drawn by
    /// [`generate_pairs`] from stream `stream` of `seed`, so every seed and
    /// method of the experiment shares them.
    pub fn pairs(&self, arena: &Arena, spec: GridSpec, stream: u64) -> Result<Vec<Pair>> {
        match &self.file {
            Some(f) => {
                let pairs: Vec<Pair> = crate::io::read_json(f)?;
                if pairs.is_empty() {
                    return Err(Error::format(f, "no pairs in the file"));
                }
                Ok(pairs)
            }
            None => generate_pairs(
                arena,
                spec,
                &self.rules(),
                &mut crate::rng::rng_for(self.seed, stream),
            ),
        }
    }
}

/// The floor under μ when A* reads a map (`mu_floor`) is a probability.
pub fn check_mu_floor(mu_floor: f64) -> Result<()> {
    if (0.0..=1.0).contains(&mu_floor) {
        Ok(())
    } else {
        Err(Error::field(
            "mu_floor",
            format!("must be in [0, 1], got {mu_floor}"),
        ))
    }
}

/// The config list `field` is not empty and names each item once (a
/// duplicate would make a "± 0" interval out of copies).
pub fn check_unique<T: PartialEq>(
    field: &str,
    items: &[T],
    name: impl Fn(&T) -> String,
) -> Result<()> {
    if items.is_empty() {
        return Err(Error::field(field, "must list at least one method"));
    }
    match items
        .iter()
        .enumerate()
        .find(|(i, m)| items[..*i].contains(m))
    {
        Some((_, m)) => Err(Error::field(field, format!("lists `{}` twice", name(m)))),
        None => Ok(()),
    }
}

/// Σ Len and Σ α_d of the A* routes of `pairs` on a built map.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct RouteTotals {
    pub sum_len_m: f64,
    pub sum_alpha_d: f64,
}

/// The routes planned on `map` for `pairs` (cells, row 0 at the bottom).
pub fn plan_routes(
    map: &ProbabilityGrid,
    pairs: &[Pair],
    conn: Connectivity,
) -> Result<Vec<Vec<(usize, usize)>>> {
    let cell = |p: [f64; 2]| {
        map.spec
            .cell_of(Vec2::new(p[0], p[1]))
            .ok_or_else(|| Error::invalid(format!("point ({}, {}) is off the map", p[0], p[1])))
    };
    pairs
        .iter()
        .map(|pair| Ok(astar(map, cell(pair.start)?, cell(pair.goal)?, conn)?.cells))
        .collect()
}

/// Eq. (36) and route length summed over the routes; d_min is measured in
/// cells of the map (the paper's grids suggest this unit) to the nearest
/// perimeter cell of the TRUE map, given by `dist` (metres, from
/// [`perimeter_distances`] of the ideal map, computed once per experiment).
pub fn route_totals(routes: &[Vec<(usize, usize)>], dist: &Grid<f64>) -> RouteTotals {
    let res = dist.spec.resolution;
    let mut t = RouteTotals {
        sum_len_m: 0.0,
        sum_alpha_d: 0.0,
    };
    for cells in routes {
        let route = crate::planning::Route {
            cells: cells.clone(),
            cost: 0.0,
        };
        t.sum_len_m += route_length_m(&route, res);
        t.sum_alpha_d += safety(cells, dist, SAFETY_GAMMA, res);
    }
    t
}

/// One row of `table1.csv` / `table2.csv`: the paper's four numbers, then
/// the map's diagnostics ([`crate::diagnostics`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ResultRow {
    pub method: String,
    pub seed: u64,
    /// Empty for maps not planned on (the Dombi map of Table 1).
    pub sum_len_m: Option<f64>,
    pub sum_alpha_d: Option<f64>,
    pub fitness: f64,
    pub augmented_occupancy: f64,
    pub coverage: f64,
    pub updates_median: f64,
    pub conflict_share: f64,
    pub fitness_observed: f64,
    pub cross_entropy: f64,
    /// Empty for maps not planned on.
    pub routes_through_obstacles: Option<usize>,
    pub route_unobserved_share: Option<f64>,
}

impl ResultRow {
    /// A row from a map's scores and diagnostics; `totals` is `None` for a
    /// map not planned on (whose route diagnostics are then left empty).
    pub fn new(
        method: String,
        seed: u64,
        totals: Option<RouteTotals>,
        scores: &crate::metrics::MapScores,
        d: &crate::diagnostics::Diagnostics,
    ) -> ResultRow {
        let planned = totals.is_some();
        ResultRow {
            method,
            seed,
            sum_len_m: totals.map(|t| t.sum_len_m),
            sum_alpha_d: totals.map(|t| t.sum_alpha_d),
            fitness: scores.fitness,
            augmented_occupancy: scores.augmented_occupancy,
            coverage: d.coverage,
            updates_median: d.updates_median,
            conflict_share: d.conflict_share,
            fitness_observed: d.fitness_observed,
            cross_entropy: d.cross_entropy,
            routes_through_obstacles: planned.then_some(d.routes_through_obstacles),
            route_unobserved_share: planned.then_some(d.route_unobserved_share),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pairs_are_far_apart_free_and_need_detours() {
        let arena = Arena::load("khepera-maze").unwrap();
        let spec = arena.grid_spec(0.01, 2);
        let rules = PairRules {
            count: 5,
            clearance_m: 0.035,
            min_separation: 0.4,
            min_detour: 1.15,
        };
        let mut rng = crate::rng::rng_for(7, 20);
        let pairs = generate_pairs(&arena, spec, &rules, &mut rng).unwrap();
        assert_eq!(pairs.len(), 5);
        for p in &pairs {
            let (a, b) = (
                Vec2::new(p.start[0], p.start[1]),
                Vec2::new(p.goal[0], p.goal[1]),
            );
            assert!(arena.clearance(a) >= 0.03 && arena.clearance(b) >= 0.03);
            assert!((a - b).norm() >= 0.4 * 1.28);
        }
        let again = generate_pairs(&arena, spec, &rules, &mut crate::rng::rng_for(7, 20)).unwrap();
        assert_eq!(pairs, again);
    }
}

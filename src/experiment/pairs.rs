//! The start/goal pairs every map of an experiment is planned on: drawn
//! once in the true free space (far apart, needing detours) or read from a
//! file, and shared by every seed and rule.

use crate::evaluation::metrics::perimeter_distances;
use crate::planning::astar::{astar_with, route_length_m, Connectivity, PlanOptions};
use crate::planning::routes::{end_cell, Pair};
use crate::support::error::{Error, Result};
use crate::world::arena::Arena;
use crate::world::geometry::Vec2;
use crate::world::grid::{Grid, GridSpec};
use rand::Rng;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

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
        if route_length_m(&route.cells, spec.resolution) < rules.min_detour * straight {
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
        crate::support::limits::current().check(
            crate::support::limits::Quantity::Pairs,
            "`pairs.count`",
            self.count,
        )?;
        crate::support::error::require_non_negative("pairs.clearance_m", self.clearance_m)?;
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
                let pairs: Vec<Pair> = crate::support::io::read_json(f)?;
                if pairs.is_empty() {
                    return Err(Error::format(f, "no pairs in the file"));
                }
                crate::support::limits::current()
                    .check(
                        crate::support::limits::Quantity::Pairs,
                        "pairs",
                        pairs.len(),
                    )
                    .map_err(|e| Error::format(f, format!("`pairs.file`: {e}")))?;
                for (k, pair) in pairs.iter().enumerate() {
                    for (end, p) in [("start", pair.start), ("goal", pair.goal)] {
                        end_cell(spec, Some(arena), Vec2::new(p[0], p[1])).map_err(|why| {
                            Error::format(
                                f,
                                format!(
                                    "`pairs.file` pair {k}: the {end} ({}, {}) {why} (pairs written for another arena than `{}`?)",
                                    p[0], p[1], arena.name
                                ),
                            )
                        })?;
                    }
                }
                Ok(pairs)
            }
            None => generate_pairs(
                arena,
                spec,
                &self.rules(),
                &mut crate::support::rng::rng_for(self.seed, stream),
            ),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::geometry::Vec2;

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
        let mut rng = crate::support::rng::rng_for(7, 20);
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
        let again = generate_pairs(
            &arena,
            spec,
            &rules,
            &mut crate::support::rng::rng_for(7, 20),
        )
        .unwrap();
        assert_eq!(pairs, again);
    }
}

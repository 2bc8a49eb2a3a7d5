//! The routes of a set of start/goal pairs on one map: the one function
//! every experiment and command plans its routes with.

use super::astar::{astar_with, PlanOptions};
use crate::support::error::{Error, Result};
use crate::world::geometry::Vec2;
use crate::world::grid::ProbabilityGrid;
use serde::{Deserialize, Serialize};

/// One start/goal pair (world coordinates, m).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Pair {
    pub start: [f64; 2],
    pub goal: [f64; 2],
}

/// The A* routes of `pairs` on `map` under `opts` (cells, row 0 at the
/// bottom), in pair order. A point off the map is an error naming it.
pub fn plan_routes(
    map: &ProbabilityGrid,
    pairs: &[Pair],
    opts: &PlanOptions,
) -> Result<Vec<Vec<(usize, usize)>>> {
    let cell = |p: [f64; 2]| {
        map.spec
            .cell_of(Vec2::new(p[0], p[1]))
            .ok_or_else(|| Error::invalid(format!("point ({}, {}) is off the map", p[0], p[1])))
    };
    pairs
        .iter()
        .map(|pair| Ok(astar_with(map, cell(pair.start)?, cell(pair.goal)?, opts)?.cells))
        .collect()
}

//! `irmodel plan`: an A* route (eqs. 26–32) on a map, with its length and
//! safety α_d (eq. 36), printed as one JSON object.

use crate::world::arena::Arena;
use crate::world::ideal::{classify, CellClass};
use crate::support::error::{Error, Result};
use crate::world::geometry::Vec2;
use crate::world::grid::Grid;
use crate::world::ros_map::{load_map, LoadedMap};
use crate::evaluation::metrics::perimeter_distances;
use crate::evaluation::metrics::{safety, SAFETY_GAMMA};
use crate::planning::astar::{astar, route_length_m, Connectivity};
use clap::Args;
use std::path::{Path, PathBuf};

#[derive(Args)]
pub struct PlanArgs {
    /// The map (a ROS map.yaml; modes scale, trinary and raw are read).
    #[arg(long)]
    pub map: PathBuf,
    /// Start X,Y in metres (map frame).
    #[arg(long, allow_hyphen_values = true)]
    pub start: String,
    /// Goal X,Y in metres (map frame).
    #[arg(long, allow_hyphen_values = true)]
    pub goal: String,
    /// 4 or 8 neighbours.
    #[arg(long, default_value = "8")]
    pub connectivity: Connectivity,
    /// Arena whose true perimeter the safety α_d is measured to (default: the map's own occupied cells).
    #[arg(long)]
    pub arena: Option<String>,
}

/// The ideal map to measure safety against: the arena's (the map, read
/// from `path`, must cover the arena: [`crate::evaluation::coverage::check_covers`]),
/// or, without an arena, the map's own cells above its occupied threshold.
fn reference_ideal(map: &LoadedMap, path: &Path, arena: Option<&str>) -> Result<Grid<CellClass>> {
    match arena {
        Some(a) => {
            let arena = Arena::load(a)?;
            crate::evaluation::coverage::check_covers(&map.grid.spec, &arena)
                .map_err(|e| Error::format(path, e.to_string()))?;
            Ok(arena.ideal_map(map.grid.spec))
        }
        None => {
            let occupied: Vec<bool> = map
                .grid
                .data
                .iter()
                .map(|p| *p > map.occupied_thresh)
                .collect();
            Ok(classify(map.grid.spec, &occupied))
        }
    }
}

pub fn run(a: &PlanArgs) -> Result<()> {
    let map = load_map(&a.map)?;
    let ideal = reference_ideal(&map, &a.map, a.arena.as_deref())?;
    let spec = map.grid.spec;
    let locate = |label: &str, s: &str| -> Result<(usize, usize)> {
        let p = Vec2::parse(s)?;
        spec.cell_of(p).ok_or_else(|| {
            Error::invalid(format!(
                "{label} ({}, {}) is off the map, which covers [{}, {}] x [{}, {}]",
                p.x,
                p.y,
                spec.origin.x,
                spec.origin.x + spec.width as f64 * spec.resolution,
                spec.origin.y,
                spec.origin.y + spec.height as f64 * spec.resolution
            ))
        })
    };
    let (start, goal) = (locate("start", &a.start)?, locate("goal", &a.goal)?);
    let route = astar(&map.grid, start, goal, a.connectivity)?;
    let dist = perimeter_distances(&ideal);
    let alpha = safety(&route.cells, &dist, SAFETY_GAMMA);
    let cells: Vec<[usize; 2]> = route
        .cells
        .iter()
        .map(|&(c, r)| [c, spec.image_row(r)])
        .collect();
    let out = serde_json::json!({
        "cost": route.cost,
        "length_m": route_length_m(&route.cells, spec.resolution),
        "alpha_d": alpha,
        "alpha_d_unit": "grid cells",
        "connectivity": a.connectivity.to_string(),
        "cells": cells,
    });
    println!("{out}");
    Ok(())
}

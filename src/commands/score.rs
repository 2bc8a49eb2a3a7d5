//! `irmodel score`: a map's fitness (eq. 34), augmented occupancy (eq. 35)
//! and cross-entropy against an arena, beside the uninformed map's, as JSON.

use crate::support::error::{Error, Result};
use crate::world::arena::Arena;
use crate::world::ros_map::load_map;
use clap::Args;
use std::path::PathBuf;

#[derive(Args)]
pub struct ScoreArgs {
    /// The map (a ROS map.yaml).
    #[arg(long)]
    pub map: PathBuf,
    /// The arena it should show (built-in name or file).
    #[arg(long)]
    pub arena: String,
}

pub fn run(a: &ScoreArgs) -> Result<()> {
    let map = load_map(&a.map)?;
    crate::support::limits::current().grid_memory(
        &a.map.display().to_string(),
        map.grid.spec.width,
        map.grid.spec.height,
        crate::evaluation::metrics::SCORE_BYTES_PER_CELL,
    )?;
    let arena = Arena::load(&a.arena)?;
    crate::evaluation::coverage::check_covers(&map.grid.spec, &arena)
        .map_err(|e| crate::Error::format(&a.map, e.to_string()))?;
    let ideal = arena.ideal_map(map.grid.spec);
    let report = crate::evaluation::metrics::score_with_reference(&map.grid, &ideal)?;
    let json = serde_json::to_string_pretty(&report)
        .map_err(|e| Error::invalid(format!("cannot encode the scores: {e}")))?;
    super::stdout(&format!("{json}\n"))?;
    Ok(())
}

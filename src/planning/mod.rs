//! Route planning on the fused maps: A* on the probabilistic grid (paper
//! Sec. 3.2, eqs. 26–32), a navigation costmap after nav2's conventions and
//! A* on it, and the routes of a set of start/goal pairs under either.
//!
//! Files in dependency order: [`astar`] → [`costmap`] → [`routes`].

pub mod astar;
pub mod costmap;
pub mod routes;

/// Bytes `irmodel plan` holds per map cell (the map, the costmap, the
/// ideal map for judging, A*'s scores, parents and open set): 37 measured
/// on an 8.9 M-cell map (2026-12-17), rounded up.
pub const PLAN_BYTES_PER_CELL: u64 = 48;

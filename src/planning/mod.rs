//! Route planning on the fused maps: A* on the probabilistic grid (paper
//! Sec. 3.2, eqs. 26–32), a navigation costmap after nav2's conventions and
//! A* on it, and the routes of a set of start/goal pairs under either.
//!
//! Files in dependency order: [`astar`] → [`costmap`] → [`routes`].

pub mod astar;
pub mod costmap;
pub mod routes;

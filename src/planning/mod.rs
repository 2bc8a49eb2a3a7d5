//! Route planning on the fused maps: A* on the probabilistic grid (paper
//! Sec. 3.2, eqs. 26–32), and the routes of a set of start/goal pairs.
//!
//! Files in dependency order: [`astar`] → [`routes`].

pub mod astar;
pub mod routes;

//! The world the robots live in: plane geometry, grids and their ROS map
//! files, arenas (loaded from files, ray-cast, classified into the ideal map).
//!
//! Files in dependency order: [`geometry`] → [`grid`] → [`distance`] →
//! [`ros_map`] → [`arena`] → [`arena_file`] → [`ray_cast`] → [`ideal`].

pub mod arena;
pub mod arena_file;
pub mod distance;
pub mod geometry;
pub mod grid;
pub mod ideal;
pub mod ray_cast;
pub mod ros_map;

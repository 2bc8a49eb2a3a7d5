//! Calibration of the simulator to a real robot: sweep files (IR readings
//! measured before a wall or a cylinder at known gaps and bearings), the
//! geometry of their targets, how well an IR profile reproduces them, and
//! the least-squares fit of a profile and its standard errors.
//!
//! Files in dependency order: [`target`] → [`sweep`] → [`assess`] →
//! [`report`] → [`fit`].

pub mod assess;
pub mod fit;
pub mod report;
pub mod sweep;
pub mod target;

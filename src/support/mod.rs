//! Plumbing every layer uses, and no domain concept: the typed error,
//! work-size limits, atomic writes and bounded reads, output folders
//! written as a whole, CSV tables, the named random streams and the
//! progress observer.
//!
//! Files in dependency order: [`error`] → [`limits`] → [`paths`] → [`io`] →
//! [`staged`] → [`table`] → [`rng`] → [`progress`].

pub mod error;
pub mod io;
pub mod limits;
pub mod paths;
pub mod progress;
pub mod rng;
pub mod staged;
pub mod table;

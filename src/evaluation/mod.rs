//! How good a map and its routes are: the paper's metrics (eqs. 34–36)
//! with the distance transform they need, whether a map covers an arena,
//! and the diagnostics that say what the scores rest on.
//!
//! Files in dependency order: [`stats`] → [`metrics`] → [`coverage`] →
//! [`diagnostics`].

pub mod coverage;
pub mod diagnostics;
pub mod metrics;
pub mod stats;

//! # irmodel
//!
//! A neural inverse sensor model for the Khepera I robot's infrared sensors,
//! occupancy-grid mapping with Bayes and pseudo-information fusion, A* on
//! the probabilistic grid and the metrics of Asharif, Moshiri and
//! HoseinNezhad, "Sensor fusion by pseudo information measure: application
//! to a mobile robot", ISA Transactions 41 (2002) 283–301.
//!
//! ## Layers
//!
//! Each module uses only the modules listed before it (a test,
//! `tests/layering.rs`, reads `src/` and checks this list):
//!
//! <!-- layers -->
//! `error`, `limits`, `io`, `staged`, `rng`, `progress`, `geometry`, `grid`,
//! `arena`, `coverage`, `khepera`, `csvfields`, `sweep`, `calibrate`,
//! `dataset`, `dataset_import`, `model`, `fusion`, `mapping`, `planning`,
//! `metrics`, `diagnostics`, `sonar`, `experiment`, `plot`, `commands`
//! <!-- /layers -->
//!
//! The library proper ends with `experiment`: it prints nothing and knows
//! no command line. `plot` draws what the library produces; `commands` (one
//! file per subcommand) is the only layer that prints, draws progress bars
//! or decides policy, and `main.rs` only parses arguments.
//!
//! Fusing two agreeing readings with Bayes and with J2 (EQUATIONS.md §1):
//! ```
//! use irmodel::fusion::Rule;
//! let bayes = Rule::parse("bayes").unwrap().fuse(&[0.7, 0.7]).unwrap();
//! let j2 = Rule::parse("j2").unwrap().fuse(&[0.7, 0.7]).unwrap();
//! assert!((bayes - 0.84483).abs() < 1e-5 && (j2 - 0.80222).abs() < 1e-5);
//! ```

pub mod arena;
pub mod calibrate;
pub mod commands;
pub mod coverage;
pub mod csvfields;
pub mod dataset;
pub mod dataset_import;
pub mod diagnostics;
pub mod error;
pub mod experiment;
pub mod fusion;
pub mod geometry;
pub mod grid;
pub mod io;
pub mod khepera;
pub mod limits;
pub mod mapping;
pub mod metrics;
pub mod model;
pub mod planning;
pub mod plot;
pub mod progress;
pub mod rng;
pub mod sonar;
pub mod staged;
pub mod sweep;

pub use error::{Error, Result};

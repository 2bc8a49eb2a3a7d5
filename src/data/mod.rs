//! Training data: the dataset and its folder format, its generation in the
//! simulator, and sets recorded on a real robot at measured poses.
//!
//! Files in dependency order: [`dataset`] → [`generate`] → [`import`].

pub mod dataset;
pub mod generate;
pub mod import;

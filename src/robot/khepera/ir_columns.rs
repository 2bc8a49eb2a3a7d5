//! The eight IR reading columns `ir0…ir7` of CSV files (sweep files,
//! recorded readings), parsed with line-numbered errors.

use super::{IrReading, IR_MAX, N_SENSORS};
use crate::support::error::Result;
use crate::support::table::whole;
use std::path::Path;

/// The names of the eight reading columns, sensor 0 first.
pub const IR_COLUMNS: [&str; N_SENSORS] = ["ir0", "ir1", "ir2", "ir3", "ir4", "ir5", "ir6", "ir7"];

/// The eight readings `ir0..ir7` found at `columns` (their positions in the record).
pub fn readings(
    path: &Path,
    line: usize,
    fields: &csv::StringRecord,
    columns: &[usize; N_SENSORS],
) -> Result<IrReading> {
    let mut ir = [0u16; N_SENSORS];
    for (s, v) in ir.iter_mut().enumerate() {
        *v = whole(
            path,
            line,
            IR_COLUMNS[s],
            &fields[columns[s]],
            f64::from(IR_MAX),
        )? as u16;
    }
    Ok(ir)
}

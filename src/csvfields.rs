//! Line-numbered reading of small CSV tables (sweep files, recorded
//! readings): the header, the records, and field parsers whose errors name
//! the file, the line and the column.

use crate::error::{Error, Result};
use crate::khepera::{IrReading, IR_MAX, N_SENSORS};
use std::path::Path;

/// The names of the eight reading columns, sensor 0 first.
pub const IR_COLUMNS: [&str; N_SENSORS] = ["ir0", "ir1", "ir2", "ir3", "ir4", "ir5", "ir6", "ir7"];

/// A parsed table: the header's column names and each data record with
/// its line number (blank lines and `#` comment lines are skipped).
pub struct Table {
    pub header: Vec<String>,
    pub rows: Vec<(usize, Vec<String>)>,
}

/// Splits CSV `text` into a header and records; a record whose column
/// count differs from the header's is refused with its line.
pub fn parse_table(path: &Path, text: &str) -> Result<Table> {
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .comment(Some(b'#'))
        .trim(csv::Trim::All)
        .from_reader(text.as_bytes());
    let mut header: Option<Vec<String>> = None;
    let mut rows = Vec::new();
    for rec in reader.records() {
        let rec = rec.map_err(|e| {
            let line = e.position().map(|p| p.line()).unwrap_or(0);
            Error::format(path, format!("line {line}: {e}"))
        })?;
        let line = rec.position().map(|p| p.line() as usize).unwrap_or(0);
        let fields: Vec<String> = rec.iter().map(str::to_string).collect();
        match &header {
            None => header = Some(fields),
            Some(h) if fields.len() != h.len() => {
                return Err(Error::format(
                    path,
                    format!(
                        "line {line}: expected {} columns ({}), got {}",
                        h.len(),
                        h.join(","),
                        fields.len()
                    ),
                ))
            }
            Some(_) => rows.push((line, fields)),
        }
    }
    let header = header.ok_or_else(|| Error::format(path, "empty file: no header line"))?;
    Ok(Table { header, rows })
}

/// A finite number in column `name`.
pub fn number(path: &Path, line: usize, name: &str, s: &str) -> Result<f64> {
    s.parse::<f64>()
        .ok()
        .filter(|v| v.is_finite())
        .ok_or_else(|| {
            Error::format(
                path,
                format!(
                    "line {line}: `{name}` expects a finite number, got `{}`",
                    s.escape_debug()
                ),
            )
        })
}

/// An integer in `0..=max` in column `name` (written as `12` or `12.0`).
pub fn whole(path: &Path, line: usize, name: &str, s: &str, max: f64) -> Result<f64> {
    match s.parse::<f64>() {
        Ok(v) if v.fract() == 0.0 && (0.0..=max).contains(&v) => Ok(v),
        _ => Err(Error::format(
            path,
            format!(
                "line {line}: `{name}` expects an integer in 0..={max}, got `{}`",
                s.escape_debug()
            ),
        )),
    }
}

/// The eight readings `ir0..ir7` found at `columns` (their positions in the record).
pub fn readings(
    path: &Path,
    line: usize,
    fields: &[String],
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

//! CSV tables. Small input tables (sweep files, recorded readings) are read
//! line by line: the header, the records, and field parsers whose errors
//! name the file, the line and the column. Results are written as records
//! of [`Cell`]s and read back by column name.

use crate::support::error::{Error, Result};
use std::collections::HashMap;
use std::path::Path;

/// A table being read: the header's column names, then the data records
/// one at a time with their line numbers (blank lines and `#` comment
/// lines are skipped), so that reading holds one record, not the whole
/// table.
pub struct Table<'a> {
    pub header: Vec<String>,
    path: &'a Path,
    reader: csv::Reader<&'a [u8]>,
}

/// Reads CSV `text`'s header; [`Table::records`] gives the rest.
pub fn parse_table<'a>(path: &'a Path, text: &'a str) -> Result<Table<'a>> {
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .comment(Some(b'#'))
        .from_reader(text.as_bytes());
    let mut first = csv::StringRecord::new();
    let found = reader
        .read_record(&mut first)
        .map_err(|e| record_error(path, &e))?;
    if !found {
        return Err(Error::format(path, "empty file: no header line"));
    }
    Ok(Table {
        header: first.iter().map(|h| h.trim().to_string()).collect(),
        path,
        reader,
    })
}

fn record_error(path: &Path, e: &csv::Error) -> Error {
    let line = e.position().map(|p| p.line()).unwrap_or(0);
    Error::format(path, format!("line {line}: {e}"))
}

impl<'a> Table<'a> {
    /// The data records in file order, each with its line; a record whose
    /// column count differs from the header's is refused with its line.
    pub fn records(self) -> impl Iterator<Item = Result<(usize, csv::StringRecord)>> + 'a {
        let Table {
            header,
            path,
            reader,
        } = self;
        reader.into_records().map(move |rec| {
            let rec = rec.map_err(|e| record_error(path, &e))?;
            let line = rec.position().map(|p| p.line() as usize).unwrap_or(0);
            if rec.len() != header.len() {
                return Err(Error::format(
                    path,
                    format!(
                        "line {line}: expected {} columns ({}), got {}",
                        header.len(),
                        header.join(","),
                        rec.len()
                    ),
                ));
            }
            Ok((line, rec))
        })
    }
}

/// A finite number in column `name`.
pub fn number(path: &Path, line: usize, name: &str, s: &str) -> Result<f64> {
    s.trim()
        .parse::<f64>()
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
    match s.trim().parse::<f64>() {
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

/// One field of a results CSV, written as serde writes the same value (so
/// a row of cells gives the bytes a derived `Serialize` would).
#[derive(Clone, Debug, PartialEq)]
pub enum Cell {
    Text(String),
    Count(u64),
    Real(f64),
    /// An empty field (a value not measured).
    Empty,
}

impl serde::Serialize for Cell {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        match self {
            Cell::Text(t) => s.serialize_str(t),
            Cell::Count(n) => s.serialize_u64(*n),
            Cell::Real(v) => s.serialize_f64(*v),
            Cell::Empty => s.serialize_none(),
        }
    }
}

/// A CSV table as bytes: the header, then one line per record of cells.
pub fn write_cells(
    path: &Path,
    header: &[&str],
    records: impl Iterator<Item = Vec<Cell>>,
) -> Result<Vec<u8>> {
    let err = |e: csv::Error| Error::format(path, e.to_string());
    let mut w = csv::WriterBuilder::new()
        .has_headers(false)
        .from_writer(Vec::new());
    w.write_record(header).map_err(err)?;
    for r in records {
        w.serialize(&r).map_err(err)?;
    }
    w.into_inner()
        .map_err(|e| Error::format(path, e.to_string()))
}

/// Reads a CSV table with a header and hands every record to `parse` as
/// column name → field; a failure names the file and the line.
pub fn read_records<T>(
    path: &Path,
    parse: impl Fn(&HashMap<&str, &str>) -> std::result::Result<T, String>,
) -> Result<Vec<T>> {
    let text = crate::support::io::read_string(path)?;
    let mut r = csv::Reader::from_reader(text.as_bytes());
    let header = r
        .headers()
        .map_err(|e| Error::format(path, e.to_string()))?
        .clone();
    let mut out = Vec::new();
    for (i, rec) in r.records().enumerate() {
        let line = i + 2;
        let rec = rec.map_err(|e| Error::format(path, format!("line {line}: {e}")))?;
        let fields: HashMap<&str, &str> = header.iter().zip(rec.iter()).collect();
        out.push(parse(&fields).map_err(|m| Error::format(path, format!("line {line}: {m}")))?);
    }
    Ok(out)
}

//! Occupancy grids and the ROS `map_server` file format (`map.yaml` + PGM).
//!
//! Cell (col, row) covers `[origin.x + col·res, origin.x + (col+1)·res) ×
//! [origin.y + row·res, …)`: row 0 is at the **bottom** (y up), as in the
//! world frame. Images are written with row 0 at the **top**, as ROS does;
//! [`GridSpec::image_row`] converts.

use crate::error::{Error, Result};
use crate::geometry::Vec2;
use crate::io;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Size and placement of a grid.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct GridSpec {
    pub width: usize,
    pub height: usize,
    /// Cell side in metres.
    pub resolution: f64,
    /// World position of the bottom-left corner of cell (0, 0).
    pub origin: Vec2,
}

impl GridSpec {
    /// Number of cells.
    pub fn len(&self) -> usize {
        self.width * self.height
    }
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// Flat index of (col, row).
    pub fn index(&self, col: usize, row: usize) -> usize {
        row * self.width + col
    }
    /// The flat index of the neighbour `(dc, dr)` cells away from (col, row), if on the grid.
    pub fn offset(&self, col: usize, row: usize, dc: isize, dr: isize) -> Option<usize> {
        let c = col.checked_add_signed(dc).filter(|&v| v < self.width)?;
        let r = row.checked_add_signed(dr).filter(|&v| v < self.height)?;
        Some(self.index(c, r))
    }
    /// The flat indices of grid row `row`.
    pub fn row_range(&self, row: usize) -> std::ops::Range<usize> {
        self.index(0, row)..self.index(0, row) + self.width
    }
    /// (col, row) of a flat index.
    pub fn col_row(&self, index: usize) -> (usize, usize) {
        (index % self.width, index / self.width)
    }
    /// The cell containing world point `p`, if on the grid.
    pub fn cell_of(&self, p: Vec2) -> Option<(usize, usize)> {
        let c = ((p.x - self.origin.x) / self.resolution).floor();
        let r = ((p.y - self.origin.y) / self.resolution).floor();
        if c >= 0.0 && r >= 0.0 && (c as usize) < self.width && (r as usize) < self.height {
            Some((c as usize, r as usize))
        } else {
            None
        }
    }
    /// World position of the centre of (col, row).
    pub fn center(&self, col: usize, row: usize) -> Vec2 {
        Vec2::new(
            self.origin.x + (col as f64 + 0.5) * self.resolution,
            self.origin.y + (row as f64 + 0.5) * self.resolution,
        )
    }
    /// Image row (0 at the top) of grid row `row` (0 at the bottom); the map is its own inverse.
    pub fn image_row(&self, row: usize) -> usize {
        self.height - 1 - row
    }
}

/// A grid of values, one per cell, row-major from the bottom row.
#[derive(Clone, Debug, PartialEq)]
pub struct Grid<T> {
    pub spec: GridSpec,
    pub data: Vec<T>,
}

impl<T: Clone> Grid<T> {
    /// A grid filled with `value`.
    pub fn filled(spec: GridSpec, value: T) -> Self {
        Grid {
            spec,
            data: vec![value; spec.len()],
        }
    }
    pub fn get(&self, col: usize, row: usize) -> &T {
        &self.data[self.spec.index(col, row)]
    }
}

/// An occupancy map: P(occupied) per cell.
pub type ProbabilityGrid = Grid<f64>;

/// How a `map.yaml` image is turned into probabilities (ROS `mode`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum MapMode {
    /// Occupied → 1, free → 0, between the thresholds → 1/2 (unknown).
    Trinary,
    /// Occupancy p = (255 − v)/255 (or v/255 with `negate: 1`) kept as is.
    Scale,
    /// Pixel value is the occupancy in percent; values above 100 are unknown (1/2).
    Raw,
}

/// The `map.yaml` of ROS `map_server`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MapYaml {
    pub image: String,
    pub resolution: f64,
    pub origin: [f64; 3],
    #[serde(default)]
    pub negate: u8,
    #[serde(default = "default_occupied")]
    pub occupied_thresh: f64,
    #[serde(default = "default_free")]
    pub free_thresh: f64,
    #[serde(default = "default_mode")]
    pub mode: MapMode,
}

fn default_occupied() -> f64 {
    0.65
}
fn default_free() -> f64 {
    0.196
}
fn default_mode() -> MapMode {
    MapMode::Trinary
}

/// A map read from disk: probabilities plus the thresholds the file declared.
#[derive(Clone, Debug)]
pub struct LoadedMap {
    pub grid: ProbabilityGrid,
    pub occupied_thresh: f64,
    pub free_thresh: f64,
}

/// Parses the flat `key: value` YAML that map_server writes (and the common
/// flow-list `origin: [x, y, yaw]`), naming the line of any error.
fn parse_map_yaml(path: &Path, text: &str) -> Result<MapYaml> {
    let mut image = None;
    let mut resolution = None;
    let mut origin = None;
    let mut negate = 0u8;
    let mut occupied = default_occupied();
    let mut free = default_free();
    let mut mode = default_mode();
    for (n, raw) in text.lines().enumerate() {
        let line = raw.split('#').next().unwrap_or("").trim();
        if line.is_empty() || line == "---" {
            continue;
        }
        let err = |what: &str| Error::format(path, format!("line {}: {what}", n + 1));
        let (key, value) = line
            .split_once(':')
            .ok_or_else(|| err("expected `key: value`"))?;
        let value = value.trim().trim_matches('"').trim_matches('\'');
        let number = |v: &str| -> Result<f64> {
            v.trim()
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| {
                    err(&format!(
                        "`{}` expects a finite number, got `{v}`",
                        key.trim()
                    ))
                })
        };
        match key.trim() {
            "image" => image = Some(value.to_string()),
            "resolution" => resolution = Some(number(value)?),
            "origin" => {
                let inner = value
                    .strip_prefix('[')
                    .and_then(|v| v.strip_suffix(']'))
                    .ok_or_else(|| err("`origin` expects [x, y, yaw]"))?;
                let parts: Vec<&str> = inner.split(',').collect();
                if parts.len() != 3 {
                    return Err(err("`origin` expects three numbers [x, y, yaw]"));
                }
                origin = Some([number(parts[0])?, number(parts[1])?, number(parts[2])?]);
            }
            "negate" => {
                negate = match value {
                    "0" | "false" => 0,
                    "1" | "true" => 1,
                    _ => return Err(err("`negate` expects 0 or 1")),
                }
            }
            "occupied_thresh" => occupied = number(value)?,
            "free_thresh" => free = number(value)?,
            "mode" => {
                mode = match value {
                    "trinary" => MapMode::Trinary,
                    "scale" => MapMode::Scale,
                    "raw" => MapMode::Raw,
                    _ => return Err(err("`mode` expects trinary, scale or raw")),
                }
            }
            _ => {} // other keys (e.g. nav2's) are ignored, as map_server does
        }
    }
    let image = image.ok_or_else(|| Error::format(path, "missing `image`"))?;
    let resolution = resolution.ok_or_else(|| Error::format(path, "missing `resolution`"))?;
    if resolution <= 0.0 {
        return Err(Error::format(path, "`resolution` must be > 0"));
    }
    let origin = origin.ok_or_else(|| Error::format(path, "missing `origin`"))?;
    if !(0.0..=1.0).contains(&free) || !(0.0..=1.0).contains(&occupied) || free > occupied {
        return Err(Error::format(
            path,
            "thresholds must satisfy 0 <= free_thresh <= occupied_thresh <= 1",
        ));
    }
    Ok(MapYaml {
        image,
        resolution,
        origin,
        negate,
        occupied_thresh: occupied,
        free_thresh: free,
        mode,
    })
}

/// A decoded grey image: width, height, pixels row 0 at the top, max value.
struct GreyImage {
    width: usize,
    height: usize,
    max: u32,
    pixels: Vec<u32>,
}

/// Reads a binary (P5) or ASCII (P2) PGM, or a PNG (converted to grey).
fn read_image(path: &Path) -> Result<GreyImage> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    if bytes.starts_with(b"P5") || bytes.starts_with(b"P2") {
        return decode_pgm(path, &bytes);
    }
    let img = image::load_from_memory(&bytes)
        .map_err(|e| Error::format(path, format!("not a PGM or PNG image: {e}")))?
        .into_luma8();
    Ok(GreyImage {
        width: img.width() as usize,
        height: img.height() as usize,
        max: 255,
        pixels: img.into_raw().into_iter().map(u32::from).collect(),
    })
}

fn decode_pgm(path: &Path, bytes: &[u8]) -> Result<GreyImage> {
    let binary = bytes.starts_with(b"P5");
    // Header tokens: magic, width, height, maxval, with '#' comments.
    let mut pos = 2;
    let mut fields = [0usize; 3];
    for field in fields.iter_mut() {
        loop {
            while pos < bytes.len() && bytes[pos].is_ascii_whitespace() {
                pos += 1;
            }
            if pos < bytes.len() && bytes[pos] == b'#' {
                while pos < bytes.len() && bytes[pos] != b'\n' {
                    pos += 1;
                }
            } else {
                break;
            }
        }
        let start = pos;
        while pos < bytes.len() && bytes[pos].is_ascii_digit() {
            pos += 1;
        }
        *field = std::str::from_utf8(&bytes[start..pos])
            .ok()
            .and_then(|s| s.parse().ok())
            .ok_or_else(|| Error::format(path, "malformed PGM header"))?;
    }
    let [width, height, max] = fields;
    if width == 0 || height == 0 || max == 0 || max > 65535 {
        return Err(Error::format(path, "PGM header: bad size or maxval"));
    }
    let n = width * height;
    let pixels: Vec<u32> = if binary {
        pos += 1; // the single whitespace after maxval
        let per = if max > 255 { 2 } else { 1 };
        let data = bytes.get(pos..).unwrap_or(&[]);
        if data.len() < n * per {
            return Err(Error::format(
                path,
                format!(
                    "PGM data truncated: expected {} bytes, found {}",
                    n * per,
                    data.len()
                ),
            ));
        }
        if per == 1 {
            data[..n].iter().map(|&b| u32::from(b)).collect()
        } else {
            data[..2 * n]
                .chunks(2)
                .map(|c| u32::from(c[0]) << 8 | u32::from(c[1]))
                .collect()
        }
    } else {
        let text = std::str::from_utf8(&bytes[pos..])
            .map_err(|_| Error::format(path, "ASCII PGM is not text"))?;
        let v: Vec<u32> = text
            .split_ascii_whitespace()
            .map(|t| t.parse::<u32>())
            .collect::<std::result::Result<_, _>>()
            .map_err(|_| Error::format(path, "ASCII PGM: non-integer pixel"))?;
        if v.len() < n {
            return Err(Error::format(path, "ASCII PGM data truncated"));
        }
        v[..n].to_vec()
    };
    if pixels.iter().any(|&p| p > max as u32) {
        return Err(Error::format(path, "PGM pixel above maxval"));
    }
    Ok(GreyImage {
        width,
        height,
        max: max as u32,
        pixels,
    })
}

/// Loads a ROS map (`map.yaml` and the image it names, relative to the YAML's
/// folder) into probabilities, following map_server's interpretation.
pub fn load_map(yaml_path: &Path) -> Result<LoadedMap> {
    let text = io::read_string(yaml_path)?;
    let meta = parse_map_yaml(yaml_path, &text)?;
    let image_path: PathBuf = {
        let p = Path::new(&meta.image);
        if p.is_absolute() {
            p.to_path_buf()
        } else {
            yaml_path.parent().unwrap_or(Path::new(".")).join(p)
        }
    };
    if !image_path.exists() {
        return Err(Error::format(
            yaml_path,
            format!(
                "`image` points to {}, which does not exist",
                image_path.display()
            ),
        ));
    }
    let img = read_image(&image_path)?;
    let spec = GridSpec {
        width: img.width,
        height: img.height,
        resolution: meta.resolution,
        origin: Vec2::new(meta.origin[0], meta.origin[1]),
    };
    let mut grid = Grid::filled(spec, 0.5);
    for row in 0..spec.height {
        for col in 0..spec.width {
            let v = img.pixels[spec.index(col, spec.image_row(row))];
            let frac = f64::from(v) / f64::from(img.max);
            let p = if meta.negate == 1 { frac } else { 1.0 - frac };
            let value = match meta.mode {
                MapMode::Scale => p,
                MapMode::Trinary => {
                    if p > meta.occupied_thresh {
                        1.0
                    } else if p < meta.free_thresh {
                        0.0
                    } else {
                        0.5
                    }
                }
                MapMode::Raw => {
                    if v <= 100 {
                        f64::from(v) / 100.0
                    } else {
                        0.5
                    }
                }
            };
            grid.data[spec.index(col, row)] = value;
        }
    }
    Ok(LoadedMap {
        grid,
        occupied_thresh: meta.occupied_thresh,
        free_thresh: meta.free_thresh,
    })
}

/// The 8-bit grey level ROS uses for probability `p`: round(255·(1 − p)).
/// NaN is written as unknown (1/2).
pub fn pixel_of(p: f64) -> u8 {
    let p = if p.is_nan() { 0.5 } else { p.clamp(0.0, 1.0) };
    (255.0 * (1.0 - p)).round() as u8
}

/// Writes `<dir>/<stem>.pgm` and `<dir>/<stem>.yaml` (mode: scale), atomically.
pub fn save_map(grid: &ProbabilityGrid, dir: &Path, stem: &str) -> Result<()> {
    let spec = grid.spec;
    let mut pgm = format!(
        "P5\n# irmodel occupancy map\n{} {}\n255\n",
        spec.width, spec.height
    )
    .into_bytes();
    for img_row in 0..spec.height {
        let row = spec.image_row(img_row);
        for col in 0..spec.width {
            pgm.push(pixel_of(grid.data[spec.index(col, row)]));
        }
    }
    io::write_atomic(&dir.join(format!("{stem}.pgm")), &pgm)?;
    let yaml = format!(
        "image: {stem}.pgm\nresolution: {}\norigin: [{}, {}, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\nmode: scale\n",
        spec.resolution, spec.origin.x, spec.origin.y
    );
    io::write_string(&dir.join(format!("{stem}.yaml")), &yaml)
}

/// The probabilities as CSV at full precision: one line per grid row, top row first.
pub fn to_csv(grid: &ProbabilityGrid) -> String {
    let spec = grid.spec;
    let mut out = String::with_capacity(spec.len() * 20);
    for img_row in 0..spec.height {
        let row = spec.image_row(img_row);
        let line: Vec<String> = (0..spec.width)
            .map(|col| format!("{}", grid.data[spec.index(col, row)]))
            .collect();
        out.push_str(&line.join(","));
        out.push('\n');
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec() -> GridSpec {
        GridSpec {
            width: 4,
            height: 3,
            resolution: 0.5,
            origin: Vec2::new(-1.0, 2.0),
        }
    }

    #[test]
    fn cell_lookup_and_centres() {
        let s = spec();
        assert_eq!(s.cell_of(Vec2::new(-1.0, 2.0)), Some((0, 0)));
        assert_eq!(s.cell_of(Vec2::new(0.99, 3.49)), Some((3, 2)));
        assert_eq!(s.cell_of(Vec2::new(1.0, 2.0)), None);
        assert_eq!(s.cell_of(Vec2::new(-1.01, 2.0)), None);
        let c = s.center(1, 2);
        assert!((c.x + 0.25).abs() < 1e-12 && (c.y - 3.25).abs() < 1e-12);
        assert_eq!(s.image_row(0), 2);
    }

    #[test]
    fn save_and_load_round_trip_scale() {
        let dir = tempfile::tempdir().unwrap();
        let mut g = Grid::filled(spec(), 0.5);
        g.data[0] = 0.0;
        g.data[5] = 1.0;
        g.data[11] = 0.3;
        save_map(&g, dir.path(), "map").unwrap();
        let back = load_map(&dir.path().join("map.yaml")).unwrap();
        assert_eq!(back.grid.spec, g.spec);
        for (a, b) in g.data.iter().zip(&back.grid.data) {
            assert!((a - b).abs() <= 0.5 / 255.0 + 1e-12);
        }
        // Row 0 of the image is the top grid row.
        let bytes = std::fs::read(dir.path().join("map.pgm")).unwrap();
        let data = &bytes[bytes.len() - 12..];
        assert_eq!(data[8], 255); // grid (0,0) is the bottom-left pixel, P=0 -> white
    }

    #[test]
    fn trinary_ascii_pgm_from_another_tool() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("m.pgm"), "P2\n# c\n3 1\n255\n0 205 254\n").unwrap();
        std::fs::write(
            dir.path().join("m.yaml"),
            "image: m.pgm\nresolution: 0.05\norigin: [0.0, 0.0, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n",
        )
        .unwrap();
        let m = load_map(&dir.path().join("m.yaml")).unwrap();
        assert_eq!(m.grid.data, vec![1.0, 0.5, 0.0]);
    }

    #[test]
    fn missing_image_and_bad_yaml_are_clear_errors() {
        let dir = tempfile::tempdir().unwrap();
        let y = dir.path().join("m.yaml");
        std::fs::write(&y, "image: nope.pgm\nresolution: 0.05\norigin: [0, 0, 0]\n").unwrap();
        let e = load_map(&y).unwrap_err().to_string();
        assert!(e.contains("does not exist"), "{e}");
        std::fs::write(&y, "image: nope.pgm\nresolution: abc\norigin: [0, 0, 0]\n").unwrap();
        let e = load_map(&y).unwrap_err().to_string();
        assert!(e.contains("line 2"), "{e}");
    }
}

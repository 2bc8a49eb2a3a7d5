//! Arena files: TOML (metres, origin at the bottom-left, x right, y up),
//! the built-in arenas, and ROS `map.yaml` maps read as raster arenas.
//!
//! ```toml
//! name = "my-arena"
//! size = [1.0, 0.8]            # outer walls enclose [0, W] x [0, H]
//! [[obstacles]]
//! rect = [x0, y0, x1, y1]      # or polygon = [[x, y], ...] or circle = [cx, cy, r]
//! reflectance = 0.8            # optional, in (0, 1], default 1 (white)
//! ```

use crate::support::error::{Error, Result};
use crate::support::io::Exact;
use crate::support::limits;
use crate::world::arena::{Arena, Obstacle, Raster, Shape};
use crate::world::geometry::{polygon_edges, polygon_self_intersects, Vec2};
use crate::world::grid::Grid;
use serde::Deserialize;
use std::path::Path;

/// The built-in arenas, shipped as files under `experiments/arenas/`.
pub const BUILTIN: &[(&str, &str)] = &[
    (
        "l-obstacle",
        include_str!("../../experiments/arenas/l-obstacle.toml"),
    ),
    (
        "khepera-maze",
        include_str!("../../experiments/arenas/khepera-maze.toml"),
    ),
    (
        "lab-15x20",
        include_str!("../../experiments/arenas/lab-15x20.toml"),
    ),
    (
        "mix-walls",
        include_str!("../../experiments/arenas/mix-walls.toml"),
    ),
    (
        "mix-corners",
        include_str!("../../experiments/arenas/mix-corners.toml"),
    ),
    (
        "mix-thin-walls",
        include_str!("../../experiments/arenas/mix-thin-walls.toml"),
    ),
    (
        "mix-cylinders",
        include_str!("../../experiments/arenas/mix-cylinders.toml"),
    ),
];

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ArenaFile {
    name: String,
    size: Exact<2>,
    #[serde(default)]
    obstacles: Vec<ObstacleFile>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ObstacleFile {
    rect: Option<Exact<4>>,
    polygon: Option<Vec<Exact<2>>>,
    circle: Option<Exact<3>>,
    reflectance: Option<f64>,
}

impl Arena {
    /// A built-in arena by name, or an arena file (`.toml`, or a ROS `.yaml`).
    pub fn load(name_or_path: &str) -> Result<Arena> {
        if let Some((_, text)) = BUILTIN.iter().find(|(n, _)| *n == name_or_path) {
            return Arena::from_toml(Path::new(&format!("<built-in {name_or_path}>")), text);
        }
        let path = Path::new(name_or_path);
        if !path.exists() {
            let names: Vec<&str> = BUILTIN.iter().map(|(n, _)| *n).collect();
            return Err(Error::invalid(format!(
                "arena `{name_or_path}`: no such file, and not a built-in arena (built-ins: {})",
                names.join(", ")
            )));
        }
        match path.extension().and_then(|e| e.to_str()) {
            Some("yaml") | Some("yml") => Arena::from_ros_map(path),
            _ => Arena::from_toml(path, &crate::support::io::read_string(path)?),
        }
    }

    /// Parses and validates an arena TOML; errors name the file and the entry.
    pub fn from_toml(path: &Path, text: &str) -> Result<Arena> {
        let file: ArenaFile = crate::support::io::parse_toml(path, text)?;
        let [w, h] = file.size.0;
        if !(w > 0.0 && h > 0.0 && w <= limits::MAX_COORDINATE_M && h <= limits::MAX_COORDINATE_M) {
            return Err(Error::format(
                path,
                format!(
                    "`size` must be two positive numbers [W, H] of at most {} m, got [{w:?}, {h:?}]",
                    limits::MAX_COORDINATE_M
                ),
            ));
        }
        let mut obstacles = Vec::new();
        for (i, o) in file.obstacles.into_iter().enumerate() {
            let err = |what: String| Error::format(path, format!("obstacles[{i}]: {what}"));
            let given = [o.rect.is_some(), o.polygon.is_some(), o.circle.is_some()];
            if given.iter().filter(|g| **g).count() != 1 {
                return Err(err(
                    "give exactly one of `rect`, `polygon` or `circle`".into()
                ));
            }
            let reflectance = o.reflectance.unwrap_or(1.0);
            if !(reflectance > 0.0 && reflectance <= 1.0) {
                return Err(err(format!(
                    "`reflectance` must be in (0, 1], got {reflectance}"
                )));
            }
            let shape = if let Some(Exact([x0, y0, x1, y1])) = o.rect {
                if ![x0, y0, x1, y1].iter().all(|v| v.is_finite()) {
                    return Err(err("`rect` has a non-finite value".into()));
                }
                if !(x1 > x0 && y1 > y0) {
                    return Err(err(
                        "`rect` must be [x0, y0, x1, y1] with x1 > x0 and y1 > y0".into(),
                    ));
                }
                Shape::Polygon(vec![
                    Vec2::new(x0, y0),
                    Vec2::new(x1, y0),
                    Vec2::new(x1, y1),
                    Vec2::new(x0, y1),
                ])
            } else if let Some(pts) = o.polygon {
                limits::current().check(
                    limits::Quantity::PolygonVertices,
                    &format!("{}: obstacles[{i}]: `polygon`", path.display()),
                    pts.len(),
                )?;
                let mut poly: Vec<Vec2> = pts.iter().map(|p| Vec2::new(p.0[0], p.0[1])).collect();
                if !poly.iter().all(|p| p.is_finite()) {
                    return Err(err("`polygon` has a non-finite coordinate".into()));
                }
                if poly.len() > 1 && poly.first() == poly.last() {
                    poly.pop(); // an explicitly closed ring
                }
                let area2: f64 = polygon_edges(&poly).iter().map(|e| e.a.cross(e.b)).sum();
                if poly.len() < 3 || area2.abs() < 1e-12 {
                    return Err(err(
                        "`polygon` is open or degenerate: it needs at least 3 vertices enclosing an area".into(),
                    ));
                }
                if polygon_self_intersects(&poly) {
                    return Err(err("`polygon` intersects itself".into()));
                }
                Shape::Polygon(poly)
            } else {
                let [cx, cy, r] = o.circle.map_or([0.0; 3], |c| c.0);
                if ![cx, cy, r].iter().all(|v| v.is_finite()) || r <= 0.0 {
                    return Err(err(
                        "`circle` must be [cx, cy, r] with finite values and r > 0".into(),
                    ));
                }
                Shape::Circle {
                    center: Vec2::new(cx, cy),
                    radius: r,
                }
            };
            let inside = |p: Vec2| p.x >= 0.0 && p.y >= 0.0 && p.x <= w && p.y <= h;
            let within = match &shape {
                Shape::Polygon(poly) => poly.iter().all(|p| inside(*p)),
                Shape::Circle { center, radius } => {
                    inside(*center - Vec2::new(*radius, *radius))
                        && inside(*center + Vec2::new(*radius, *radius))
                }
            };
            if !within {
                return Err(err(format!("lies outside the walls [0, {w}] x [0, {h}]")));
            }
            obstacles.push(Obstacle { shape, reflectance });
        }
        Ok(Arena::new(file.name, [w, h], obstacles, None))
    }

    /// An arena from a ROS map: occupied pixels (p > occupied_thresh) become
    /// obstacles; the map's bottom-left corner becomes the arena origin.
    pub fn from_ros_map(path: &Path) -> Result<Arena> {
        let map = crate::world::ros_map::load_map(path)?;
        let mut spec = map.grid.spec;
        spec.origin = Vec2::new(0.0, 0.0);
        let cells = map
            .grid
            .data
            .iter()
            .map(|&p| p > map.occupied_thresh)
            .collect();
        let raster = Raster {
            grid: Grid { spec, data: cells },
        };
        let name = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "ros-map".into());
        let size = [
            spec.width as f64 * spec.resolution,
            spec.height as f64 * spec.resolution,
        ];
        Ok(Arena::new(name, size, Vec::new(), Some(raster)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::geometry::Vec2;
    use crate::world::ideal::ideal_probabilities;

    #[test]
    fn arrays_have_exact_lengths_and_sizes_are_bounded() {
        let load = |t: &str| Arena::from_toml(Path::new("t.toml"), t).map_err(|e| e.to_string());
        let e = load("name='t'\nsize=[1.0,0.8,3.0]\n").unwrap_err();
        assert!(e.contains("line 2") && e.contains("exactly 2"), "{e}");
        assert!(load("name='t'\nsize=[1.0]\n").is_err());
        for obstacle in [
            "rect=[0.1,0.1,0.2,0.2,0.3]",
            "circle=[0.5,0.5,0.1,9]",
            "polygon=[[0.1,0.1],[0.3,0.1,7],[0.3,0.3]]",
        ] {
            let e = load(&format!(
                "name='t'\nsize=[1,1]\n[[obstacles]]\n{obstacle}\n"
            ))
            .unwrap_err();
            assert!(
                e.contains("line 4") && e.contains("exactly"),
                "{obstacle}: {e}"
            );
        }
        for size in ["[1e9, 1e9]", "[0, 1]", "[-1, 1]", "[nan, 1]", "[inf, 1]"] {
            let e = load(&format!("name='t'\nsize={size}\n")).unwrap_err();
            assert!(e.contains("size"), "{size}: {e}");
        }
        assert!(load("name='t'\nsize=[1e6, 1e6]\n").is_ok());
    }

    #[test]
    fn raster_arena_matches_the_vector_one() {
        let a = Arena::load("khepera-maze").unwrap();
        let spec = a.grid_spec(0.0025, 0);
        let ideal = ideal_probabilities(&a.ideal_map(spec));
        let dir = tempfile::tempdir().unwrap();
        crate::world::ros_map::save_map(&ideal, None, dir.path(), "maze").unwrap();
        let r = Arena::load(dir.path().join("maze.yaml").to_str().unwrap()).unwrap();
        assert!(r.raster.is_some());
        for (p, dir) in [
            (Vec2::new(0.1, 0.3), Vec2::new(1.0, 0.0)),
            (Vec2::new(0.6, 0.2), Vec2::from_angle(2.0)),
            (Vec2::new(0.9, 0.6), Vec2::from_angle(-1.0)),
        ] {
            let hv = a.ray_cast(p, dir, 2.0).unwrap().distance;
            let hr = r.ray_cast(p, dir, 2.0).unwrap().distance;
            assert!((hv - hr).abs() < 0.006, "{hv} vs {hr}");
            assert!((a.clearance(p) - r.clearance(p)).abs() < 0.004);
        }
        assert_eq!(
            a.is_occupied(Vec2::new(0.25, 0.2)),
            r.is_occupied(Vec2::new(0.25, 0.2))
        );
    }
}

//! Arenas: the walled floor and its obstacles, read from TOML (or from a ROS
//! `map.yaml`), with the queries the simulator needs (ray casting,
//! occupancy, collision, clearance) and the ideal map M_I of eq. (34)–(35).
//!
//! File format (metres, origin at the bottom-left, x right, y up):
//! ```toml
//! name = "my-arena"
//! size = [1.0, 0.8]            # outer walls enclose [0, W] x [0, H]
//! [[obstacles]]
//! rect = [x0, y0, x1, y1]      # or polygon = [[x, y], ...] or circle = [cx, cy, r]
//! reflectance = 0.8            # optional, in (0, 1], default 1 (white)
//! ```

use crate::error::{Error, Result};
use crate::geometry::{
    point_in_polygon, polygon_edges, polygon_self_intersects, ray_circle, Segment, Vec2,
};
use crate::grid::{Grid, GridSpec, ProbabilityGrid};
use crate::io::Exact;
use crate::limits;
use serde::Deserialize;
use std::path::Path;

/// The built-in arenas, shipped as files under `experiments/arenas/`.
pub const BUILTIN: &[(&str, &str)] = &[
    (
        "l-obstacle",
        include_str!("../experiments/arenas/l-obstacle.toml"),
    ),
    (
        "khepera-maze",
        include_str!("../experiments/arenas/khepera-maze.toml"),
    ),
    (
        "lab-15x20",
        include_str!("../experiments/arenas/lab-15x20.toml"),
    ),
    (
        "mix-walls",
        include_str!("../experiments/arenas/mix-walls.toml"),
    ),
    (
        "mix-corners",
        include_str!("../experiments/arenas/mix-corners.toml"),
    ),
    (
        "mix-thin-walls",
        include_str!("../experiments/arenas/mix-thin-walls.toml"),
    ),
    (
        "mix-cylinders",
        include_str!("../experiments/arenas/mix-cylinders.toml"),
    ),
];

/// The shape of one obstacle.
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    /// A simple polygon (rectangles become four-vertex polygons).
    Polygon(Vec<Vec2>),
    Circle {
        center: Vec2,
        radius: f64,
    },
}

/// One obstacle: a shape and how well it reflects IR (1 = white).
#[derive(Clone, Debug, PartialEq)]
pub struct Obstacle {
    pub shape: Shape,
    pub reflectance: f64,
}

/// A surface hit by a ray.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    /// Distance from the ray origin (m).
    pub distance: f64,
    /// Unit surface normal, facing the ray.
    pub normal: Vec2,
    pub reflectance: f64,
}

/// An occupancy raster used as an arena (from a ROS map): `true` = occupied.
#[derive(Clone, Debug, PartialEq)]
pub struct Raster {
    pub grid: Grid<bool>,
}

/// A walled arena.
#[derive(Clone, Debug, PartialEq)]
pub struct Arena {
    pub name: String,
    /// Width and height (m); the outer walls enclose [0, W] × [0, H].
    pub size: [f64; 2],
    pub obstacles: Vec<Obstacle>,
    /// Set for arenas read from a ROS map: the raster replaces the obstacles.
    pub raster: Option<Raster>,
    edges: Vec<(Segment, f64)>,
}

/// The class of a cell in the ideal map M_I (eq. 34–35).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CellClass {
    /// B: free space.
    Free,
    /// P: an occupied cell on the perimeter of an obstacle or wall (4-adjacent to free).
    Perimeter,
    /// I: inside an obstacle or wall; excluded from the metrics.
    Inside,
}

impl CellClass {
    pub fn is_occupied(self) -> bool {
        self != CellClass::Free
    }
}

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
            _ => Arena::from_toml(path, &crate::io::read_string(path)?),
        }
    }

    /// Parses and validates an arena TOML; errors name the file and the entry.
    pub fn from_toml(path: &Path, text: &str) -> Result<Arena> {
        let file: ArenaFile = crate::io::parse_toml(path, text)?;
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
        let map = crate::grid::load_map(path)?;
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

    /// Builds an arena from parts (obstacles are assumed valid).
    pub fn new(
        name: String,
        size: [f64; 2],
        obstacles: Vec<Obstacle>,
        raster: Option<Raster>,
    ) -> Arena {
        let [w, h] = size;
        let corners = [
            Vec2::new(0.0, 0.0),
            Vec2::new(w, 0.0),
            Vec2::new(w, h),
            Vec2::new(0.0, h),
        ];
        let mut edges: Vec<(Segment, f64)> = polygon_edges(&corners)
            .into_iter()
            .map(|e| (e, 1.0))
            .collect();
        for o in &obstacles {
            if let Shape::Polygon(poly) = &o.shape {
                edges.extend(polygon_edges(poly).into_iter().map(|e| (e, o.reflectance)));
            }
        }
        Arena {
            name,
            size,
            obstacles,
            raster,
            edges,
        }
    }

    /// Whether `p` is inside an obstacle or outside the walls.
    pub fn is_occupied(&self, p: Vec2) -> bool {
        let [w, h] = self.size;
        if !(p.x > 0.0 && p.y > 0.0 && p.x < w && p.y < h) {
            return true;
        }
        if let Some(r) = &self.raster {
            return r
                .grid
                .spec
                .cell_of(p)
                .is_none_or(|(c, row)| *r.grid.get(c, row));
        }
        self.obstacles.iter().any(|o| match &o.shape {
            Shape::Polygon(poly) => point_in_polygon(p, poly),
            Shape::Circle { center, radius } => (p - *center).norm() < *radius,
        })
    }

    /// Distance from `p` (in free space) to the nearest wall or obstacle surface.
    pub fn clearance(&self, p: Vec2) -> f64 {
        if let Some(r) = &self.raster {
            return raster_clearance(r, p, self.size);
        }
        let mut d = self
            .edges
            .iter()
            .map(|(e, _)| e.distance_to(p))
            .fold(f64::INFINITY, f64::min);
        for o in &self.obstacles {
            if let Shape::Circle { center, radius } = o.shape {
                d = d.min(((p - center).norm() - radius).abs());
            }
        }
        d
    }

    /// Whether a disc (the robot's body) overlaps any wall or obstacle.
    pub fn disc_collides(&self, center: Vec2, radius: f64) -> bool {
        self.is_occupied(center) || self.clearance(center) < radius
    }

    /// The nearest surface along a ray from `origin` in unit direction `dir`,
    /// up to `max_range` metres.
    pub fn ray_cast(&self, origin: Vec2, dir: Vec2, max_range: f64) -> Option<Hit> {
        if let Some(r) = &self.raster {
            return raster_ray(r, origin, dir, max_range);
        }
        let mut best: Option<Hit> = None;
        let mut consider = |t: f64, n: Vec2, refl: f64| {
            if t <= max_range && best.is_none_or(|b| t < b.distance) {
                best = Some(Hit {
                    distance: t,
                    normal: n,
                    reflectance: refl,
                });
            }
        };
        for (e, refl) in &self.edges {
            if let Some((t, n)) = e.ray_hit(origin, dir) {
                consider(t, n, *refl);
            }
        }
        for o in &self.obstacles {
            if let Shape::Circle { center, radius } = o.shape {
                if let Some((t, n)) = ray_circle(origin, dir, center, radius) {
                    consider(t, n, o.reflectance);
                }
            }
        }
        best
    }

    /// As [`Arena::grid_spec`], checked: `resolution` (named `field` in the
    /// error) must be in [`limits::RESOLUTION_M`], and the cell count is
    /// computed without overflow and checked against the grid-cell limit.
    pub fn checked_grid_spec(
        &self,
        field: &str,
        resolution: f64,
        margin: usize,
    ) -> Result<GridSpec> {
        limits::check_resolution(field, resolution)?;
        let side = |extent: f64| {
            limits::cells_along(extent, resolution)
                .and_then(|n| n.checked_add((margin as u64).checked_mul(2)?))
                .unwrap_or(u64::MAX)
        };
        let m = margin as f64 * resolution;
        GridSpec::checked(
            &format!(
                "map of `{}` at {resolution} m with {margin} margin cells",
                self.name
            ),
            side(self.size[0]),
            side(self.size[1]),
            resolution,
            Vec2::new(-m, -m),
        )
    }

    /// The grid the maps of this arena use: the arena plus `margin` cells of
    /// wall on every side, cells of side `resolution`, origin at (−margin·res, −margin·res).
    pub fn grid_spec(&self, resolution: f64, margin: usize) -> GridSpec {
        let m = margin as f64 * resolution;
        GridSpec {
            width: (self.size[0] / resolution - 1e-9).ceil() as usize + 2 * margin,
            height: (self.size[1] / resolution - 1e-9).ceil() as usize + 2 * margin,
            resolution,
            origin: Vec2::new(-m, -m),
        }
    }

    /// The ideal map M_I on `spec`: a cell is occupied when its centre is
    /// (see [`classify`] for the perimeter/inside split).
    pub fn ideal_map(&self, spec: GridSpec) -> Grid<CellClass> {
        let occupied: Vec<bool> = (0..spec.len())
            .map(|i| {
                let (c, r) = spec.col_row(i);
                self.is_occupied(spec.center(c, r))
            })
            .collect();
        classify(spec, &occupied)
    }
}

/// Classes of an occupancy raster: an occupied cell 4-adjacent to a free
/// one is perimeter (P), other occupied cells are inside (I), the rest free (B).
/// Cells beyond the grid's edge count as occupied.
pub fn classify(spec: GridSpec, occupied: &[bool]) -> Grid<CellClass> {
    let free_at = |c: usize, r: usize, dc: isize, dr: isize| {
        spec.offset(c, r, dc, dr).is_some_and(|j| !occupied[j])
    };
    let data = (0..spec.len())
        .map(|i| {
            if !occupied[i] {
                return CellClass::Free;
            }
            let (c, r) = spec.col_row(i);
            if [(1, 0), (-1, 0), (0, 1), (0, -1)]
                .iter()
                .any(|&(dc, dr)| free_at(c, r, dc, dr))
            {
                CellClass::Perimeter
            } else {
                CellClass::Inside
            }
        })
        .collect();
    Grid { spec, data }
}

/// M_I as probabilities (free 0, occupied 1), e.g. for drawing or scoring.
pub fn ideal_probabilities(ideal: &Grid<CellClass>) -> ProbabilityGrid {
    Grid {
        spec: ideal.spec,
        data: ideal
            .data
            .iter()
            .map(|c| if c.is_occupied() { 1.0 } else { 0.0 })
            .collect(),
    }
}

/// Ray-marches a raster arena cell by cell (Amanatides–Woo traversal); the
/// hit face gives an axis-aligned normal. Reflectance is 1.
fn raster_ray(r: &Raster, origin: Vec2, dir: Vec2, max_range: f64) -> Option<Hit> {
    let spec = r.grid.spec;
    let res = spec.resolution;
    let (mut col, mut row) = match spec.cell_of(origin) {
        Some(c) => (c.0 as isize, c.1 as isize),
        None => {
            return Some(Hit {
                distance: 0.0,
                normal: dir * -1.0,
                reflectance: 1.0,
            })
        }
    };
    let step_c = if dir.x > 0.0 { 1 } else { -1 };
    let step_r = if dir.y > 0.0 { 1 } else { -1 };
    let next_boundary = |i: isize, step: isize, o: f64, d: f64| {
        let edge = (i + if step > 0 { 1 } else { 0 }) as f64 * res;
        if d == 0.0 {
            f64::INFINITY
        } else {
            (edge - o) / d
        }
    };
    let ox = origin.x - spec.origin.x;
    let oy = origin.y - spec.origin.y;
    let mut t_max_c = next_boundary(col, step_c, ox, dir.x);
    let mut t_max_r = next_boundary(row, step_r, oy, dir.y);
    let dt_c = if dir.x == 0.0 {
        f64::INFINITY
    } else {
        res / dir.x.abs()
    };
    let dt_r = if dir.y == 0.0 {
        f64::INFINITY
    } else {
        res / dir.y.abs()
    };
    loop {
        let (t, normal) = if t_max_c < t_max_r {
            col += step_c;
            let t = t_max_c;
            t_max_c += dt_c;
            (t, Vec2::new(-step_c as f64, 0.0))
        } else {
            row += step_r;
            let t = t_max_r;
            t_max_r += dt_r;
            (t, Vec2::new(0.0, -step_r as f64))
        };
        if t > max_range {
            return None;
        }
        let outside =
            col < 0 || row < 0 || col as usize >= spec.width || row as usize >= spec.height;
        if outside || *r.grid.get(col as usize, row as usize) {
            return Some(Hit {
                distance: t,
                normal,
                reflectance: 1.0,
            });
        }
    }
}

/// Distance to the nearest occupied raster cell (or outer wall), by a
/// bounded search of the cells around `p`.
fn raster_clearance(r: &Raster, p: Vec2, size: [f64; 2]) -> f64 {
    let spec = r.grid.spec;
    let wall = p.x.min(p.y).min(size[0] - p.x).min(size[1] - p.y);
    let reach = (wall / spec.resolution).ceil() as isize + 1;
    let Some((c0, r0)) = spec.cell_of(p) else {
        return 0.0;
    };
    let mut best = wall;
    for dr in -reach..=reach {
        for dc in -reach..=reach {
            let (c, row) = (c0 as isize + dc, r0 as isize + dr);
            if c < 0 || row < 0 || c as usize >= spec.width || row as usize >= spec.height {
                continue;
            }
            if *r.grid.get(c as usize, row as usize) {
                let lo = Vec2::new(
                    spec.origin.x + c as f64 * spec.resolution,
                    spec.origin.y + row as f64 * spec.resolution,
                );
                let hi = lo + Vec2::new(spec.resolution, spec.resolution);
                let dx = (lo.x - p.x).max(0.0).max(p.x - hi.x);
                let dy = (lo.y - p.y).max(0.0).max(p.y - hi.y);
                best = best.min(dx.hypot(dy));
            }
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    fn arena(text: &str) -> Arena {
        Arena::from_toml(Path::new("t.toml"), text).unwrap()
    }

    #[test]
    fn rasterised_classes() {
        // 10 × 10 cells of 0.1 m with a 0.3 × 0.3 m block at (0.3..0.6)²: its
        // 9 cells are 8 perimeter + 1 inside; the outer wall ring (margin 1)
        // is perimeter except the corners, which touch no free cell.
        let a = arena("name='t'\nsize=[1.0,1.0]\n[[obstacles]]\nrect=[0.3,0.3,0.6,0.6]\n");
        let spec = a.grid_spec(0.1, 1);
        assert_eq!((spec.width, spec.height), (12, 12));
        let m = a.ideal_map(spec);
        let count = |k: CellClass| m.data.iter().filter(|c| **c == k).count();
        assert_eq!(count(CellClass::Inside), 1 + 4);
        assert_eq!(count(CellClass::Perimeter), 8 + 40);
        assert_eq!(count(CellClass::Free), 100 - 9);
        assert_eq!(*m.get(5, 5), CellClass::Inside); // centre (0.45, 0.45)
        assert_eq!(*m.get(4, 4), CellClass::Perimeter);
        assert_eq!(*m.get(0, 5), CellClass::Perimeter); // the left wall
        assert_eq!(*m.get(0, 0), CellClass::Inside); // a wall corner
    }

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
    fn checked_grid_spec_refuses_huge_and_meaningless_grids() {
        let a = arena("name='t'\nsize=[1.0,0.8]\n");
        let s = a.checked_grid_spec("resolution", 0.1, 1).unwrap();
        assert_eq!(s, a.grid_spec(0.1, 1));
        for res in [0.0, -0.1, f64::NAN, 1e-300, 1e300] {
            let e = a
                .checked_grid_spec("resolution", res, 1)
                .unwrap_err()
                .to_string();
            assert!(e.contains("`resolution`"), "{e}");
        }
        let lab = Arena::load("lab-15x20").unwrap();
        let e = lab
            .checked_grid_spec("resolution_m", 0.0001, 1)
            .unwrap_err()
            .to_string();
        assert!(e.contains("IRMODEL_MAX_GRID_CELLS"), "{e}");
        let e = lab
            .checked_grid_spec("resolution_m", 0.1, 100_000)
            .unwrap_err()
            .to_string();
        assert!(e.contains("IRMODEL_MAX_GRID_CELLS"), "{e}");
        assert!(lab
            .checked_grid_spec("resolution_m", 0.1, usize::MAX)
            .is_err());
    }

    #[test]
    fn queries_on_shapes() {
        let a = arena(
            "name='t'\nsize=[1.0,1.0]\n[[obstacles]]\ncircle=[0.5,0.5,0.1]\nreflectance=0.5\n",
        );
        assert!(a.is_occupied(Vec2::new(0.5, 0.55)));
        assert!(!a.is_occupied(Vec2::new(0.5, 0.65)));
        assert!(a.is_occupied(Vec2::new(1.2, 0.5)), "outside the walls");
        assert!((a.clearance(Vec2::new(0.5, 0.7)) - 0.1).abs() < 1e-12);
        let hit = a
            .ray_cast(Vec2::new(0.1, 0.5), Vec2::new(1.0, 0.0), 1.0)
            .unwrap();
        assert!((hit.distance - 0.3).abs() < 1e-12 && hit.reflectance == 0.5);
        let wall = a
            .ray_cast(Vec2::new(0.1, 0.9), Vec2::new(1.0, 0.0), 2.0)
            .unwrap();
        assert!((wall.distance - 0.9).abs() < 1e-12 && wall.reflectance == 1.0);
        assert!(a.disc_collides(Vec2::new(0.5, 0.62), 0.0275));
        assert!(!a.disc_collides(Vec2::new(0.5, 0.65), 0.0275));
    }

    #[test]
    fn raster_arena_matches_the_vector_one() {
        let a = Arena::load("khepera-maze").unwrap();
        let spec = a.grid_spec(0.0025, 0);
        let ideal = ideal_probabilities(&a.ideal_map(spec));
        let dir = tempfile::tempdir().unwrap();
        crate::grid::save_map(&ideal, dir.path(), "maze").unwrap();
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

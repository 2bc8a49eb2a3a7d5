//! Whether a map covers an arena. Scoring a map (eq. 34, 35) or measuring a
//! route's safety (eq. 36) compares the map cell by cell with the arena's
//! ideal map M_I rasterised on the map's own grid; that only means
//! something if the grid spans the arena's walls [0, W] × [0, H]. A map of
//! one cell, or of another arena, would otherwise score as if it were good.

use crate::support::error::{Error, Result};
use crate::world::arena::Arena;
use crate::world::grid::GridSpec;

/// Checks that `map` covers the arena's extent, within one cell of the
/// map's resolution on every side.
pub fn check_covers(map: &GridSpec, arena: &Arena) -> Result<()> {
    let res = map.resolution;
    let (x0, y0) = (map.origin.x, map.origin.y);
    let x1 = x0 + map.width as f64 * res;
    let y1 = y0 + map.height as f64 * res;
    let [w, h] = arena.size;
    let tol = res * (1.0 + 1e-9);
    let covers = x0 <= tol && y0 <= tol && x1 >= w - tol && y1 >= h - tol;
    if covers {
        return Ok(());
    }
    Err(Error::invalid(format!(
        "the map spans [{x0}, {x1}] x [{y0}, {y1}] m ({} × {} cells of {res} m), which does not cover arena `{}` [0, {w}] x [0, {h}] m within one cell: it is a map of another arena or frame",
        map.width, map.height, arena.name
    )))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::geometry::Vec2;

    fn spec(width: usize, height: usize, res: f64, origin: f64) -> GridSpec {
        GridSpec {
            width,
            height,
            resolution: res,
            origin: Vec2::new(origin, origin),
        }
    }

    #[test]
    fn own_grid_covers_and_others_do_not() {
        let maze = Arena::load("khepera-maze").unwrap();
        let own = maze.checked_grid_spec("resolution", 0.005, 2).unwrap();
        assert!(check_covers(&own, &maze).is_ok());
        assert!(check_covers(&maze.checked_grid_spec("r", 0.005, 0).unwrap(), &maze).is_ok());
        // One pixel, or the maze's grid against the 15 m × 20 m lab: refused.
        let e = check_covers(&spec(1, 1, 0.005, 0.0), &maze).unwrap_err();
        assert!(e.to_string().contains("khepera-maze"), "{e}");
        let lab = Arena::load("lab-15x20").unwrap();
        assert!(check_covers(&own, &lab).is_err());
        // Short by more than a cell on one side: refused; by less: accepted.
        let [w, h] = maze.size;
        let cells = |extent: f64| (extent / 0.005).ceil() as usize;
        let short = spec(cells(w) - 2, cells(h), 0.005, 0.0);
        assert!(check_covers(&short, &maze).is_err());
        let almost = spec(cells(w) - 1, cells(h), 0.005, 0.0);
        assert!(check_covers(&almost, &maze).is_ok());
        // Shifted by two cells: refused.
        assert!(check_covers(&spec(cells(w) + 4, cells(h) + 4, 0.005, 0.011), &maze).is_err());
    }
}

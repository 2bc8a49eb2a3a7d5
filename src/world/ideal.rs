//! The ideal map M_I of eqs. (34)–(35): every cell of a grid classified as
//! free (B), perimeter of an obstacle or wall (P), or inside (excluded from
//! the metrics).

use crate::world::arena::Arena;
use crate::world::grid::{Grid, GridSpec, ProbabilityGrid};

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

impl Arena {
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

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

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
}

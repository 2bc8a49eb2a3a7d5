//! The local map of the inverse sensor model (paper Sec. 4): the cells of a
//! disc around the robot, in the robot frame (x forward, y left), and the
//! 12 network inputs of one (reading, cell) pair.
//!
//! Defaults: radius R = 60 mm, cell side 5 mm (the mapping resolution),
//! giving 441 cells. The body is Ø 55 mm, so the disc reaches 32.5 mm past
//! the body edge: the range where a surface still reads ≥ ~150 (d½ ≈
//! 22–27 mm reads 500, λ ≈ 5–7 mm), well above the noise. With R = 70 mm
//! (42.5 mm past the edge, where readings fall under 60) the block MSE of
//! the 12-10-1 network plateaus near 0.04 and never reaches the paper's
//! 0.03; with R = 60 mm it reaches it (see `train`'s docs). R = 70 mm
//! remains available through [`LocalMapSpec`].
//!
//! Inputs, in order: the 8 readings scaled r/1023, then the cell's x/R, y/R,
//! ρ/R and bearing/π (ρ, bearing: polar coordinates of the cell centre in
//! the robot frame, bearing in (−π, π], 0 straight ahead).

use crate::geometry::Vec2;
use crate::khepera::{IrReading, IR_MAX, N_SENSORS};
use serde::{Deserialize, Serialize};

/// Number of network inputs: 8 readings + 4 position features.
pub const N_INPUTS: usize = N_SENSORS + 4;

/// Version of the feature layout; bump when the inputs change meaning.
pub const LAYOUT_VERSION: u32 = 1;

/// The disc of cells the network maps around the robot.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct LocalMapSpec {
    /// Radius R of the local map (m), measured from the robot centre.
    pub radius_m: f64,
    /// Side of a lattice cell (m).
    pub cell_m: f64,
}

impl Default for LocalMapSpec {
    fn default() -> Self {
        LocalMapSpec {
            radius_m: 0.060,
            cell_m: 0.005,
        }
    }
}

impl LocalMapSpec {
    /// Checks that R and the cell size are positive, finite and sensible,
    /// and that the disc's lattice, (2⌊R/cell⌋ + 1)² cells, is within the
    /// local-map limit ([`crate::limits`]); returns that lattice size.
    pub fn validate(&self) -> crate::Result<usize> {
        let ok = |v: f64| v.is_finite() && v > 0.0;
        if !ok(self.radius_m) || !ok(self.cell_m) || self.cell_m > self.radius_m {
            return Err(crate::Error::invalid(format!(
                "local map: `radius_m` {} and `cell_m` {} must be positive with cell ≤ radius",
                self.radius_m, self.cell_m
            )));
        }
        let side = crate::limits::count((self.radius_m / self.cell_m).floor())
            .and_then(|n| n.checked_mul(2)?.checked_add(1))
            .unwrap_or(u64::MAX);
        crate::limits::current().check(
            crate::limits::Quantity::LocalCells,
            &format!(
                "local map of radius {} m in cells of {} m",
                self.radius_m, self.cell_m
            ),
            crate::limits::Size::product(&[side, side]),
        )
    }

    /// Centres of the lattice cells (i·cell, j·cell) within R of the robot
    /// centre, row by row (y ascending, then x ascending).
    pub fn cells(&self) -> Vec<Vec2> {
        let n = (self.radius_m / self.cell_m).floor() as i64;
        let r2 = self.radius_m * self.radius_m * (1.0 + 1e-9);
        let mut out = Vec::new();
        for j in -n..=n {
            for i in -n..=n {
                let p = Vec2::new(i as f64 * self.cell_m, j as f64 * self.cell_m);
                if p.dot(p) <= r2 {
                    out.push(p);
                }
            }
        }
        out
    }
}

/// The 4 position features of a cell: x/R, y/R, ρ/R, bearing/π.
pub fn position_features(p: Vec2, spec: &LocalMapSpec) -> [f32; 4] {
    let r = spec.radius_m;
    let bearing = if p.x == 0.0 && p.y == 0.0 {
        0.0
    } else {
        p.y.atan2(p.x)
    };
    [
        (p.x / r) as f32,
        (p.y / r) as f32,
        (p.norm() / r) as f32,
        (bearing / std::f64::consts::PI) as f32,
    ]
}

/// The 8 reading features: r/1023.
pub fn reading_features(ir: &IrReading) -> [f32; N_SENSORS] {
    ir.map(|r| f32::from(r) / f32::from(IR_MAX))
}

/// All 12 inputs for reading `ir` and cell `p` (robot frame).
pub fn features(ir: &IrReading, p: Vec2, spec: &LocalMapSpec) -> [f32; N_INPUTS] {
    let mut out = [0f32; N_INPUTS];
    out[..N_SENSORS].copy_from_slice(&reading_features(ir));
    out[N_SENSORS..].copy_from_slice(&position_features(p, spec));
    out
}

/// One network input: its name and how it is scaled.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct InputFeature {
    pub name: String,
    pub scaling: String,
}

/// What the network's inputs are, recorded with a trained model so a model
/// is never fed inputs laid out differently from its training.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FeatureLayout {
    pub version: u32,
    pub inputs: Vec<InputFeature>,
    /// R (m).
    pub radius_m: f64,
    /// Cell side (m).
    pub cell_m: f64,
    /// Output meaning.
    pub output: String,
}

impl FeatureLayout {
    /// The layout [`features`] produces for `spec`.
    pub fn for_spec(spec: &LocalMapSpec) -> Self {
        let mut inputs: Vec<InputFeature> = (0..N_SENSORS)
            .map(|i| InputFeature {
                name: format!("ir{i}"),
                scaling: format!("reading / {IR_MAX}"),
            })
            .collect();
        for (name, scaling) in [
            ("x", "x / R (robot frame, forward)"),
            ("y", "y / R (robot frame, left)"),
            ("rho", "distance from the robot centre / R"),
            ("bearing", "atan2(y, x) / pi"),
        ] {
            inputs.push(InputFeature {
                name: name.into(),
                scaling: scaling.into(),
            });
        }
        FeatureLayout {
            version: LAYOUT_VERSION,
            inputs,
            radius_m: spec.radius_m,
            cell_m: spec.cell_m,
            output: "P(cell occupied), sigmoid".into(),
        }
    }

    /// The local map this layout describes.
    pub fn spec(&self) -> LocalMapSpec {
        LocalMapSpec {
            radius_m: self.radius_m,
            cell_m: self.cell_m,
        }
    }

    /// Checks that a loaded model's layout (`self`) is the one this build
    /// computes; the message names the first difference.
    pub fn check(&self) -> std::result::Result<(), String> {
        let spec = self.spec();
        spec.validate().map_err(|e| e.to_string())?;
        let expected = FeatureLayout::for_spec(&spec);
        if self.version != expected.version {
            return Err(format!(
                "feature layout version {} is not supported (expected {})",
                self.version, expected.version
            ));
        }
        if self.inputs.len() != expected.inputs.len() {
            return Err(format!(
                "feature layout has {} inputs, this build computes {N_INPUTS}",
                self.inputs.len()
            ));
        }
        for (k, (got, want)) in self.inputs.iter().zip(&expected.inputs).enumerate() {
            if got != want {
                return Err(format!(
                    "feature layout input {k} is `{}` ({}), this build computes `{}` ({})",
                    got.name, got.scaling, want.name, want.scaling
                ));
            }
        }
        if self.output != expected.output {
            return Err(format!(
                "feature layout output is `{}`, expected `{}`",
                self.output, expected.output
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_disc_has_441_cells_within_r() {
        let spec = LocalMapSpec::default();
        let cells = spec.cells();
        assert_eq!(cells.len(), 441);
        assert!(cells.iter().all(|c| c.norm() <= spec.radius_m + 1e-12));
        assert!(cells.contains(&Vec2::new(0.0, 0.0)));
        assert!(cells.iter().any(|c| (c.x - 0.06).abs() < 1e-12));
        assert_eq!(
            LocalMapSpec {
                radius_m: 0.07,
                cell_m: 0.005
            }
            .cells()
            .len(),
            613
        );
    }

    #[test]
    fn features_are_scaled() {
        let spec = LocalMapSpec::default();
        let f = features(&[1023, 0, 0, 0, 0, 0, 0, 0], Vec2::new(0.0, 0.030), &spec);
        assert_eq!(f[0], 1.0);
        assert_eq!(f[1], 0.0);
        assert!((f[8] - 0.0).abs() < 1e-7);
        assert!((f[9] - 0.5).abs() < 1e-6);
        assert!((f[10] - 0.5).abs() < 1e-6);
        assert!((f[11] - 0.5).abs() < 1e-6);
    }

    #[test]
    fn layout_check_names_the_difference() {
        let mut l = FeatureLayout::for_spec(&LocalMapSpec::default());
        assert!(l.check().is_ok());
        l.inputs[9].scaling = "y / 1".into();
        let e = l.check().unwrap_err();
        assert!(e.contains("input 9"), "{e}");
        let mut l = FeatureLayout::for_spec(&LocalMapSpec::default());
        l.inputs.pop();
        assert!(l.check().unwrap_err().contains("11 inputs"));
    }
}

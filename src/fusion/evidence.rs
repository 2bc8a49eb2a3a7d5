//! The accumulating map layer: one summed measure per cell (eq. 11/15).
//!
//! Fusing a reading into a cell is one addition of `PINFO(P)` followed by a
//! clamp; the probability is read on demand through the rule's inverse, so the
//! (possibly numeric) inverse runs once per cell read, not once per reading.

use serde::{Deserialize, Serialize};

use super::pinfo::{FusionError, Rule};

/// Saturation bounds of a cell, given as **probabilities** and converted to
/// measure bounds per rule, so every rule saturates at the same P. In
/// configs it is the pair `[lo, hi]`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "crate::support::io::Exact<2>", into = "[f64; 2]")]
pub struct Clamp {
    pub lo: f64,
    pub hi: f64,
}

/// The per-update clamp **ablation**, P ∈ [0.001, 0.999]; no experiment
/// uses it by default. Bounds given as probabilities give every rule its own
/// memory: a saturated cell needs ~6 strong opposite readings to cross from
/// one bound to the other under Bayes but ~375 under J2 or J5, so the clamp,
/// not the rule, decides how fast a cell can be revised. Sums are kept
/// finite instead by bounding each reading ([`super::bound`]). The clamp
/// stays available (`clamp = [lo, hi]` in the experiment configs) to show
/// what it changes.
pub const DEFAULT_CLAMP: Clamp = Clamp {
    lo: 0.001,
    hi: 0.999,
};

impl Clamp {
    /// A validated clamp: `0 ≤ lo < hi ≤ 1`.
    pub fn new(lo: f64, hi: f64) -> Result<Clamp, FusionError> {
        if (0.0..=1.0).contains(&lo) && (0.0..=1.0).contains(&hi) && lo < hi {
            Ok(Clamp { lo, hi })
        } else {
            Err(FusionError::InvalidClamp { lo, hi })
        }
    }
}

impl TryFrom<[f64; 2]> for Clamp {
    type Error = FusionError;
    fn try_from([lo, hi]: [f64; 2]) -> Result<Clamp, FusionError> {
        Clamp::new(lo, hi)
    }
}

/// From a config's `[lo, hi]`: exactly two numbers.
impl TryFrom<crate::support::io::Exact<2>> for Clamp {
    type Error = FusionError;
    fn try_from(pair: crate::support::io::Exact<2>) -> Result<Clamp, FusionError> {
        Clamp::try_from(pair.0)
    }
}

impl From<Clamp> for [f64; 2] {
    fn from(c: Clamp) -> [f64; 2] {
        [c.lo, c.hi]
    }
}

/// An occupancy grid that stores `Σ PINFO(Pi)` per cell; all cells start at 0
/// (P = 1/2, or the prior for Bayes with a prior).
#[derive(Clone, Debug)]
pub struct EvidenceGrid {
    rule: Rule,
    lo: f64,
    hi: f64,
    sums: Vec<f64>,
    conflicts: usize,
}

impl EvidenceGrid {
    /// A grid of `len` cells. `clamp: None` means no saturation at all.
    ///
    /// # Panics
    /// If the clamp is not `0 ≤ lo < hi ≤ 1` (see [`Clamp::new`]).
    pub fn new(rule: Rule, len: usize, clamp: Option<Clamp>) -> Self {
        let (lo, hi) = match clamp {
            Some(c) => {
                assert!(
                    Clamp::new(c.lo, c.hi).is_ok(),
                    "invalid clamp [{}, {}]: need 0 <= lo < hi <= 1",
                    c.lo,
                    c.hi
                );
                (rule.sum_for(c.lo), rule.sum_for(c.hi))
            }
            None => (f64::NEG_INFINITY, f64::INFINITY),
        };
        EvidenceGrid {
            rule,
            lo,
            hi,
            sums: vec![0.0; len],
            conflicts: 0,
        }
    }

    /// Eq. (11/15) for one cell: add `PINFO(p)`, then clamp.
    ///
    /// - `p` NaN means "no information" and is skipped; `p` outside [0, 1] is
    ///   clamped into it first.
    /// - 0 and 1 give ∓inf, which saturate at the clamp bounds.
    /// - Without a clamp (or with bounds 0/1) a certain reading makes the cell
    ///   certain and finite readings cannot move it. A certain reading
    ///   *opposite* to a certain cell (inf + (−inf)) is a conflict: the newer
    ///   certain reading wins, and [`EvidenceGrid::conflicts`] counts it.
    ///
    /// # Panics
    /// If `index >= len`.
    pub fn fuse(&mut self, index: usize, p: f64) {
        if p.is_nan() {
            return;
        }
        let m = self.rule.measure(p.clamp(0.0, 1.0));
        let cell = &mut self.sums[index];
        let mut sum = *cell + m;
        if sum.is_nan() {
            // only ±inf + ∓inf: the newer certain reading wins
            self.conflicts += 1;
            sum = m;
        }
        *cell = sum.clamp(self.lo, self.hi);
    }

    /// P of one cell: the rule's inverse of its summed measure.
    pub fn probability(&self, index: usize) -> f64 {
        self.rule.inverse(self.sums[index])
    }

    /// P of every cell, in cell order.
    pub fn probabilities(&self) -> Vec<f64> {
        self.sums.iter().map(|&x| self.rule.inverse(x)).collect()
    }

    /// The summed measure of every cell.
    pub fn sums(&self) -> &[f64] {
        &self.sums
    }

    /// Number of certain-vs-certain conflicts seen (only possible without a clamp).
    pub fn conflicts(&self) -> usize {
        self.conflicts
    }

    pub fn rule(&self) -> Rule {
        self.rule
    }

    pub fn len(&self) -> usize {
        self.sums.len()
    }

    pub fn is_empty(&self) -> bool {
        self.sums.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fusion::pinfo::ALL_RULES;

    #[test]
    fn grid_matches_rule_fuse_inside_the_clamp() {
        for rule in ALL_RULES.iter().chain(&[Rule::Pow(0.7)]) {
            let mut g = EvidenceGrid::new(*rule, 3, Some(DEFAULT_CLAMP));
            let readings = [0.6, 0.7, 0.45, 0.8];
            for &p in &readings {
                g.fuse(1, p);
            }
            let want = rule.fuse(&readings).unwrap();
            assert!((g.probability(1) - want).abs() < 1e-12, "{}", rule.name());
            assert_eq!(g.probability(0), 0.5);
            assert_eq!(g.probabilities().len(), 3);
            assert_eq!(g.rule(), *rule);
        }
    }

    #[test]
    fn certain_readings_saturate_at_the_clamp() {
        for rule in ALL_RULES {
            let mut g = EvidenceGrid::new(rule, 2, Some(DEFAULT_CLAMP));
            g.fuse(0, 1.0);
            g.fuse(1, 0.0);
            assert!((g.probability(0) - 0.999).abs() < 1e-12, "{}", rule.name());
            assert!((g.probability(1) - 0.001).abs() < 1e-12, "{}", rule.name());
            // a saturated cell can still be revised
            g.fuse(0, 0.0);
            assert!((g.probability(0) - 0.001).abs() < 1e-12);
            g.fuse(0, 0.9);
            assert!(g.probability(0) > 0.001);
            assert_eq!(g.conflicts(), 0);
        }
    }

    #[test]
    fn nan_is_no_information_and_out_of_range_is_clamped() {
        let mut g = EvidenceGrid::new(Rule::J2, 1, None);
        g.fuse(0, f64::NAN);
        assert_eq!(g.sums()[0], 0.0);
        g.fuse(0, 1.5);
        assert_eq!(g.probability(0), 1.0);
    }

    #[test]
    fn no_clamp_conflict_newer_certain_reading_wins() {
        for rule in ALL_RULES {
            let mut g = EvidenceGrid::new(rule, 1, None);
            g.fuse(0, 1.0);
            g.fuse(0, 0.2); // finite readings cannot move a certain cell
            assert_eq!(g.probability(0), 1.0);
            g.fuse(0, 0.0); // +inf + −inf: conflict, the newer reading wins
            assert_eq!(g.probability(0), 0.0);
            assert_eq!(g.conflicts(), 1);
            assert!(!g.sums()[0].is_nan());
        }
    }

    #[test]
    fn bayes_prior_is_the_empty_cell_value() {
        let rule = Rule::Bayes { prior: 0.5 }.with_prior(0.2).unwrap();
        let mut g = EvidenceGrid::new(rule, 1, Some(DEFAULT_CLAMP));
        assert!((g.probability(0) - 0.2).abs() < 1e-15);
        g.fuse(0, 1.0);
        assert!((g.probability(0) - 0.999).abs() < 1e-12);
    }

    #[test]
    fn clamp_validation() {
        assert!(Clamp::new(0.1, 0.9).is_ok());
        assert!(Clamp::new(0.9, 0.1).is_err());
        assert!(Clamp::new(-0.1, 0.9).is_err());
        assert!(Clamp::new(0.1, f64::NAN).is_err());
        let g = EvidenceGrid::new(Rule::J6, 0, Some(Clamp { lo: 0.0, hi: 1.0 }));
        assert!(g.is_empty());
        assert_eq!(g.len(), 0);
    }
}

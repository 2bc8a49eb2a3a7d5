//! `irmodel fuse`: fuses a few probabilities by a rule (eq. 11/15) and
//! prints the result, or a JSON report.

use crate::fusion::{FusionError, Rule};
use crate::support::error::Result;
use clap::Args;
use serde::Serialize;

#[derive(Args)]
pub struct FuseArgs {
    /// Fusion rule: bayes (= j1), j2, j3, j4, j5, j6, pow:Q (0 < Q <= 50) for J(P) = (P^-Q - 1)/Q, or tbayes:W (log-odds × W).
    #[arg(long)]
    pub rule: String,
    /// Probabilities to fuse, each in [0, 1].
    #[arg(required = true, num_args = 1.., value_name = "P")]
    pub inputs: Vec<f64>,
    /// Prior P[OCC] for Bayes (eq. 5/6); default 1/2.
    #[arg(long)]
    pub prior: Option<f64>,
    /// Print rule, inputs, measure sum and result as JSON.
    #[arg(long)]
    pub json: bool,
}

pub fn run(a: &FuseArgs) -> Result<()> {
    // `bayes:P0` and `--prior` both set the prior: two different values conflict.
    if let (Some(p0), Ok(Rule::Bayes { prior })) = (a.prior, Rule::parse(&a.rule)) {
        if a.rule.contains(':') && prior != p0 {
            return Err(crate::Error::invalid(format!(
                "--rule {} sets the prior to {prior} and --prior to {p0}: give the prior once",
                a.rule
            )));
        }
    }
    super::stdout(&format!(
        "{}\n",
        fuse_report(&a.rule, &a.inputs, a.prior, a.json)?
    ))
}

/// One-line JSON report of a fusion.
#[derive(Serialize)]
struct Report<'a> {
    rule: String,
    inputs: &'a [f64],
    /// Σ PINFO(Pi) (eq. 11/15); ±inf serialise as `null`.
    measure_sum: f64,
    result: f64,
}

/// Fuses `inputs` by `rule` (see [`Rule::parse`]), with an optional Bayes prior.
///
/// Plain output: the fused P with 17 significant digits, e.g.
/// `0.84482758620689657`; JSON output:
/// `{"rule":..,"inputs":[..],"measure_sum":..,"result":..}`. No trailing newline.
pub fn fuse_report(
    rule: &str,
    inputs: &[f64],
    prior: Option<f64>,
    json: bool,
) -> std::result::Result<String, FusionError> {
    let mut r = Rule::parse(rule)?;
    if let Some(p0) = prior {
        r = r.with_prior(p0)?;
    }
    let measure_sum = r.measure_sum(inputs)?;
    let result = r.inverse(measure_sum);
    if json {
        let report = Report {
            rule: r.name(),
            inputs,
            measure_sum,
            result,
        };
        serde_json::to_string(&report).map_err(|e| FusionError::Json(e.to_string()))
    } else {
        Ok(format_sig17(result))
    }
}

/// 17 significant digits (enough to round-trip an f64): plain decimal for
/// 1e−5 ≤ |x| < 1e17, scientific otherwise; `0` for zero.
pub fn format_sig17(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    // Let the formatter do the rounding to 17 digits, then read the exponent.
    let sci = format!("{x:.16e}");
    let exp: i32 = sci
        .rsplit('e')
        .next()
        .and_then(|e| e.parse().ok())
        .unwrap_or(0);
    if (-5..17).contains(&exp) {
        format!("{:.*}", (16 - exp) as usize, x)
    } else {
        sci
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plain_output() {
        let s = fuse_report("bayes", &[0.7, 0.7], None, false).unwrap();
        assert_eq!(s, "0.84482758620689657");
        assert_eq!(s.parse::<f64>().unwrap(), 49.0 / 58.0);
        let s = fuse_report("J2", &[0.5], None, false).unwrap();
        assert_eq!(s, "0.50000000000000000");
        assert_eq!(
            fuse_report("j5", &[1.0, 0.3], None, false).unwrap(),
            "1.0000000000000000"
        );
        assert_eq!(fuse_report("j6", &[0.0], None, false).unwrap(), "0");
    }

    #[test]
    fn seventeen_digits() {
        assert_eq!(format_sig17(0.012345678901234567), "0.012345678901234567");
        assert_eq!(format_sig17(1e-7), "9.9999999999999995e-8");
        assert_eq!(format_sig17(0.25), "0.25000000000000000");
        for x in [
            0.1,
            0.3,
            0.099_999_999_999_999_99,
            1e-5,
            0.8448,
            2.5e-300,
            1.0 - 1e-16,
        ] {
            let s = format_sig17(x);
            assert_eq!(s.parse::<f64>().unwrap(), x, "{s}");
            let digits = s.split('e').next().unwrap();
            let sig = digits.trim_start_matches(['0', '.']).replace('.', "");
            assert_eq!(sig.len(), 17, "{s}");
        }
    }

    #[test]
    fn json_output() {
        let s = fuse_report("bayes", &[0.6, 0.8], Some(0.3), true).unwrap();
        let v: serde_json::Value = serde_json::from_str(&s).unwrap();
        assert_eq!(v["rule"], "bayes:0.3");
        assert_eq!(v["inputs"][1], 0.8);
        assert!((v["result"].as_f64().unwrap() - 14.0 / 15.0).abs() < 1e-14);
        let sum = v["measure_sum"].as_f64().unwrap();
        let want = 1.5f64.ln() + 4f64.ln() - 2.0 * (3.0f64 / 7.0).ln();
        assert!((sum - want).abs() < 1e-14);
        assert!(!s.contains('\n'));
    }

    #[test]
    fn errors() {
        assert!(matches!(
            fuse_report("j9", &[0.5], None, false),
            Err(FusionError::UnknownRule(_))
        ));
        assert!(fuse_report("j2", &[0.5], Some(0.3), false).is_err());
        assert!(fuse_report("j2", &[], None, false).is_err());
        assert!(fuse_report("j2", &[0.0, 1.0], None, true).is_err());
    }
}

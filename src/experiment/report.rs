//! One renderer for the experiments' results: the CSV of result rows, and
//! the markdown pieces both tables are made of (mean ± 95 % CI summaries,
//! paired differences, orderings, agreement with the paper's ordering).
//! The paper's reference numbers are data ([`PAPER_TABLE1`], [`PAPER_TABLE2`]).

use super::ResultRow;
use crate::error::{Error, Result};
use std::path::Path;

/// One method's row of a table of the paper (EQUATIONS.md §5).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PaperRow {
    /// Our method name (`bayes`, `j2`, …).
    pub method: &'static str,
    /// The paper's name of the method.
    pub title: &'static str,
    pub sum_len_m: Option<f64>,
    pub sum_alpha_d: Option<f64>,
    pub fitness: f64,
    pub augmented_occupancy: f64,
}

impl PaperRow {
    /// The four reported quantities, in [`COLUMNS`] order.
    pub fn values(&self) -> [Option<f64>; 4] {
        [
            self.sum_len_m,
            self.sum_alpha_d,
            Some(self.fitness),
            Some(self.augmented_occupancy),
        ]
    }
}

const fn paper(
    method: &'static str,
    title: &'static str,
    len: Option<f64>,
    alpha: Option<f64>,
    fitness: f64,
    a_o: f64,
) -> PaperRow {
    PaperRow {
        method,
        title,
        sum_len_m: len,
        sum_alpha_d: alpha,
        fitness,
        augmented_occupancy: a_o,
    }
}

/// The paper's Table 1 (ultrasonic simulation), in its order.
pub const PAPER_TABLE1: [PaperRow; 7] = [
    paper(
        "fuzzy-max",
        "Fuzzy (MAX)",
        Some(472.0),
        Some(4253.0),
        0.8223,
        6255.0,
    ),
    paper("fuzzy-dombi", "Fuzzy (Dombi)", None, None, 0.7349, 6298.0),
    paper(
        "dempster-shafer",
        "Dempster–Shafer",
        Some(465.0),
        Some(4385.0),
        0.8529,
        5811.0,
    ),
    paper(
        "bayes",
        "Bayesian",
        Some(458.0),
        Some(4591.0),
        0.8753,
        5413.0,
    ),
    paper("j2", "PINFO J2", Some(395.8), Some(3846.0), 0.8921, 3381.0),
    paper("j5", "PINFO J5", Some(389.1), Some(3652.0), 0.8952, 3359.0),
    paper("j6", "PINFO J6", Some(523.2), Some(4792.0), 0.8021, 5750.0),
];

/// The paper's Table 2 (real Khepera, its own arena), in its order.
pub const PAPER_TABLE2: [PaperRow; 4] = [
    paper("bayes", "Bayes", Some(21.2), Some(146.0), 0.6524, 14180.0),
    paper("j2", "J2", Some(18.4), Some(154.0), 0.7432, 13905.0),
    paper("j5", "J5", Some(18.8), Some(168.0), 0.7791, 13872.0),
    paper("j6", "J6", Some(23.5), Some(135.0), 0.6133, 14646.0),
];

/// A reported quantity of a result row.
pub struct Column {
    /// Markdown header.
    pub header: &'static str,
    pub value: fn(&ResultRow) -> Option<f64>,
}

/// Σ Len, Σ α_d (eq. 36), fitness (eq. 34), a_O (eq. 35).
pub const COLUMNS: [Column; 4] = [
    Column {
        header: "Σ Len (m)",
        value: |r| r.sum_len_m,
    },
    Column {
        header: "Σ α_d",
        value: |r| r.sum_alpha_d,
    },
    Column {
        header: "fitness",
        value: |r| Some(r.fitness),
    },
    Column {
        header: "a_O",
        value: |r| Some(r.augmented_occupancy),
    },
];

/// The diagnostics of a result row ([`crate::diagnostics`]), in CSV order.
pub const DIAGNOSTICS: [Column; 7] = [
    Column {
        header: "coverage",
        value: |r| Some(r.coverage),
    },
    Column {
        header: "updates (median)",
        value: |r| Some(r.updates_median),
    },
    Column {
        header: "conflict share",
        value: |r| Some(r.conflict_share),
    },
    Column {
        header: "fitness (observed)",
        value: |r| Some(r.fitness_observed),
    },
    Column {
        header: "cross-entropy",
        value: |r| Some(r.cross_entropy),
    },
    Column {
        header: "routes through obstacles",
        value: |r| r.routes_through_obstacles.map(|n| n as f64),
    },
    Column {
        header: "route unobserved share",
        value: |r| r.route_unobserved_share,
    },
];

/// The diagnostics table of a results markdown: one row per method, mean ±
/// 95 % CI of every [`DIAGNOSTICS`] column.
pub fn diagnostics_table(rows: &[ResultRow]) -> String {
    let mut headers = vec!["method"];
    headers.extend(DIAGNOSTICS.iter().map(|c| c.header));
    let body: Vec<Vec<String>> = methods(rows)
        .iter()
        .map(|m| {
            let mut row = vec![m.to_string()];
            for (c, d) in DIAGNOSTICS.iter().zip([3, 1, 3, 4, 4, 1, 3]) {
                row.push(format_ci(&values_of(rows, m, c), d));
            }
            row
        })
        .collect();
    markdown_table(&headers, &body)
}

/// Rows as CSV bytes (header, then one line per row): result rows, sweep
/// rows, frontier rows.
pub fn rows_csv<T: serde::Serialize>(path: &Path, rows: &[T]) -> Result<Vec<u8>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    for r in rows {
        w.serialize(r)
            .map_err(|e| Error::format(path, e.to_string()))?;
    }
    w.into_inner()
        .map_err(|e| Error::format(path, e.to_string()))
}

/// Reads rows written by [`rows_csv`] back (result rows for
/// reproducibility checks and re-summaries, sweep rows of a shard).
pub fn read_rows<T: serde::de::DeserializeOwned>(path: &Path) -> Result<Vec<T>> {
    let text = crate::io::read_string(path)?;
    let mut r = csv::Reader::from_reader(text.as_bytes());
    r.deserialize()
        .enumerate()
        .map(|(i, row)| row.map_err(|e| Error::format(path, format!("line {}: {e}", i + 2))))
        .collect()
}

/// Two-sided 97.5 % quantile of Student's t with `df` degrees of freedom.
fn t975(df: usize) -> f64 {
    const T: [f64; 30] = [
        12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160,
        2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060, 2.056,
        2.052, 2.048, 2.045, 2.042,
    ];
    if df == 0 {
        f64::NAN
    } else {
        T.get(df - 1).copied().unwrap_or(1.96)
    }
}

/// Mean and half-width of the 95 % confidence interval (Student's t); the
/// half-width is NaN for a single value.
pub fn mean_ci95(values: &[f64]) -> (f64, f64) {
    let n = values.len();
    if n == 0 {
        return (f64::NAN, f64::NAN);
    }
    let mean = values.iter().sum::<f64>() / n as f64;
    if n == 1 {
        return (mean, f64::NAN);
    }
    let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
    (mean, t975(n - 1) * (var / n as f64).sqrt())
}

/// "mean ± ci" with `digits` decimals (just the mean for one value, "–" for none).
pub fn format_ci(values: &[f64], digits: usize) -> String {
    let (m, h) = mean_ci95(values);
    if values.is_empty() {
        "–".into()
    } else if h.is_nan() {
        format!("{m:.digits$}")
    } else {
        format!("{m:.digits$} ± {h:.digits$}")
    }
}

/// A value with `digits` decimals, "–" for none.
pub fn format_value(v: Option<f64>, digits: usize) -> String {
    v.map_or_else(|| "–".into(), |x| format!("{x:.digits$}"))
}

/// A Markdown table.
pub fn markdown_table(headers: &[&str], rows: &[Vec<String>]) -> String {
    let mut s = format!(
        "| {} |\n|{}|\n",
        headers.join(" | "),
        headers.iter().map(|_| "---").collect::<Vec<_>>().join("|")
    );
    for r in rows {
        s.push_str(&format!("| {} |\n", r.join(" | ")));
    }
    s
}

/// The methods of `rows`, in first-seen order.
pub fn methods(rows: &[ResultRow]) -> Vec<&str> {
    let mut out: Vec<&str> = Vec::new();
    for r in rows {
        if !out.contains(&r.method.as_str()) {
            out.push(&r.method);
        }
    }
    out
}

/// The values of `column` for `method`, one per seed that has one.
pub fn values_of(rows: &[ResultRow], method: &str, column: &Column) -> Vec<f64> {
    rows.iter()
        .filter(|r| r.method == method)
        .filter_map(column.value)
        .collect()
}

/// Per-seed differences (method − baseline) of `column`.
fn paired_diffs(rows: &[ResultRow], method: &str, baseline: &str, column: &Column) -> Vec<f64> {
    rows.iter()
        .filter(|r| r.method == method)
        .filter_map(|r| {
            let b = rows
                .iter()
                .find(|x| x.method == baseline && x.seed == r.seed)?;
            Some((column.value)(r)? - (column.value)(b)?)
        })
        .collect()
}

/// The mean-over-seeds summary: one row per method (first-seen order), the
/// method's name then mean ± 95 % CI of each column with `digits[k]` decimals.
pub fn summary_rows(rows: &[ResultRow], digits: [usize; 4]) -> Vec<Vec<String>> {
    methods(rows)
        .iter()
        .map(|m| {
            let mut row = vec![m.to_string()];
            for (c, d) in COLUMNS.iter().zip(digits) {
                row.push(format_ci(&values_of(rows, m, c), d));
            }
            row
        })
        .collect()
}

/// Paired differences against `baseline`: for every other method, the
/// per-seed difference (method − baseline) of each column, as mean ± 95 %
/// CI. All methods of a seed share one robot run, so these intervals show
/// what the fusion rule alone changes, without the spread between runs.
pub fn paired_rows(rows: &[ResultRow], baseline: &str, digits: [usize; 4]) -> Vec<Vec<String>> {
    methods(rows)
        .into_iter()
        .filter(|m| *m != baseline)
        .map(|m| {
            let mut row = vec![format!("{m} − {baseline}")];
            for (c, d) in COLUMNS.iter().zip(digits) {
                row.push(format_ci(&paired_diffs(rows, m, baseline, c), d));
            }
            row
        })
        .collect()
}

/// Which methods differ from `baseline` in `column` beyond chance: the 95 %
/// CI of their paired per-seed difference excludes 0 (needs ≥ 2 seeds).
pub fn significant_vs(rows: &[ResultRow], baseline: &str, column: &Column) -> String {
    let found: Vec<String> = methods(rows)
        .into_iter()
        .filter(|m| *m != baseline)
        .filter_map(|m| {
            let (mean, half) = mean_ci95(&paired_diffs(rows, m, baseline, column));
            (half.is_finite() && mean.abs() > half)
                .then(|| format!("{m} {}", if mean > 0.0 { "higher" } else { "lower" }))
        })
        .collect();
    if found.is_empty() {
        format!("no method differs from {baseline} beyond the seed-to-seed noise")
    } else {
        format!(
            "paired against {baseline}, beyond noise: {}",
            found.join(", ")
        )
    }
}

/// The mean of `column` per method (first-seen order; methods without values left out).
pub fn means(rows: &[ResultRow], column: &Column) -> Vec<(String, f64)> {
    methods(rows)
        .into_iter()
        .filter_map(|m| {
            let v = values_of(rows, m, column);
            (!v.is_empty()).then(|| (m.to_string(), mean_ci95(&v).0))
        })
        .collect()
}

/// The paper's values of column `k` (methods without a value left out).
pub fn paper_values(paper: &[PaperRow], k: usize) -> Vec<(String, f64)> {
    paper
        .iter()
        .filter_map(|p| p.values()[k].map(|v| (p.method.to_string(), v)))
        .collect()
}

/// `a > b > c` by value, highest first when `descending`, else `a < b < c`.
pub fn ordering(values: &[(String, f64)], descending: bool) -> String {
    let mut v = values.to_vec();
    if descending {
        v.sort_by(|a, b| b.1.total_cmp(&a.1));
    } else {
        v.sort_by(|a, b| a.1.total_cmp(&b.1));
    }
    let sep = if descending { " > " } else { " < " };
    v.iter()
        .map(|(m, _)| m.as_str())
        .collect::<Vec<_>>()
        .join(sep)
}

/// Pairs of methods that ours and the paper order the same way, of all
/// pairs both have: (agreeing, total).
pub fn concordance(ours: &[(String, f64)], paper: &[(String, f64)]) -> (usize, usize) {
    let mut agree = 0;
    let mut total = 0;
    for i in 0..ours.len() {
        for j in i + 1..ours.len() {
            let (a, b) = (&ours[i], &ours[j]);
            let (Some(pa), Some(pb)) = (
                paper.iter().find(|p| p.0 == a.0),
                paper.iter().find(|p| p.0 == b.0),
            ) else {
                continue;
            };
            total += 1;
            if (a.1 - b.1).signum() == (pa.1 - pb.1).signum() {
                agree += 1;
            }
        }
    }
    (agree, total)
}

/// The per-update clamp as the tables state it: `none`, or `[lo, hi]`.
pub fn clamp_text(clamp: Option<crate::fusion::Clamp>) -> String {
    clamp.map_or("none".to_string(), |c| format!("[{}, {}]", c.lo, c.hi))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(method: &str, seed: u64, len: Option<f64>, fitness: f64) -> ResultRow {
        ResultRow {
            method: method.into(),
            seed,
            sum_len_m: len,
            sum_alpha_d: len,
            fitness,
            augmented_occupancy: 10.0,
            coverage: 0.5,
            updates_median: 3.0,
            conflict_share: 0.25,
            fitness_observed: fitness,
            cross_entropy: 0.3,
            routes_through_obstacles: len.map(|_| 1),
            route_unobserved_share: len.map(|_| 0.1),
        }
    }

    #[test]
    fn confidence_interval_by_hand() {
        // values 1, 2, 3: mean 2, sd 1, n 3 → half-width t(2)·1/√3 = 4.303/1.732 = 2.484
        let (m, h) = mean_ci95(&[1.0, 2.0, 3.0]);
        assert!((m - 2.0).abs() < 1e-12 && (h - 4.303 / 3f64.sqrt()).abs() < 1e-9);
        assert!(mean_ci95(&[5.0]).1.is_nan());
        assert_eq!(format_ci(&[5.0], 1), "5.0");
        assert_eq!(format_ci(&[], 1), "–");
    }

    #[test]
    fn rows_round_trip_with_empty_route_columns() {
        let dir = tempfile::tempdir().unwrap();
        let rows = vec![
            row("bayes", 1, Some(1.5), 0.8),
            row("fuzzy-dombi", 1, None, 0.7),
        ];
        let p = dir.path().join("t.csv");
        crate::io::write_atomic(&p, &rows_csv(&p, &rows).unwrap()).unwrap();
        let text = std::fs::read_to_string(&p).unwrap();
        assert!(
            text.starts_with(
                "method,seed,sum_len_m,sum_alpha_d,fitness,augmented_occupancy,coverage,\
                 updates_median,conflict_share,fitness_observed,cross_entropy,\
                 routes_through_obstacles,route_unobserved_share\n"
            ),
            "{text}"
        );
        assert!(
            text.contains("fuzzy-dombi,1,,,0.7,10.0,0.5,3.0,0.25,0.7,0.3,,\n"),
            "{text}"
        );
        assert_eq!(read_rows::<ResultRow>(&p).unwrap(), rows);
    }

    #[test]
    fn paired_differences_and_their_significance() {
        // b − a = +1.0, +1.1, +0.9 on three seeds: clearly higher.
        let rows: Vec<ResultRow> = (1..=3)
            .flat_map(|s| {
                let d = [1.0, 1.1, 0.9][s as usize - 1];
                [
                    row("a", s, Some(s as f64), 0.5),
                    row("b", s, Some(s as f64 + d), 0.5),
                ]
            })
            .collect();
        let paired = paired_rows(&rows, "a", [2, 1, 4, 0]);
        assert_eq!(paired.len(), 1);
        assert!(paired[0][1].starts_with("1.00 ± "), "{:?}", paired[0]);
        assert_eq!(
            significant_vs(&rows, "a", &COLUMNS[0]),
            "paired against a, beyond noise: b higher"
        );
        assert!(significant_vs(&rows, "a", &COLUMNS[2]).starts_with("no method differs"));
        let m = means(&rows, &COLUMNS[0]);
        assert_eq!(ordering(&m, true), "b > a");
        assert_eq!(ordering(&m, false), "a < b");
    }

    #[test]
    fn concordance_counts_pairs_in_the_same_order() {
        let ours = vec![
            ("x".to_string(), 1.0),
            ("y".to_string(), 2.0),
            ("z".to_string(), 3.0),
        ];
        let paper = vec![
            ("x".to_string(), 1.0),
            ("y".to_string(), 3.0),
            ("z".to_string(), 2.0),
        ];
        assert_eq!(concordance(&ours, &paper), (2, 3));
    }
}

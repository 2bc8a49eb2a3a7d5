//! `irmodel evaluate`: scores a model's local maps against labelled truth —
//! a dataset's poses, whose true local maps come from their arenas (only
//! the model's held-out points when the dataset is its training set), or
//! sweep files (wall and cylinder rows, each row's true local map from its
//! geometry) — and prints the scores beside those of a reference model when
//! one is given or found, as text or JSON, optionally drawn to a PNG.

use super::{model_dir, model_or_default, train::DEFAULT_REFERENCE_DIR, wrote};
use crate::calibration::sweep::SweepRow;
use crate::data::dataset::Dataset;
use crate::model::evaluate::{side_by_side, side_by_side_overall};
use crate::model::samples::{evaluate_dataset, evaluate_sweeps, Subset};
use crate::model::{Evaluator, InverseSensorModel, Report};
use crate::support::error::Result;
use crate::support::paths;
use crate::world::arena::Arena;
use clap::Args;
use serde_json::{json, Value};
use std::path::{Path, PathBuf};

#[derive(Args)]
pub struct EvaluateArgs {
    /// Model folder [default: the built-in models/khepera-12-10-1, trained first if missing].
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// Dataset folder whose poses to score (true local maps from its arenas).
    #[arg(long, required_unless_present = "sweeps", conflicts_with = "sweeps")]
    pub dataset: Option<PathBuf>,
    /// A sweep file (wall and cylinder rows, true local maps from their geometry); repeatable.
    #[arg(long = "sweeps", value_name = "FILE.csv")]
    pub sweeps: Vec<PathBuf>,
    /// A reference model to print beside [default: models/khepera-reference, when it exists].
    #[arg(long)]
    pub reference: Option<PathBuf>,
    /// Print the scores as JSON (overall scores at the top level).
    #[arg(long)]
    pub json: bool,
    /// Draw the reliability diagram and the error map over the local disc to this PNG.
    #[arg(long)]
    pub png: Option<PathBuf>,
}

/// What the models are scored against.
enum Truth {
    Dataset {
        dir: PathBuf,
        data: Box<Dataset>,
        arenas: Vec<Arena>,
    },
    Sweeps {
        files: Vec<PathBuf>,
        rows: Vec<SweepRow>,
    },
}

impl Truth {
    fn load(a: &EvaluateArgs) -> Result<Self> {
        match &a.dataset {
            Some(dir) => {
                let data = Box::new(Dataset::load(dir)?);
                let arenas = data.arenas(dir)?;
                Ok(Truth::Dataset {
                    dir: dir.clone(),
                    data,
                    arenas,
                })
            }
            None => {
                let mut rows = Vec::new();
                for f in &a.sweeps {
                    rows.extend(crate::calibration::sweep::load(f)?);
                }
                if rows.is_empty() {
                    return Err(crate::support::error::Error::invalid(
                        "--sweeps: the sweep files hold no rows to score",
                    ));
                }
                Ok(Truth::Sweeps {
                    files: a.sweeps.clone(),
                    rows,
                })
            }
        }
    }
}

/// Which poses a model was scored on.
enum Scope {
    Dataset(Subset),
    Sweeps { rows: usize },
}

/// One model's evaluation.
struct Scored {
    dir: PathBuf,
    model: InverseSensorModel,
    evaluator: Evaluator,
    scope: Scope,
    /// Per sweep target: (label, rows, report); empty for a dataset.
    by_target: Vec<(String, usize, Report)>,
}

impl Truth {
    /// Local maps to score: the dataset's poses (at most) or the sweep rows.
    fn maps(&self) -> usize {
        match self {
            Truth::Dataset { data, .. } => data.samples.len(),
            Truth::Sweeps { rows, .. } => rows.len(),
        }
    }
}

fn score(dir: PathBuf, model: InverseSensorModel, truth: &Truth) -> Result<Scored> {
    // The work, local maps × cells, within the cell-update limit.
    let cells = model.spec().cells().len();
    crate::support::limits::current().check(
        crate::support::limits::Quantity::Updates,
        &format!("{} local maps × {cells} cells", truth.maps()),
        crate::support::limits::Size::product(&[truth.maps() as u64, cells as u64]),
    )?;
    let (evaluator, scope, by_target) = match truth {
        Truth::Dataset { data, arenas, .. } => {
            let (e, subset) = evaluate_dataset(model.fast(), model.metadata(), data, arenas)?;
            (e, Scope::Dataset(subset), Vec::new())
        }
        Truth::Sweeps { rows, .. } => {
            let s = evaluate_sweeps(model.fast(), rows);
            let by_target = s
                .by_target
                .iter()
                .map(|(name, n, e)| (name.clone(), *n, e.report()))
                .collect();
            (s.overall, Scope::Sweeps { rows: rows.len() }, by_target)
        }
    };
    Ok(Scored {
        dir,
        model,
        evaluator,
        scope,
        by_target,
    })
}

/// What the scores are over, in words.
fn describe(s: &Scored, truth: &Truth) -> String {
    let files = |f: &[PathBuf]| {
        f.iter()
            .map(|p| p.display().to_string())
            .collect::<Vec<_>>()
            .join(", ")
    };
    match (&s.scope, truth) {
        (Scope::Dataset(Subset::HeldOut { points }), Truth::Dataset { dir, .. }) => format!(
            "{}: the {points} points it held out of its training set {}",
            s.dir.display(),
            dir.display()
        ),
        (_, Truth::Dataset { dir, .. }) => {
            format!("{}: every pose of {}", s.dir.display(), dir.display())
        }
        (_, Truth::Sweeps { files: f, rows }) => format!(
            "{}: {} sweep rows of {}",
            s.dir.display(),
            rows.len(),
            files(f)
        ),
    }
}

/// A column label: the architecture's sizes, e.g. `12-10-1`.
fn label(s: &Scored) -> String {
    let arch = &s.model.metadata().architecture;
    let sizes = arch.split_whitespace().next().unwrap_or(arch);
    if s.model.metadata().reference {
        format!("{sizes} (ref.)")
    } else {
        sizes.to_string()
    }
}

/// The JSON of one model: its overall scores at the top level (`mse`,
/// `brier_occupied`, `brier_free`, `skill`, `cross_entropy`, `ece`,
/// `cells`, …), the breakdowns under `by_range`, `by_bearing` and, for
/// sweeps, `by_target`.
fn to_json(s: &Scored, truth: &Truth) -> Value {
    let mut v = serde_json::to_value(s.evaluator.report()).unwrap_or(Value::Null);
    if let Value::Object(map) = &mut v {
        map.insert("model".into(), json!(s.dir));
        map.insert(
            "architecture".into(),
            json!(s.model.metadata().architecture),
        );
        match truth {
            Truth::Dataset { dir, .. } => {
                map.insert("dataset".into(), json!(dir));
            }
            Truth::Sweeps { files, .. } => {
                map.insert("sweeps".into(), json!(files));
            }
        }
        let subset = match &s.scope {
            Scope::Dataset(Subset::HeldOut { points }) => json!({ "held_out_points": points }),
            Scope::Dataset(Subset::All) => json!("all"),
            Scope::Sweeps { rows } => json!({ "sweep_rows": rows }),
        };
        map.insert("subset".into(), subset);
        if !s.by_target.is_empty() {
            let targets: Vec<Value> = s
                .by_target
                .iter()
                .map(|(name, rows, r)| {
                    let mut t = serde_json::to_value(&r.overall).unwrap_or(Value::Null);
                    if let Value::Object(m) = &mut t {
                        m.insert("target".into(), json!(name));
                        m.insert("rows".into(), json!(rows));
                        m.insert("prior".into(), json!(r.prior));
                    }
                    t
                })
                .collect();
            map.insert("by_target".into(), Value::Array(targets));
        }
    }
    v
}

pub fn run(a: &EvaluateArgs) -> Result<()> {
    if let Some(png) = &a.png {
        let model = model_dir(a.model.as_deref());
        let mut inputs = vec![paths::named("--model", &model)];
        inputs.extend(a.dataset.as_deref().map(|d| paths::named("--dataset", d)));
        inputs.extend(a.sweeps.iter().map(|s| paths::named("--sweeps", s)));
        inputs.extend(
            a.reference
                .as_deref()
                .map(|r| paths::named("--reference", r)),
        );
        let reference = Path::new(DEFAULT_REFERENCE_DIR);
        if a.reference.is_none() && reference.exists() {
            inputs.push(paths::named("the default reference", reference));
        }
        paths::check(&inputs, &[paths::named("--png", png)])?;
    }
    let truth = Truth::load(a)?;
    let main = score(
        model_dir(a.model.as_deref()),
        model_or_default(a.model.as_deref())?,
        &truth,
    )?;
    let reference_dir = a.reference.clone().or_else(|| {
        let d = PathBuf::from(DEFAULT_REFERENCE_DIR);
        d.join(crate::model::METADATA_FILE).exists().then_some(d)
    });
    let reference = match reference_dir {
        Some(d) if d != main.dir => {
            let m = InverseSensorModel::load(&d)?;
            Some(score(d, m, &truth)?)
        }
        _ => None,
    };
    let all: Vec<&Scored> = std::iter::once(&main).chain(&reference).collect();
    if a.json {
        let mut v = to_json(&main, &truth);
        if let (Value::Object(map), Some(r)) = (&mut v, &reference) {
            map.insert("reference".into(), to_json(r, &truth));
        }
        super::stdout(&format!(
            "{}\n",
            serde_json::to_string_pretty(&v).unwrap_or_default()
        ))?;
    } else {
        super::stdout(&text(&all, &truth))?;
    }
    if let Some(r) = &reference {
        if let (Scope::Dataset(Subset::HeldOut { .. }), Scope::Dataset(Subset::HeldOut { .. })) =
            (&main.scope, &r.scope)
        {
            if main.model.metadata().validation_points != r.model.metadata().validation_points {
                eprintln!(
                    "note: the reference held out other points than the model (trained with another seed?): the two columns score different poses"
                );
            }
        }
    }
    if let Some(png) = &a.png {
        draw(&all, png)?;
        wrote(png);
    }
    Ok(())
}

/// The text report: what was scored, the scores side by side and, for
/// sweeps, the overall scores of each target.
fn text(all: &[&Scored], truth: &Truth) -> String {
    let mut out = String::new();
    for s in all {
        out.push_str(&describe(s, truth));
        out.push('\n');
    }
    let labels: Vec<String> = all.iter().map(|s| label(s)).collect();
    let reports: Vec<Report> = all.iter().map(|s| s.evaluator.report()).collect();
    let columns: Vec<(&str, &Report)> = labels
        .iter()
        .map(String::as_str)
        .zip(reports.iter())
        .collect();
    out.push_str(&side_by_side(&columns));
    for (k, (name, rows, _)) in all[0].by_target.iter().enumerate() {
        out.push_str(&format!("\n{name} ({rows} rows):\n"));
        let columns: Vec<(&str, &Report)> = all
            .iter()
            .zip(&labels)
            .filter_map(|(s, l)| Some((l.as_str(), &s.by_target.get(k)?.2)))
            .collect();
        out.push_str(&side_by_side_overall(&columns));
    }
    out
}

/// The reliability diagram and each model's error map.
fn draw(all: &[&Scored], png: &Path) -> Result<()> {
    let reports: Vec<_> = all.iter().map(|s| s.evaluator.report()).collect();
    let labels: Vec<String> = all.iter().map(|s| label(s)).collect();
    let cells: Vec<_> = all.iter().map(|s| s.evaluator.cell_errors()).collect();
    let panels: Vec<crate::plot::evaluate::Evaluated> = (0..all.len())
        .map(|k| crate::plot::evaluate::Evaluated {
            label: &labels[k],
            report: &reports[k],
            cells: &cells[k],
        })
        .collect();
    crate::plot::evaluate::plot_evaluation(&all[0].model.spec(), &panels, png)
}

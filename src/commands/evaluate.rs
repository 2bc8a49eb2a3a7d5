//! `irmodel evaluate`: scores a model's local maps against labelled truth —
//! a dataset's poses, whose true local maps come from their arenas (only
//! the model's held-out points when the dataset is its training set) —
//! and prints the scores beside those of a reference model when one is
//! given or found, as text or JSON, optionally drawn to a PNG.

use super::{model_dir, model_or_default, train::DEFAULT_REFERENCE_DIR, wrote};
use crate::dataset::Dataset;
use crate::error::Result;
use crate::model::evaluate::side_by_side;
use crate::model::samples::{evaluate_dataset, Subset};
use crate::model::{Evaluator, InverseSensorModel};
use clap::Args;
use serde_json::{json, Value};
use std::path::{Path, PathBuf};

#[derive(Args)]
pub struct EvaluateArgs {
    /// Model folder [default: the built-in models/khepera-12-10-1, trained first if missing].
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// Dataset folder whose poses to score (true local maps from its arenas).
    #[arg(long)]
    pub dataset: PathBuf,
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

/// One model's evaluation.
struct Scored {
    dir: PathBuf,
    model: InverseSensorModel,
    evaluator: Evaluator,
    subset: Subset,
}

fn score(
    dir: PathBuf,
    model: InverseSensorModel,
    data: &Dataset,
    arenas: &[crate::arena::Arena],
) -> Result<Scored> {
    let (evaluator, subset) = evaluate_dataset(model.fast(), model.metadata(), data, arenas)?;
    Ok(Scored {
        dir,
        model,
        evaluator,
        subset,
    })
}

/// What the scores are over, in words.
fn describe(s: &Scored, dataset: &Path) -> String {
    match s.subset {
        Subset::HeldOut { points } => format!(
            "{}: the {points} points it held out of its training set {}",
            s.dir.display(),
            dataset.display()
        ),
        Subset::All => format!("{}: every pose of {}", s.dir.display(), dataset.display()),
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

fn to_json(s: &Scored, dataset: &Path) -> Value {
    let mut v = serde_json::to_value(s.evaluator.report()).unwrap_or(Value::Null);
    if let Value::Object(map) = &mut v {
        map.insert("model".into(), json!(s.dir));
        map.insert(
            "architecture".into(),
            json!(s.model.metadata().architecture),
        );
        map.insert("dataset".into(), json!(dataset));
        map.insert(
            "subset".into(),
            match s.subset {
                Subset::HeldOut { points } => json!({ "held_out_points": points }),
                Subset::All => json!("all"),
            },
        );
    }
    v
}

pub fn run(a: &EvaluateArgs) -> Result<()> {
    let data = Dataset::load(&a.dataset)?;
    let arenas = data.arenas(&a.dataset)?;
    let main = score(
        model_dir(a.model.as_deref()),
        model_or_default(a.model.as_deref())?,
        &data,
        &arenas,
    )?;
    let reference_dir = a.reference.clone().or_else(|| {
        let d = PathBuf::from(DEFAULT_REFERENCE_DIR);
        d.join(crate::model::METADATA_FILE).exists().then_some(d)
    });
    let reference = match reference_dir {
        Some(d) if d != main.dir => {
            let m = InverseSensorModel::load(&d)?;
            Some(score(d, m, &data, &arenas)?)
        }
        _ => None,
    };
    let all: Vec<&Scored> = std::iter::once(&main).chain(&reference).collect();
    if a.json {
        let mut v = to_json(&main, &a.dataset);
        if let (Value::Object(map), Some(r)) = (&mut v, &reference) {
            map.insert("reference".into(), to_json(r, &a.dataset));
        }
        println!("{}", serde_json::to_string_pretty(&v).unwrap_or_default());
    } else {
        for s in &all {
            println!("{}", describe(s, &a.dataset));
        }
        let reports: Vec<(String, crate::model::Report)> = all
            .iter()
            .map(|s| (label(s), s.evaluator.report()))
            .collect();
        let columns: Vec<(&str, &crate::model::Report)> =
            reports.iter().map(|(l, r)| (l.as_str(), r)).collect();
        print!("{}", side_by_side(&columns));
    }
    if let Some(r) = &reference {
        if let (Subset::HeldOut { .. }, Subset::HeldOut { .. }) = (&main.subset, &r.subset) {
            if main.model.metadata().validation_points != r.model.metadata().validation_points {
                eprintln!(
                    "note: the reference held out other points than the model (trained with another seed?): the two columns score different poses"
                );
            }
        }
    }
    if let Some(png) = &a.png {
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
        crate::plot::evaluate::plot_evaluation(&main.model.spec(), &panels, png)?;
        wrote(png);
    }
    Ok(())
}

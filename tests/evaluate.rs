//! `irmodel evaluate` end to end: the JSON keys the issue names, sweep
//! targets scored apart, a dataset's held-out points, the PNG, and clear
//! one-line errors.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn irmodel(args: &[&str], cwd: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_irmodel"))
        .args(args)
        .current_dir(cwd)
        .output()
        .expect("runs")
}

fn ok(args: &[&str], cwd: &Path) -> String {
    let o = irmodel(args, cwd);
    assert!(
        o.status.success(),
        "{args:?} failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8(o.stdout).unwrap()
}

/// A small dataset and a model trained on it briefly (the pipeline, not
/// the model's quality, is under test).
fn setup(tmp: &Path) -> (PathBuf, PathBuf) {
    let ds = tmp.join("ds");
    let model = tmp.join("model");
    ok(
        &[
            "dataset",
            "--points",
            "12",
            "--rotations",
            "8",
            "--out",
            ds.to_str().unwrap(),
        ],
        tmp,
    );
    ok(
        &[
            "train",
            "--dataset",
            ds.to_str().unwrap(),
            "--out",
            model.to_str().unwrap(),
            "--max-steps",
            "4000",
            "--block",
            "1000",
        ],
        tmp,
    );
    (ds, model)
}

#[test]
fn evaluate_scores_sweeps_and_datasets() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let (ds, model) = setup(dir);
    let model = model.to_str().unwrap();
    ok(
        &[
            "sweep",
            "simulate",
            "--targets",
            "wall,cylinder:12.5",
            "--gaps",
            "5,20",
            "--bearings",
            "0,90,180",
            "--out",
            "s.csv",
        ],
        dir,
    );
    let out = ok(
        &[
            "evaluate", "--model", model, "--sweeps", "s.csv", "--json", "--png", "e.png",
        ],
        dir,
    );
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    for k in [
        "mse",
        "brier_occupied",
        "brier_free",
        "skill",
        "cross_entropy",
        "ece",
        "cells",
    ] {
        assert!(v[k].is_number(), "top-level `{k}` missing: {out}");
    }
    assert_eq!(v["by_range"].as_array().unwrap().len(), 4);
    assert_eq!(v["by_bearing"].as_array().unwrap().len(), 8);
    let targets = v["by_target"].as_array().unwrap();
    let names: Vec<&str> = targets
        .iter()
        .map(|t| t["target"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["wall", "cylinder r=12.5 mm"]);
    assert!(targets.iter().all(|t| t["rows"] == 6));
    let cells: u64 = targets.iter().map(|t| t["cells"].as_u64().unwrap()).sum();
    assert_eq!(v["cells"].as_u64(), Some(cells));
    // 12 rows of the 441 cells of the default local map (R 60 mm, 5 mm cells).
    assert_eq!(v["body_cells"].as_u64().unwrap() + cells, 12 * 441);
    assert!(std::fs::metadata(dir.join("e.png")).unwrap().len() > 1000);

    // A reference learner (a few Adam steps here) is printed beside the
    // model, and refused for mapping.
    let reference = dir.join("ref");
    ok(
        &[
            "train",
            "--reference",
            "--reference-layers",
            "16,16",
            "--reference-steps",
            "30",
            "--dataset",
            ds.to_str().unwrap(),
            "--out",
            reference.to_str().unwrap(),
        ],
        dir,
    );
    assert!(reference.join("timing.json").is_file());
    let with_ref = ok(
        &[
            "evaluate",
            "--model",
            model,
            "--reference",
            reference.to_str().unwrap(),
            "--sweeps",
            "s.csv",
            "--json",
        ],
        dir,
    );
    let r: serde_json::Value = serde_json::from_str(&with_ref).unwrap();
    assert_eq!(r["mse"], v["mse"]);
    assert!(r["reference"]["architecture"]
        .as_str()
        .unwrap()
        .starts_with("12-16-16-1"));
    assert_eq!(r["reference"]["cells"], v["cells"]);
    let o = irmodel(
        &[
            "map",
            "--fusion",
            "bayes",
            "--model",
            reference.to_str().unwrap(),
            "--out",
            "map",
        ],
        dir,
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains("reference"), "{err}");
    assert!(!dir.join("map").exists());

    // The text form names both targets; the same run twice, the same bytes.
    let text = ok(&["evaluate", "--model", model, "--sweeps", "s.csv"], dir);
    assert!(text.contains("wall (6 rows)") && text.contains("cylinder r=12.5 mm (6 rows)"));
    assert_eq!(
        text,
        ok(&["evaluate", "--model", model, "--sweeps", "s.csv"], dir)
    );

    // Its own training set: only the held-out points are scored.
    let out = ok(
        &[
            "evaluate",
            "--model",
            model,
            "--dataset",
            ds.to_str().unwrap(),
            "--json",
        ],
        dir,
    );
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let held = v["subset"]["held_out_points"].as_u64().unwrap();
    assert!(held >= 1);
    assert_eq!(
        v["cells"].as_u64().unwrap() + v["body_cells"].as_u64().unwrap(),
        held * 8 * 441
    );
}

#[test]
fn evaluate_errors_are_one_line() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    std::fs::write(
        dir.join("bad.csv"),
        "target,radius_mm,gap_mm,bearing_deg,ir0,ir1,ir2,ir3,ir4,ir5,ir6,ir7\nwall,,5,0,1,2,3\n",
    )
    .unwrap();
    let o = irmodel(
        &["evaluate", "--model", "nowhere", "--sweeps", "bad.csv"],
        dir,
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(err.contains("bad.csv") && err.contains("line 2"), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    // Neither --dataset nor --sweeps.
    assert!(!irmodel(&["evaluate", "--model", "m"], dir).status.success());
}

//! Inputs are never outputs: before a command reads or writes anything, it
//! names every path it reads and every path it writes, and [`check`]
//! refuses an output that is, contains or lies inside an input (a folder
//! output replaces everything under it; a file written into an input
//! folder changes that input), and two outputs that are, or nest in, one
//! another. Paths are compared resolved: made absolute, with symlinks
//! followed as far as the path exists and `.`/`..` applied beyond.

use crate::support::error::{Error, Result};
use std::path::{Component, Path, PathBuf};

/// A path a command reads or writes, with the flag (or role) that names it
/// in messages.
#[derive(Clone, Copy, Debug)]
pub struct Named<'a> {
    pub flag: &'a str,
    pub path: &'a Path,
}

/// Shorthand for a [`Named`] path.
pub fn named<'a>(flag: &'a str, path: &'a Path) -> Named<'a> {
    Named { flag, path }
}

/// An input given as a built-in name or a file (`--arena khepera-maze`,
/// `--ir-profile default`): a path only if such a file or folder exists.
pub fn name_or_path<'a>(flag: &'a str, value: &'a str) -> Option<Named<'a>> {
    let p = Path::new(value);
    p.exists().then_some(Named { flag, path: p })
}

/// `path` made absolute, with symlinks resolved as far as it exists and
/// the missing rest appended with `.` dropped and `..` applied.
pub fn resolve(path: &Path) -> Result<PathBuf> {
    let absolute = if path.is_absolute() {
        path.to_path_buf()
    } else {
        std::env::current_dir()
            .map_err(|e| Error::io(".", e))?
            .join(path)
    };
    // The longest prefix that exists, canonicalised, then the rest.
    let parts: Vec<Component> = absolute.components().collect();
    for split in (0..=parts.len()).rev() {
        let head: PathBuf = parts[..split].iter().collect();
        if let Ok(mut out) = head.canonicalize() {
            for c in &parts[split..] {
                match c {
                    Component::CurDir => {}
                    Component::ParentDir => {
                        out.pop();
                    }
                    other => out.push(other.as_os_str()),
                }
            }
            return Ok(out);
        }
    }
    Ok(absolute)
}

/// Refuses, with one line naming both paths, an output of `outputs` that
/// is, contains or lies inside an input of `inputs`, and two outputs that
/// are or contain one another.
pub fn check(inputs: &[Named], outputs: &[Named]) -> Result<()> {
    let resolved =
        |list: &[Named]| -> Result<Vec<PathBuf>> { list.iter().map(|n| resolve(n.path)).collect() };
    let (ins, outs) = (resolved(inputs)?, resolved(outputs)?);
    let relation = |a: &Path, b: &Path| {
        if a == b {
            Some("is")
        } else if b.starts_with(a) {
            Some("contains")
        } else if a.starts_with(b) {
            Some("lies inside")
        } else {
            None
        }
    };
    let refuse = |out: &Named, r: &str, other: String, why: &str| {
        Error::invalid(format!(
            "output {} {} {r} {other}: {why}",
            out.flag,
            out.path.display()
        ))
    };
    for (o, out) in outputs.iter().zip(&outs) {
        for (i, inp) in inputs.iter().zip(&ins) {
            if let Some(r) = relation(out, inp) {
                let input = format!("the input {} {}", i.flag, i.path.display());
                return Err(refuse(o, r, input, "an output may not overwrite an input"));
            }
        }
    }
    for (k, (a, pa)) in outputs.iter().zip(&outs).enumerate() {
        for (b, pb) in outputs.iter().zip(&outs).skip(k + 1) {
            if let Some(r) = relation(pa, pb) {
                let other = format!("output {} {}", b.flag, b.path.display());
                return Err(refuse(
                    a,
                    r,
                    other,
                    "two outputs of one run must be different files",
                ));
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn outputs_that_touch_inputs_or_each_other_are_refused() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        std::fs::create_dir_all(d.join("data")).unwrap();
        std::fs::write(d.join("data/poses.csv"), "x").unwrap();
        let data = d.join("data");
        let same = d.join("./data/../data");
        let inside = d.join("data/model");
        let other = d.join("model");
        let ok = |o: &Path| check(&[named("--dataset", &data)], &[named("--out", o)]);
        for bad in [&data, &same, &inside, &d.to_path_buf()] {
            let e = ok(bad).unwrap_err().to_string();
            assert!(e.contains("--out") && e.contains("--dataset"), "{e}");
        }
        assert!(ok(&other).is_ok());
        let png = d.join("p.toml");
        let e = check(&[], &[named("--out", &png), named("--png", &png)])
            .unwrap_err()
            .to_string();
        assert!(e.contains("two outputs"), "{e}");
        #[cfg(unix)]
        {
            std::os::unix::fs::symlink(&data, d.join("link")).unwrap();
            assert!(ok(&d.join("link")).is_err());
            assert!(ok(&d.join("link/new")).is_err());
        }
    }
}

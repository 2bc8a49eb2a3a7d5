//! The dependency order written in `src/lib.rs` is the real one: every
//! module uses only modules listed before it, the library proper prints
//! nothing and knows no command line, and `main.rs` only reaches the
//! command layer. This reads the source tree, so the documented layering
//! cannot drift from the code.

use std::collections::BTreeSet;
use std::fs;
use std::path::{Path, PathBuf};

const SRC: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/src");

/// The layer list between the `<!-- layers -->` markers of `lib.rs`.
fn layers() -> Vec<String> {
    let lib = fs::read_to_string(Path::new(SRC).join("lib.rs")).unwrap();
    let start = lib.find("<!-- layers -->").expect("layer list in lib.rs");
    let end = lib.find("<!-- /layers -->").expect("end of the layer list");
    lib[start..end]
        .split('`')
        .skip(1)
        .step_by(2)
        .map(str::to_string)
        .collect()
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in fs::read_dir(dir).unwrap() {
        let p = entry.unwrap().path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|e| e == "rs") {
            out.push(p);
        }
    }
}

/// The top-level module a file under `src/` belongs to.
fn module_of(file: &Path) -> String {
    let rel = file.strip_prefix(SRC).unwrap();
    let first = rel
        .components()
        .next()
        .unwrap()
        .as_os_str()
        .to_string_lossy();
    first.trim_end_matches(".rs").to_string()
}

/// The file's code without its `#[cfg(test)]` module (tests may use anything).
fn code_of(file: &Path) -> String {
    let text = fs::read_to_string(file).unwrap();
    match text.find("#[cfg(test)]") {
        Some(i) => text[..i].to_string(),
        None => text,
    }
}

/// Top-level modules named by `crate::x` paths and `use crate::{x, y::z}` groups.
fn crate_refs(code: &str) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    for (i, _) in code.match_indices("crate::") {
        let rest = &code[i + "crate::".len()..];
        if let Some(group) = rest.strip_prefix('{') {
            let mut depth = 0;
            let mut token = String::new();
            let mut at_item_start = true;
            for c in group.chars() {
                match c {
                    '{' => depth += 1,
                    '}' if depth == 0 => break,
                    '}' => depth -= 1,
                    ',' if depth == 0 => at_item_start = true,
                    _ => {}
                }
                if depth == 0 && at_item_start {
                    if c.is_alphanumeric() || c == '_' {
                        token.push(c);
                    } else if !token.is_empty() {
                        out.insert(std::mem::take(&mut token));
                        at_item_start = c == ',';
                    }
                }
            }
            if !token.is_empty() {
                out.insert(token);
            }
        } else {
            let name: String = rest
                .chars()
                .take_while(|c| c.is_alphanumeric() || *c == '_')
                .collect();
            if !name.is_empty() && name.chars().next().is_some_and(|c| c.is_lowercase()) {
                out.insert(name);
            }
        }
    }
    out
}

#[test]
fn every_module_uses_only_the_modules_listed_before_it() {
    let order = layers();
    assert!(order.len() >= 10, "layer list: {order:?}");
    let mut files = Vec::new();
    rust_files(Path::new(SRC), &mut files);
    let mut problems = Vec::new();
    for f in &files {
        let m = module_of(f);
        if m == "lib" || m == "main" {
            continue;
        }
        let Some(own) = order.iter().position(|x| *x == m) else {
            problems.push(format!(
                "{}: module `{m}` is not in lib.rs's layer list",
                f.display()
            ));
            continue;
        };
        for r in crate_refs(&code_of(f)) {
            match order.iter().position(|x| *x == r) {
                Some(k) if k <= own => {}
                Some(_) => problems.push(format!(
                    "{}: `{m}` uses `{r}`, which lib.rs lists after it",
                    f.display()
                )),
                None if r == "Result" || r == "Error" => {}
                None => problems.push(format!("{}: `{m}` uses unlisted `{r}`", f.display())),
            }
        }
    }
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

#[test]
fn the_library_prints_nothing_and_knows_no_command_line() {
    let order = layers();
    let last_library = order.iter().position(|m| m == "experiment").unwrap();
    let mut files = Vec::new();
    rust_files(Path::new(SRC), &mut files);
    let mut problems = Vec::new();
    for f in &files {
        let m = module_of(f);
        let Some(k) = order.iter().position(|x| *x == m) else {
            continue;
        };
        if k > last_library {
            continue;
        }
        let code = code_of(f);
        for banned in [
            "clap",
            "indicatif",
            "println!",
            "eprintln!",
            "print!(",
            "eprint!(",
        ] {
            if code.contains(banned) {
                problems.push(format!(
                    "{}: library module `{m}` uses `{banned}`",
                    f.display()
                ));
            }
        }
    }
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

#[test]
fn main_only_parses_and_calls_the_command_layer() {
    let main = fs::read_to_string(Path::new(SRC).join("main.rs")).unwrap();
    for (i, _) in main.match_indices("irmodel::") {
        let rest = &main[i + "irmodel::".len()..];
        assert!(
            rest.starts_with("commands"),
            "main.rs reaches past the command layer: irmodel::{}",
            &rest[..rest.len().min(30)]
        );
    }
    assert!(!main.contains("println!"), "main.rs prints");
}

#[test]
fn the_reference_scanner_finds_grouped_and_plain_paths() {
    let refs = crate_refs("use crate::{arena::Arena, grid::{Grid, GridSpec}, io};\nlet x = crate::rng::rng_for(1, 2);");
    let want: BTreeSet<String> = ["arena", "grid", "io", "rng"].map(String::from).into();
    assert_eq!(refs, want);
}

//! Output folders written as a whole. A command that writes an `--out`
//! folder writes every file into a staging folder beside it
//! (`<out>.staging-<pid>`); only when all of them are written does
//! [`StagedDir::commit`] swap it in: the old `<out>` is renamed to
//! `<out>.prev`, the staging folder to `<out>`, and `<out>.prev` is removed.
//! A run that fails at any point before the swap leaves the earlier `<out>`
//! byte-identical and removes its staging folder; no file of an earlier run
//! survives beside the new ones.
//!
//! An interrupted swap is repaired by the next run on the same `<out>`: if
//! `<out>` is missing but `<out>.prev` exists, the previous folder is put
//! back; a leftover `<out>.prev` beside a complete `<out>` is removed, and
//! so are staging folders of processes that no longer run.
//!
//! Files outside any folder that form one result (a profile and its PNG)
//! are staged and swapped in together by [`StagedFiles`].
//!
//! Safety: a folder is only ever replaced if it is empty or carries the
//! marker file [`MARKER`] that every staged folder gets, so `--out .` or
//! `--out ~/Documents` can never delete a folder irmodel did not write.

use crate::support::error::{Error, Result};
use std::fs;
use std::path::{Path, PathBuf};

/// The file every staged output folder holds, naming what wrote it.
pub const MARKER: &str = ".irmodel-output";

/// A staging folder for `out`; see the module docs.
#[derive(Debug)]
pub struct StagedDir {
    out: PathBuf,
    staging: PathBuf,
    /// The outermost parent folder this run created (removed on failure).
    created: Option<PathBuf>,
    done: bool,
}

fn sibling(out: &Path, suffix: &str) -> PathBuf {
    let mut name = out.file_name().unwrap_or_default().to_os_string();
    name.push(suffix);
    out.with_file_name(name)
}

/// Whether `dir` may be replaced: missing, empty, or marked as ours.
fn replaceable(dir: &Path) -> Result<bool> {
    if !dir.exists() {
        return Ok(true);
    }
    if !dir.is_dir() {
        return Ok(false);
    }
    let mut entries = fs::read_dir(dir).map_err(|e| Error::io(dir, e))?;
    Ok(entries.next().is_none() || dir.join(MARKER).is_file())
}

/// Whether process `pid` is running (always true where that is unknown).
fn alive(pid: u32) -> bool {
    let proc = Path::new("/proc");
    !proc.is_dir() || proc.join(pid.to_string()).exists()
}

impl StagedDir {
    /// Prepares a fresh staging folder for `out`, after repairing an
    /// interrupted earlier swap. Refuses an `out` that is not a folder
    /// name (`.`, `/`), or an existing folder irmodel did not write.
    pub fn new(out: &Path) -> Result<StagedDir> {
        let name = out.file_name().filter(|n| !n.is_empty()).ok_or_else(|| {
            Error::invalid(format!(
                "output folder `{}`: expected a path ending in a folder name",
                out.display()
            ))
        })?;
        let prev = sibling(out, ".prev");
        if prev.is_dir() && replaceable(&prev)? {
            if out.exists() {
                fs::remove_dir_all(&prev).map_err(|e| Error::io(&prev, e))?;
            } else {
                fs::rename(&prev, out).map_err(|e| Error::io(out, e))?;
            }
        }
        if !replaceable(out)? {
            return Err(Error::invalid(format!(
                "output folder {}: exists and was not written by irmodel (no {MARKER} file); refusing to replace it: remove it or choose another output folder",
                out.display()
            )));
        }
        let parent = match out.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        let created = parent
            .ancestors()
            .take_while(|a| !a.as_os_str().is_empty() && !a.exists())
            .last()
            .map(Path::to_path_buf);
        fs::create_dir_all(&parent).map_err(|e| Error::io(&parent, e))?;
        let stale_prefix = format!("{}.staging-", name.to_string_lossy());
        if let Ok(entries) = fs::read_dir(&parent) {
            for entry in entries.flatten() {
                let file_name = entry.file_name();
                let Some(pid) = file_name
                    .to_str()
                    .and_then(|n| n.strip_prefix(&stale_prefix))
                    .and_then(|p| p.parse::<u32>().ok())
                else {
                    continue;
                };
                if pid == std::process::id() || !alive(pid) {
                    let _ = fs::remove_dir_all(entry.path());
                }
            }
        }
        let staging = sibling(out, &format!(".staging-{}", std::process::id()));
        fs::create_dir_all(&staging).map_err(|e| Error::io(&staging, e))?;
        let staged = StagedDir {
            out: out.to_path_buf(),
            staging,
            created,
            done: false,
        };
        crate::support::io::write_string(
            &staged.staging.join(MARKER),
            "written by irmodel; the next run into this output folder replaces this whole folder\n",
        )?;
        Ok(staged)
    }

    /// The folder to write the outputs into.
    pub fn path(&self) -> &Path {
        &self.staging
    }

    /// The folder the outputs end up in.
    pub fn out(&self) -> &Path {
        &self.out
    }

    /// Swaps the staging folder in (see the module docs).
    pub fn commit(self) -> Result<()> {
        self.commit_with(|_| Ok(()))
    }

    /// [`StagedDir::commit`] with a hook called before each step
    /// (0: rename `<out>` to `<out>.prev`, 1: staging to `<out>`, 2: remove
    /// `<out>.prev`); an error from it stops the swap there, as a failing
    /// rename would. For tests of interrupted swaps.
    pub fn commit_with(mut self, mut hook: impl FnMut(u8) -> Result<()>) -> Result<()> {
        let prev = sibling(&self.out, ".prev");
        if !replaceable(&self.out)? {
            return Err(Error::invalid(format!(
                "output folder {}: was replaced during the run by a folder irmodel did not write; refusing to replace it",
                self.out.display()
            )));
        }
        let had_old = self.out.exists();
        if had_old {
            hook(0)?;
            fs::rename(&self.out, &prev).map_err(|e| Error::io(&self.out, e))?;
        }
        if let Err(e) = hook(1)
            .and_then(|_| fs::rename(&self.staging, &self.out).map_err(|e| Error::io(&self.out, e)))
        {
            if had_old {
                let _ = fs::rename(&prev, &self.out); // put the old folder back
            }
            return Err(e);
        }
        self.done = true;
        if had_old {
            hook(2)?;
            fs::remove_dir_all(&prev).map_err(|e| Error::io(&prev, e))?;
        }
        Ok(())
    }
}

impl Drop for StagedDir {
    /// A run that did not commit leaves no staging folder behind.
    fn drop(&mut self) {
        if !self.done {
            let _ = fs::remove_dir_all(&self.staging);
            if let Some(dir) = &self.created {
                let _ = fs::remove_dir_all(dir);
            }
        }
    }
}

/// Several files outside any `--out` folder that are one result (a
/// profile and its PNG): each is written to a staging sibling
/// (`.<name>.staged-<pid>`) by [`StagedFiles::stage`]; only when all are
/// written does [`StagedFiles::commit`] rename them into place, and if a
/// rename fails the files already swapped get their old versions back.
/// A run that fails before the commit leaves every file as it was.
#[derive(Debug, Default)]
pub struct StagedFiles {
    /// (final path, staging path) of each file, in staging order.
    files: Vec<(PathBuf, PathBuf)>,
    done: bool,
}

impl StagedFiles {
    pub fn new() -> StagedFiles {
        StagedFiles::default()
    }

    /// The staging path to write `path`'s new content to.
    pub fn stage(&mut self, path: &Path) -> Result<PathBuf> {
        let name = path
            .file_name()
            .ok_or_else(|| Error::invalid(format!("{}: not a file path", path.display())))?;
        let mut staged = std::ffi::OsString::from(".");
        staged.push(name);
        staged.push(format!(".staged-{}", std::process::id()));
        let staged = path.with_file_name(staged);
        self.files.push((path.to_path_buf(), staged.clone()));
        Ok(staged)
    }

    /// Renames every staged file into place (see the type's docs).
    pub fn commit(mut self) -> Result<()> {
        let backup = |p: &Path| sibling(p, &format!(".prev-{}", std::process::id()));
        let mut swapped: Vec<(PathBuf, bool)> = Vec::new();
        let mut result = Ok(());
        for (path, staged) in &self.files {
            let had_old = path.is_file();
            let step = (|| {
                if had_old {
                    fs::rename(path, backup(path))?;
                }
                fs::rename(staged, path)
            })();
            if let Err(e) = step {
                if had_old && !path.exists() {
                    let _ = fs::rename(backup(path), path);
                }
                result = Err(Error::io(path, e));
                break;
            }
            swapped.push((path.clone(), had_old));
        }
        if result.is_err() {
            for (path, had_old) in swapped.iter().rev() {
                let _ = fs::remove_file(path);
                if *had_old {
                    let _ = fs::rename(backup(path), path);
                }
            }
            return result;
        }
        self.done = true;
        for (path, had_old) in &swapped {
            if *had_old {
                let _ = fs::remove_file(backup(path));
            }
        }
        Ok(())
    }
}

impl Drop for StagedFiles {
    /// Files staged but not committed are removed.
    fn drop(&mut self) {
        if !self.done {
            for (_, staged) in &self.files {
                let _ = fs::remove_file(staged);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::BTreeMap;

    #[test]
    fn staged_files_swap_in_together_or_not_at_all() {
        let dir = tempfile::tempdir().unwrap();
        let (a, b) = (dir.path().join("p.toml"), dir.path().join("p.png"));
        fs::write(&a, "old a").unwrap();
        fs::write(&b, "old b").unwrap();
        {
            let mut s = StagedFiles::new();
            fs::write(s.stage(&a).unwrap(), "new a").unwrap();
            let _ = s.stage(&b).unwrap(); // never written: the run failed
        }
        assert_eq!(fs::read_to_string(&a).unwrap(), "old a");
        assert_eq!(
            fs::read_dir(dir.path()).unwrap().count(),
            2,
            "no staging file left"
        );
        let mut s = StagedFiles::new();
        fs::write(s.stage(&a).unwrap(), "new a").unwrap();
        let _ = s.stage(&b).unwrap(); // staged path missing: the rename fails
        assert!(s.commit().is_err());
        assert_eq!(fs::read_to_string(&a).unwrap(), "old a");
        assert_eq!(fs::read_to_string(&b).unwrap(), "old b");
        let mut s = StagedFiles::new();
        fs::write(s.stage(&a).unwrap(), "new a").unwrap();
        fs::write(s.stage(&b).unwrap(), "new b").unwrap();
        s.commit().unwrap();
        assert_eq!(fs::read_to_string(&b).unwrap(), "new b");
        assert_eq!(fs::read_dir(dir.path()).unwrap().count(), 2);
    }

    /// Every file under `dir` with its bytes.
    fn snapshot(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
        let mut out = BTreeMap::new();
        let mut stack = vec![dir.to_path_buf()];
        while let Some(d) = stack.pop() {
            for e in fs::read_dir(&d).unwrap().flatten() {
                let p = e.path();
                if p.is_dir() {
                    stack.push(p);
                } else {
                    out.insert(p.strip_prefix(dir).unwrap().into(), fs::read(&p).unwrap());
                }
            }
        }
        out
    }

    /// A run writing `files` (name, content), failing before file `fail_at`.
    fn run(out: &Path, files: &[(&str, &str)], fail_at: Option<usize>) -> Result<()> {
        let staged = StagedDir::new(out)?;
        for (k, (name, text)) in files.iter().enumerate() {
            if fail_at == Some(k) {
                return Err(Error::invalid("injected failure"));
            }
            crate::support::io::write_string(&staged.path().join(name), text)?;
        }
        staged.commit()
    }

    fn siblings(dir: &Path) -> Vec<String> {
        let mut names: Vec<String> = fs::read_dir(dir)
            .unwrap()
            .flatten()
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        names
    }

    #[test]
    fn a_failed_run_leaves_the_earlier_folder_byte_identical() {
        let tmp = tempfile::tempdir().unwrap();
        let out = tmp.path().join("out");
        let first = [("a.txt", "1"), ("sub/b.txt", "2"), ("map-j5.png", "3")];
        run(&out, &first, None).unwrap();
        let before = snapshot(&out);
        assert_eq!(before.len(), 4, "three files and the marker");
        let second = [("a.txt", "new"), ("sub/b.txt", "new")];
        for fail_at in 0..second.len() {
            assert!(run(&out, &second, Some(fail_at)).is_err());
            assert_eq!(snapshot(&out), before, "failure before file {fail_at}");
            assert_eq!(siblings(tmp.path()), ["out"], "no staging folder left");
        }
        // Failures inside the swap: before each rename.
        for step in 0..2u8 {
            let staged = StagedDir::new(&out).unwrap();
            crate::support::io::write_string(&staged.path().join("a.txt"), "new").unwrap();
            let r = staged.commit_with(|s| {
                if s == step {
                    Err(Error::invalid("injected"))
                } else {
                    Ok(())
                }
            });
            assert!(r.is_err());
            assert_eq!(snapshot(&out), before, "failure at swap step {step}");
            assert_eq!(siblings(tmp.path()), ["out"]);
        }
        // A successful run replaces the folder as a whole: no stale file.
        run(&out, &second, None).unwrap();
        let after = snapshot(&out);
        assert!(!after.contains_key(Path::new("map-j5.png")));
        assert_eq!(after[Path::new("a.txt")], b"new");
        assert_eq!(siblings(tmp.path()), ["out"]);
    }

    #[test]
    fn interrupted_swaps_are_repaired_and_foreign_folders_refused() {
        let tmp = tempfile::tempdir().unwrap();
        let out = tmp.path().join("out");
        run(&out, &[("a.txt", "1")], None).unwrap();
        let before = snapshot(&out);
        // Killed after <out> → <out>.prev: the next run puts it back first.
        fs::rename(&out, tmp.path().join("out.prev")).unwrap();
        assert!(run(&out, &[("a.txt", "2")], Some(0)).is_err());
        assert_eq!(snapshot(&out), before);
        // Killed before removing <out>.prev, with a stale staging folder of
        // a process that is gone: both are cleaned.
        let staged = StagedDir::new(&out).unwrap();
        let prev = tmp.path().join("out.prev");
        fs::create_dir_all(&prev).unwrap();
        fs::write(prev.join(MARKER), "").unwrap();
        let stale = tmp.path().join(format!("out.staging-{}", u32::MAX - 1));
        fs::create_dir_all(&stale).unwrap();
        drop(staged);
        run(&out, &[("a.txt", "3")], None).unwrap();
        assert_eq!(siblings(tmp.path()), ["out"]);
        // Folders irmodel did not write are never replaced.
        let mine = tmp.path().join("mine");
        fs::create_dir_all(&mine).unwrap();
        fs::write(mine.join("thesis.tex"), "precious").unwrap();
        let e = run(&mine, &[("a.txt", "1")], None).unwrap_err().to_string();
        assert!(e.contains("not written by irmodel"), "{e}");
        assert_eq!(fs::read(mine.join("thesis.tex")).unwrap(), b"precious");
        for bad in [".", "/", ""] {
            assert!(StagedDir::new(Path::new(bad)).is_err(), "{bad}");
        }
        // A failed run under missing parent folders leaves none of them.
        assert!(run(
            &tmp.path().join("new/deeper/out"),
            &[("a.txt", "1")],
            Some(0)
        )
        .is_err());
        assert!(!tmp.path().join("new").exists());
        // An empty folder may be used.
        let empty = tmp.path().join("empty");
        fs::create_dir_all(&empty).unwrap();
        run(&empty, &[("a.txt", "1")], None).unwrap();
        assert_eq!(fs::read(empty.join("a.txt")).unwrap(), b"1");
    }
}

//! Atomic file output (temp file + rename) and bounded read helpers, so an
//! interrupted run never leaves a half-written file that a later run loads,
//! and no input is read without a size limit.

use crate::support::error::{Error, Result};
use sha2::{Digest, Sha256};
use std::fs;
use std::io::{Read, Write};
use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::OnceLock;

/// Test hook: the number of [`write_atomic`] calls that succeed before
/// every later one fails (unset: none fails).
static FAIL_AFTER_WRITES: OnceLock<u64> = OnceLock::new();
static WRITES: AtomicU64 = AtomicU64::new(0);

/// Test hook for failure injection: after `n` more successful atomic
/// writes, every write of this process fails, as a full disk would. The
/// command layer sets it from `IRMODEL_FAIL_AFTER_WRITES`, so tests can
/// check that a run failing half-way leaves earlier outputs untouched.
/// Returns false if it was already set.
pub fn fail_after_writes(n: u64) -> bool {
    FAIL_AFTER_WRITES
        .set(WRITES.load(Ordering::SeqCst) + n)
        .is_ok()
}

/// Writes `bytes` to `path` atomically: a sibling temp file is written,
/// flushed to disk and renamed over `path`. Parent folders are created.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    if let Some(&n) = FAIL_AFTER_WRITES.get() {
        if WRITES.fetch_add(1, Ordering::SeqCst) >= n {
            return Err(Error::io(
                path,
                std::io::Error::other("injected write failure (IRMODEL_FAIL_AFTER_WRITES)"),
            ));
        }
    }
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let name = path
        .file_name()
        .ok_or_else(|| Error::invalid(format!("{}: not a file path", path.display())))?;
    let tmp = dir.join(format!(
        ".{}.tmp{}",
        name.to_string_lossy(),
        std::process::id()
    ));
    let result = (|| {
        let mut f = fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        fs::rename(&tmp, path)
    })();
    if let Err(e) = result {
        let _ = fs::remove_file(&tmp);
        return Err(Error::io(path, e));
    }
    Ok(())
}

/// Writes a string atomically (see [`write_atomic`]).
pub fn write_string(path: &Path, text: &str) -> Result<()> {
    write_atomic(path, text.as_bytes())
}

/// Writes pretty JSON atomically.
pub fn write_json<T: serde::Serialize>(path: &Path, value: &T) -> Result<()> {
    let mut text = serde_json::to_string_pretty(value)
        .map_err(|e| Error::format(path, format!("cannot encode JSON: {e}")))?;
    text.push('\n');
    write_string(path, &text)
}

/// Parses TOML text read from `path`; an error names the file and the line
/// of the offending key or value, on one line.
pub fn parse_toml<T: serde::de::DeserializeOwned>(path: &Path, text: &str) -> Result<T> {
    toml::from_str(text).map_err(|e| {
        let at = e
            .span()
            .map(|s| {
                format!(
                    "line {}: ",
                    text[..s.start.min(text.len())].matches('\n').count() + 1
                )
            })
            .unwrap_or_default();
        Error::format(path, format!("{at}{}", e.message().replace('\n', " ")))
    })
}

/// Refuses, with the file, the line and why, any key of `refused`
/// (dotted paths such as `map.iterations`) that the TOML `table` read
/// from `path` (text `text`) sets.
pub fn refuse_keys(
    path: &Path,
    text: &str,
    table: &toml::Table,
    refused: &[(&str, &str)],
) -> Result<()> {
    for (key, why) in refused {
        let mut at = Some(table);
        let parts: Vec<&str> = key.split('.').collect();
        for (i, part) in parts.iter().enumerate() {
            let Some(v) = at.and_then(|t| t.get(*part)) else {
                break;
            };
            if i + 1 == parts.len() {
                return Err(Error::format(
                    path,
                    format!("{}`{key}` {why}", line_of_key(text, key)),
                ));
            }
            at = v.as_table();
        }
    }
    Ok(())
}

/// Reads a config file in TOML over `defaults`: every key the file gives
/// replaces the default's (tables merge key by key, so a partial `[pairs]`
/// keeps the experiment's other pair defaults), `renamed` maps old key
/// spellings to their current ones, `refused` names dotted keys the config
/// must not set and why (a key the experiment would ignore), and an unknown
/// key or a value of the wrong type is an error naming the file, the line
/// and the key.
pub fn read_config<T>(
    path: &Path,
    defaults: &T,
    renamed: &[(&str, &str)],
    refused: &[(&str, &str)],
) -> Result<T>
where
    T: serde::Serialize + serde::de::DeserializeOwned,
{
    use serde_json::Value;
    let text = read_string(path)?;
    let table: toml::Table = parse_toml(path, &text)?;
    refuse_keys(path, &text, &table, refused)?;
    if let Some(key) = non_finite_key(&table, "") {
        return Err(Error::format(
            path,
            format!(
                "{}`{key}` must be a finite number",
                line_of_key(&text, &key)
            ),
        ));
    }
    let mut user = serde_json::to_value(table)
        .map_err(|e| Error::format(path, format!("cannot read the config: {e}")))?;
    if let Value::Object(map) = &mut user {
        for (old, new) in renamed {
            if let Some(v) = map.remove(*old) {
                map.insert((*new).to_string(), v);
            }
        }
    }
    let mut merged = serde_json::to_value(defaults)
        .map_err(|e| Error::format(path, format!("cannot encode the defaults: {e}")))?;
    fn merge(
        base: &mut Value,
        over: Value,
        at: &str,
        text: &str,
    ) -> std::result::Result<(), String> {
        let (Value::Object(b), Value::Object(o)) = (&mut *base, &over) else {
            *base = over;
            return Ok(());
        };
        for (k, v) in o {
            let key = if at.is_empty() {
                k.clone()
            } else {
                format!("{at}.{k}")
            };
            match b.get_mut(k) {
                Some(slot) => merge(slot, v.clone(), &key, text)?,
                None => {
                    let mut known: Vec<&str> = b.keys().map(String::as_str).collect();
                    known.sort_unstable();
                    return Err(format!(
                        "{}unknown key `{key}` (expected one of: {})",
                        line_of_key(text, &key),
                        known.join(", ")
                    ));
                }
            }
        }
        Ok(())
    }
    let defaults_json = merged.clone();
    merge(&mut merged, user.clone(), "", &text).map_err(|m| Error::format(path, m))?;
    serde_path_to_error::deserialize::<_, T>(merged).map_err(|e| {
        let mut key = e.path().to_string();
        if key == "." {
            // Flattened fields lose their path: find the top-level key that fails alone.
            key = first_failing_key::<T>(&defaults_json, &user).unwrap_or(key);
        }
        Error::format(
            path,
            format!("{}`{key}`: {}", line_of_key(&text, &key), e.inner()),
        )
    })
}

/// The dotted key of the first NaN or infinite float in `table` (JSON, which
/// configs pass through, has neither: it would read as a missing value).
fn non_finite_key(table: &toml::Table, at: &str) -> Option<String> {
    fn walk(v: &toml::Value, key: String) -> Option<String> {
        match v {
            toml::Value::Float(f) if !f.is_finite() => Some(key),
            toml::Value::Table(t) => non_finite_key(t, &key),
            toml::Value::Array(items) => items.iter().find_map(|i| walk(i, key.clone())),
            _ => None,
        }
    }
    table.iter().find_map(|(k, v)| {
        let key = if at.is_empty() {
            k.clone()
        } else {
            format!("{at}.{k}")
        };
        walk(v, key)
    })
}

/// The first top-level key of `user` that fails to deserialize over `defaults` on its own.
fn first_failing_key<T: serde::de::DeserializeOwned>(
    defaults: &serde_json::Value,
    user: &serde_json::Value,
) -> Option<String> {
    let serde_json::Value::Object(keys) = user else {
        return None;
    };
    keys.iter().find_map(|(k, v)| {
        let mut one = defaults.clone();
        if let serde_json::Value::Object(map) = &mut one {
            match (map.get_mut(k), v) {
                (Some(serde_json::Value::Object(base)), serde_json::Value::Object(sub)) => {
                    base.extend(sub.clone());
                }
                _ => {
                    map.insert(k.clone(), v.clone());
                }
            }
        }
        serde_json::from_value::<T>(one).is_err().then(|| k.clone())
    })
}

/// "line N: " of the line that sets dotted `key` in TOML `text`, or "".
fn line_of_key(text: &str, key: &str) -> String {
    let (table, leaf) = key.rsplit_once('.').unwrap_or(("", key));
    let mut current = String::new();
    for (i, line) in text.lines().enumerate() {
        let t = line.trim();
        if let Some(h) = t.strip_prefix('[') {
            current = h
                .trim_start_matches('[')
                .split(']')
                .next()
                .unwrap_or("")
                .trim()
                .to_string();
            continue;
        }
        let Some((k, _)) = t.split_once('=') else {
            continue;
        };
        let k = k.trim().trim_matches('"');
        let full = if current.is_empty() {
            k.to_string()
        } else {
            format!("{current}.{k}")
        };
        if (current == table && k == leaf) || full == key {
            return format!("line {}: ", i + 1);
        }
    }
    String::new()
}

/// Checks the `format_version` of a file read from `path`.
pub fn check_version(path: &Path, found: u32, supported: u32) -> Result<()> {
    if found == supported {
        Ok(())
    } else {
        Err(Error::format(
            path,
            format!("format_version {found} is not supported (expected {supported})"),
        ))
    }
}

/// Exactly `N` numbers in a TOML or JSON array. serde's `[f64; N]` lets
/// TOML arrays carry extra elements (`size = [1.0, 0.8, 3.0]` would read as
/// `[1.0, 0.8]`); this refuses any other length, naming the expected one.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Exact<const N: usize>(pub [f64; N]);

impl<const N: usize> serde::Serialize for Exact<N> {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        self.0.as_slice().serialize(s)
    }
}

impl<'de, const N: usize> serde::Deserialize<'de> for Exact<N> {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        struct Numbers<const N: usize>;
        impl<'de, const N: usize> serde::de::Visitor<'de> for Numbers<N> {
            type Value = Exact<N>;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                write!(f, "an array of exactly {N} numbers")
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(
                self,
                mut seq: A,
            ) -> std::result::Result<Exact<N>, A::Error> {
                let mut out = [0.0; N];
                for (i, slot) in out.iter_mut().enumerate() {
                    *slot = seq
                        .next_element()?
                        .ok_or_else(|| serde::de::Error::invalid_length(i, &self))?;
                }
                let mut n = N;
                while seq.next_element::<serde::de::IgnoredAny>()?.is_some() {
                    n += 1;
                }
                if n != N {
                    return Err(serde::de::Error::invalid_length(n, &self));
                }
                Ok(Exact(out))
            }
        }
        d.deserialize_seq(Numbers::<N>)
    }
}

/// Reads a whole file, refusing more than the input-size limit
/// ([`crate::support::limits`]): a regular file is refused from its length before
/// reading, anything else (a pipe, `/dev/zero`) after reading one byte too many.
pub fn read_bytes(path: &Path) -> Result<Vec<u8>> {
    read_bounded(path, false)
}

/// Reads a whole text file (bounded as [`read_bytes`]); a NUL byte or
/// invalid UTF-8 is refused, so a binary file or device fails at once.
pub fn read_string(path: &Path) -> Result<String> {
    let bytes = read_bounded(path, true)?;
    String::from_utf8(bytes).map_err(|e| {
        Error::format(
            path,
            format!(
                "not UTF-8 text (invalid byte at offset {})",
                e.utf8_error().valid_up_to()
            ),
        )
    })
}

fn read_bounded(path: &Path, text: bool) -> Result<Vec<u8>> {
    let limit = crate::support::limits::current().input_bytes;
    let too_big = |n: String| {
        Error::format(
            path,
            format!(
                "{n} bytes exceeds the input limit of {limit} bytes (set {} to raise it)",
                crate::support::limits::Quantity::InputBytes.env_var()
            ),
        )
    };
    let mut file = fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let meta = file.metadata().map_err(|e| Error::io(path, e))?;
    if meta.is_dir() {
        return Err(Error::format(path, "is a folder, expected a file"));
    }
    if meta.is_file() && meta.len() > limit {
        return Err(too_big(meta.len().to_string()));
    }
    let mut out = Vec::with_capacity(if meta.is_file() {
        meta.len() as usize
    } else {
        0
    });
    let mut chunk = vec![0u8; 64 * 1024];
    loop {
        let n = match file.read(&mut chunk) {
            Ok(0) => break,
            Ok(n) => n,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
            Err(e) => return Err(Error::io(path, e)),
        };
        if text {
            if let Some(at) = chunk[..n].iter().position(|b| *b == 0) {
                return Err(Error::format(
                    path,
                    format!("not a text file (NUL byte at offset {})", out.len() + at),
                ));
            }
        }
        if (out.len() + n) as u64 > limit {
            return Err(too_big(format!("more than {limit}")));
        }
        out.extend_from_slice(&chunk[..n]);
    }
    Ok(out)
}

/// Reads and decodes a JSON file, naming the file and position on error.
pub fn read_json<T: serde::de::DeserializeOwned>(path: &Path) -> Result<T> {
    let text = read_string(path)?;
    serde_json::from_str(&text).map_err(|e| Error::format(path, e.to_string()))
}

/// SHA-256 of some bytes, as lowercase hex.
pub fn sha256_hex(bytes: &[u8]) -> String {
    let digest = Sha256::digest(bytes);
    digest.iter().map(|b| format!("{b:02x}")).collect()
}

/// SHA-256 of a file's content, as lowercase hex.
pub fn file_sha256(path: &Path) -> Result<String> {
    Ok(sha256_hex(&read_bytes(path)?))
}

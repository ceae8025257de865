//! Shard folders: one process's share of a study's runs, and the check that a set
//! of them is one whole study.
//!
//! A shard folder holds its data files and, written last, `manifest.json`: a JSON
//! object with the field `shard` (`{"index": K, "count": N}`) and the fields that
//! identify the study (its inputs, seeds, FMUs). Without a manifest the shard did
//! not finish. [`read_shard_set`] accepts a set of folders only when every
//! manifest has the same identity fields and the shards `1/N..N/N` are each there
//! once; otherwise its error names the file, the line and the field, or the
//! missing shards.

use std::path::{Path, PathBuf};

use crate::error::{Error, Result};

/// Which share of the runs one process computes: runs `r` with `r % count == index - 1`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Shard {
    /// `K`, from 1.
    pub index: u64,
    /// `N`.
    pub count: u64,
}

impl Shard {
    /// All runs.
    pub const WHOLE: Shard = Shard { index: 1, count: 1 };

    /// `K/N` with `1 <= K <= N`.
    pub fn parse(text: &str) -> std::result::Result<Shard, String> {
        let bad = || format!("--shard '{text}': expected K/N with 1 <= K <= N, e.g. 2/4");
        let (k, n) = text.split_once('/').ok_or_else(bad)?;
        let (index, count) = (
            k.trim().parse::<u64>().map_err(|_| bad())?,
            n.trim().parse::<u64>().map_err(|_| bad())?,
        );
        if index == 0 || index > count {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }

    /// Whether run `r` is this shard's.
    pub fn holds(self, r: u64) -> bool {
        r % self.count == self.index - 1
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// The manifest's file name in every shard folder.
pub const MANIFEST_FILE: &str = "manifest.json";

/// One shard folder and its manifest.
#[derive(Clone, Debug)]
pub struct ShardFolder {
    /// The folder.
    pub dir: PathBuf,
    /// Its `manifest.json`.
    pub path: PathBuf,
    /// The manifest's text, for messages that give a line.
    pub text: String,
    /// The manifest.
    pub manifest: serde_json::Value,
    /// Its `shard` field.
    pub shard: Shard,
}

impl ShardFolder {
    /// Reads `dir/manifest.json`.
    pub fn read(dir: &Path) -> Result<ShardFolder> {
        let path = dir.join(MANIFEST_FILE);
        let text = std::fs::read_to_string(&path).map_err(|e| {
            if e.kind() == std::io::ErrorKind::NotFound {
                Error::config(
                    dir.display().to_string(),
                    format!("no {MANIFEST_FILE}: the shard did not finish (it failed, was stopped, or is still running), or this is not a shard folder"),
                )
            } else {
                Error::io(&path, "cannot read the shard manifest", e)
            }
        })?;
        let manifest: serde_json::Value =
            serde_json::from_str(&text).map_err(|e| Error::Scenario {
                path: path.clone(),
                line: e.line(),
                column: e.column(),
                message: format!("not a shard manifest: {e}"),
            })?;
        let shard = manifest
            .get("shard")
            .cloned()
            .and_then(|v| serde_json::from_value::<Shard>(v).ok())
            .filter(|s| s.index >= 1 && s.index <= s.count)
            .ok_or_else(|| {
                field_error(
                    &path,
                    &text,
                    "shard",
                    "field \"shard\": not a shard {\"index\": K, \"count\": N} with 1 <= K <= N",
                )
            })?;
        Ok(ShardFolder {
            dir: dir.to_path_buf(),
            path,
            text,
            manifest,
            shard,
        })
    }

    /// The manifest's field `key` (`a.b` for field `b` of object `a`).
    pub fn field(&self, key: &str) -> Option<&serde_json::Value> {
        key.split('.')
            .try_fold(&self.manifest, |v, part| v.get(part))
    }

    /// Refuses a shard interrupted after some of its runs: its manifest lists
    /// the runs it misses in `missing_runs` (a finished shard has no such field).
    fn check_complete(&self) -> Result<()> {
        let missing: Vec<u64> = self
            .field("missing_runs")
            .and_then(|v| v.as_array())
            .map(|a| a.iter().filter_map(|r| r.as_u64()).collect())
            .unwrap_or_default();
        if missing.is_empty() {
            return Ok(());
        }
        let shown: Vec<String> = missing.iter().take(5).map(u64::to_string).collect();
        let more = if missing.len() > 5 { ", ..." } else { "" };
        let noun = if missing.len() > 1 { "runs" } else { "run" };
        Err(self.error(
            "missing_runs",
            format!(
                "field \"missing_runs\": shard {} was interrupted and misses {} of its runs ({noun} {}{more}); run the shard again",
                self.shard,
                missing.len(),
                shown.join(", "),
            ),
        ))
    }

    /// An error about field `key` of this manifest, at the field's line.
    pub fn error(&self, key: &str, message: impl Into<String>) -> Error {
        field_error(&self.path, &self.text, key, message)
    }
}

/// Reads the manifests of `dirs` and checks that they are the shards `1/N..N/N`
/// of one study: the same `identity` fields (`a.b` for field `b` of object `a`;
/// an object field is compared field by field), the same `N`, each `K` once.
/// Returns the folders in shard order.
pub fn read_shard_set(dirs: &[PathBuf], identity: &[&str]) -> Result<Vec<ShardFolder>> {
    if dirs.is_empty() {
        return Err(Error::config("merge", "no shard folder given"));
    }
    let folders = dirs
        .iter()
        .map(|d| ShardFolder::read(d))
        .collect::<Result<Vec<_>>>()?;
    for f in &folders {
        f.check_complete()?;
    }
    let first = &folders[0];
    let keys = expand_keys(first, identity);
    for f in &folders[1..] {
        for key in &keys {
            let (this, that) = (f.field(key), first.field(key));
            if this != that {
                return Err(f.error(
                    key,
                    format!(
                        "field \"{key}\" is {}, but {} has {}: the folders are shards of different studies",
                        value_text(this),
                        first.path.display(),
                        value_text(that)
                    ),
                ));
            }
        }
        if f.shard.count != first.shard.count {
            return Err(f.error(
                "shard",
                format!(
                    "field \"shard\" is {}, but {} has {}: the folders are shards of different studies",
                    f.shard,
                    first.path.display(),
                    first.shard
                ),
            ));
        }
    }
    let n = first.shard.count;
    let mut slots: Vec<Option<ShardFolder>> = vec![None; usize::try_from(n).unwrap_or(0)];
    for f in folders {
        let Some(slot) = usize::try_from(f.shard.index - 1)
            .ok()
            .and_then(|k| slots.get_mut(k))
        else {
            return Err(f.error(
                "shard",
                format!(
                    "field \"shard\": {} is not a shard K/N with 1 <= K <= N",
                    f.shard
                ),
            ));
        };
        if let Some(other) = slot {
            return Err(f.error(
                "shard",
                format!(
                    "field \"shard\": shard {} is also {}",
                    f.shard,
                    other.dir.display()
                ),
            ));
        }
        *slot = Some(f);
    }
    let missing: Vec<String> = slots
        .iter()
        .enumerate()
        .filter(|(_, s)| s.is_none())
        .map(|(k, _)| format!("{}/{n}", k + 1))
        .collect();
    if !missing.is_empty() {
        return Err(Error::config(
            dirs[0].display().to_string(),
            format!(
                "shard(s) {} of this study are missing from the merge",
                missing.join(", ")
            ),
        ));
    }
    Ok(slots.into_iter().flatten().collect())
}

/// `identity` with every object-valued field of `first` replaced by its fields,
/// so that a difference names the innermost field.
fn expand_keys(first: &ShardFolder, identity: &[&str]) -> Vec<String> {
    fn expand(key: String, value: Option<&serde_json::Value>, keys: &mut Vec<String>) {
        if let Some(serde_json::Value::Object(map)) = value {
            for (k, v) in map {
                expand(format!("{key}.{k}"), Some(v), keys);
            }
        }
        // The whole field last: a field only the other manifest has is still a
        // difference.
        keys.push(key);
    }
    let mut keys = Vec::new();
    for key in identity {
        expand((*key).to_owned(), first.field(key), &mut keys);
    }
    keys
}

/// A field's value for a message: strings without quotes, `(absent)`.
fn value_text(v: Option<&serde_json::Value>) -> String {
    match v {
        None => "(absent)".to_owned(),
        Some(serde_json::Value::String(s)) => s.clone(),
        Some(serde_json::Value::Array(a)) if a.iter().all(|x| x.is_string()) => a
            .iter()
            .filter_map(|x| x.as_str())
            .collect::<Vec<_>>()
            .join(","),
        Some(v) => v.to_string(),
    }
}

/// An error about field `key` (`a.b`: field `b` after field `a`) at its line.
fn field_error(path: &Path, text: &str, key: &str, message: impl Into<String>) -> Error {
    Error::Scenario {
        path: path.to_path_buf(),
        line: key_line(text, key),
        column: 1,
        message: message.into(),
    }
}

/// The line of field `key` in a pretty-printed JSON text (`a.b`: the first `"b"`
/// after the first `"a"`); 1 when not found.
pub fn key_line(text: &str, key: &str) -> usize {
    let mut from = 0;
    for part in key.split('.') {
        let needle = format!("\"{part}\"");
        match text
            .lines()
            .enumerate()
            .skip(from)
            .find(|(_, l)| l.contains(&needle))
        {
            Some((i, _)) => from = i,
            None => return from + 1,
        }
    }
    from + 1
}

/// The SHA-256 of `bytes` in lower-case hex: how a manifest names its data files'
/// contents.
pub fn sha256_hex(bytes: &[u8]) -> String {
    use sha2::Digest;
    sha2::Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    fn shard_dir(root: &Path, name: &str, manifest: &str) -> PathBuf {
        let dir = root.join(name);
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join(MANIFEST_FILE), manifest).unwrap();
        dir
    }

    fn manifest(k: u64, n: u64, seed: u64, step: f64) -> String {
        format!(
            "{{\n  \"shard\": {{\n    \"index\": {k},\n    \"count\": {n}\n  }},\n  \"seed\": {seed},\n  \"config\": {{\n    \"step\": {step}\n  }}\n}}\n"
        )
    }

    #[test]
    fn a_complete_set_comes_back_in_shard_order() {
        let root = tempfile::tempdir().unwrap();
        let b = shard_dir(root.path(), "b", &manifest(2, 2, 7, 0.1));
        let a = shard_dir(root.path(), "a", &manifest(1, 2, 7, 0.1));
        let set = read_shard_set(&[b, a.clone()], &["seed", "config"]).unwrap();
        assert_eq!(set[0].dir, a);
        assert_eq!(set[1].shard, Shard { index: 2, count: 2 });
    }

    #[test]
    fn differences_and_gaps_are_named() {
        let root = tempfile::tempdir().unwrap();
        let a = shard_dir(root.path(), "a", &manifest(1, 3, 7, 0.1));
        let b = shard_dir(root.path(), "b", &manifest(2, 3, 8, 0.1));
        let c = shard_dir(root.path(), "c", &manifest(2, 3, 7, 0.2));
        let d = shard_dir(root.path(), "d", &manifest(1, 3, 7, 0.1));
        let error = |dirs: &[&PathBuf]| {
            let dirs: Vec<PathBuf> = dirs.iter().map(|d| (*d).clone()).collect();
            read_shard_set(&dirs, &["seed", "config"])
                .unwrap_err()
                .to_string()
        };
        let expected: [(&[&PathBuf], &[&str]); 5] = [
            (&[&a, &b], &["b/manifest.json: line 6", "\"seed\" is 8"]),
            (
                &[&a, &c],
                &["c/manifest.json: line 8", "\"config.step\" is 0.2"],
            ),
            (&[&a, &d], &["shard 1/3 is also"]),
            (&[&a], &["shard(s) 2/3, 3/3", "missing"]),
            (&[&root.path().join("none")], &["did not finish"]),
        ];
        for (dirs, parts) in expected {
            let e = error(dirs);
            assert!(parts.iter().all(|p| e.contains(p)), "{e}");
        }
    }
}

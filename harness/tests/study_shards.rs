//! `harness reproduce` and `harness detect-study` with `--shard K/N`: two shards
//! merge into the bytes of the unsharded run, and a missing, unfinished,
//! altered or foreign shard is refused with a message naming it.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod support;

use std::path::{Path, PathBuf};

use support::*;

fn run_ok(args: &[&str]) -> String {
    let (code, out, err) = run_cli(args);
    assert_eq!(code, 0, "harness {args:?}: {out}\n{err}");
    out
}

fn merge_error(out: &Path, shards: &[&Path]) -> String {
    let mut args = vec!["merge", "--out", out.to_str().unwrap()];
    args.extend(shards.iter().map(|p| p.to_str().unwrap()));
    let (code, out, err) = run_cli(&args);
    assert_ne!(code, 0, "merge {shards:?} should fail: {out}");
    err
}

/// Every file under `dir`, relative to it, sorted.
fn files(dir: &Path) -> Vec<PathBuf> {
    let mut all = Vec::new();
    let mut todo = vec![dir.to_path_buf()];
    while let Some(d) = todo.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                todo.push(p);
            } else {
                all.push(p.strip_prefix(dir).unwrap().to_path_buf());
            }
        }
    }
    all.sort();
    all
}

fn read(path: &Path) -> Vec<u8> {
    std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// `harness COMMAND` with `sizes`, whole or one shard.
fn study(command: &str, sizes: &[&str], out: &Path, extra: &[&str]) {
    let fmus = fmus_dir();
    let mut args = vec![command];
    args.extend_from_slice(sizes);
    args.extend_from_slice(&[
        "--fmus",
        fmus.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    args.extend_from_slice(extra);
    run_ok(&args);
}

/// `harness reproduce` with small sizes.
fn reproduce(out: &Path, extra: &[&str]) {
    study("reproduce", &["--plants", "2", "--skip-qft"], out, extra);
}

#[test]
fn reproduce_in_two_shards_merges_into_the_unsharded_outputs() {
    let dir = tempfile::tempdir().unwrap();
    let [whole, s1, s2, merged] = ["whole", "s1", "s2", "merged"].map(|n| dir.path().join(n));
    reproduce(&whole, &[]);
    reproduce(&s2, &["--shard", "2/2"]);
    reproduce(&s1, &["--shard", "1/2"]);
    assert_eq!(
        files(&s1),
        [PathBuf::from("manifest.json"), "records.cbor".into()]
    );
    let out = run_ok(&[
        "merge",
        "--out",
        merged.to_str().unwrap(),
        s2.to_str().unwrap(),
        s1.to_str().unwrap(),
    ]);
    assert!(out.contains("Table 1"), "{out}");
    assert!(
        out.starts_with(&format!(
            "merging 2 shard folder(s) of harness reproduce into {}",
            merged.display()
        )),
        "{out}"
    );
    let names = files(&whole);
    assert_eq!(names, files(&merged));
    for f in [
        "table1.json",
        "summary.json",
        "envelopes.csv",
        "report.md",
        "table1_bank.json",
        "summary_bank.json",
    ] {
        assert!(names.contains(&PathBuf::from(f)), "{f} written");
    }
    for f in &names {
        assert!(
            read(&whole.join(f)) == read(&merged.join(f)),
            "{} differs",
            f.display()
        );
    }
    // The bank detector's runs leave every other file as it is without them.
    let without_bank = dir.path().join("without_bank");
    reproduce(&without_bank, &["--skip-bank"]);
    for f in files(&without_bank) {
        assert!(names.contains(&f), "{} written", f.display());
        if f != Path::new("report.md") {
            assert!(
                read(&whole.join(&f)) == read(&without_bank.join(&f)),
                "{} differs with --skip-bank",
                f.display()
            );
        }
    }
    assert!(!without_bank.join("table1_bank.json").exists());

    // A missing shard, an unfinished one, another study's, an altered record and
    // a merge into a shard folder are refused.
    let e = merge_error(&merged, &[&s1]);
    assert!(e.contains("shard(s) 2/2") && e.contains("missing"), "{e}");
    let other = dir.path().join("other");
    reproduce(&other, &["--shard", "2/2", "--seed", "7"]);
    let e = merge_error(&merged, &[&s1, &other]);
    assert!(
        e.contains("other/manifest.json: line 8") && e.contains("field \"seed\" is 7"),
        "{e}"
    );
    let e = merge_error(&merged, &[&s1, &s1]);
    assert!(e.contains("shard 1/2 is also"), "{e}");
    let e = merge_error(&s1, &[&s1, &s2]);
    assert!(e.contains("a shard folder"), "{e}");
    let mut bytes = read(&s2.join("records.cbor"));
    let last = bytes.len() - 1;
    bytes[last] ^= 1;
    std::fs::write(s2.join("records.cbor"), bytes).unwrap();
    let e = merge_error(&merged, &[&s1, &s2]);
    assert!(
        e.contains("s2/manifest.json") && e.contains("records_sha256"),
        "{e}"
    );
    std::fs::remove_file(s2.join("manifest.json")).unwrap();
    let e = merge_error(&merged, &[&s1, &s2]);
    assert!(e.contains("s2") && e.contains("did not finish"), "{e}");
}

/// `harness detect-study` with the smallest sizes.
fn detect_study(out: &Path, extra: &[&str]) {
    let sizes = [
        "--quick",
        "--fault-free",
        "2",
        "--boundary",
        "1",
        "--noise-runs",
        "1",
        "--pairs",
        "1",
        "--range-runs",
        "2",
        "--channel-runs",
        "1",
        "--onset-runs",
        "1",
        "--noisy-fault-runs",
        "1",
        "--noise-target-runs",
        "1",
        "--fault-free-horizon",
        "2",
    ];
    study("detect-study", &sizes, out, extra);
}

/// The lines of `path` without those that hold the wall time.
fn without_wall_time(path: &Path) -> Vec<String> {
    String::from_utf8(read(path))
        .unwrap()
        .lines()
        .filter(|l| !l.contains("wall_seconds") && !l.contains(" s on "))
        .map(str::to_owned)
        .collect()
}

#[test]
fn detect_study_in_two_shards_merges_into_the_unsharded_outputs() {
    let dir = tempfile::tempdir().unwrap();
    let [whole, s1, s2, merged] = ["whole", "s1", "s2", "merged"].map(|n| dir.path().join(n));
    detect_study(&whole, &[]);
    detect_study(&s1, &["--shard", "1/2"]);
    detect_study(&s2, &["--shard", "2/2"]);
    run_ok(&[
        "merge",
        "--out",
        merged.to_str().unwrap(),
        s1.to_str().unwrap(),
        s2.to_str().unwrap(),
    ]);
    let names = files(&whole);
    assert_eq!(names, files(&merged));
    for f in &names {
        let (a, b) = (whole.join(f), merged.join(f));
        if f.extension().is_some_and(|e| e == "json" || e == "md") {
            assert_eq!(
                without_wall_time(&a),
                without_wall_time(&b),
                "{}",
                f.display()
            );
        } else {
            assert!(read(&a) == read(&b), "{} differs", f.display());
        }
    }
    let json: serde_json::Value =
        serde_json::from_slice(&read(&merged.join("detect_study.json"))).unwrap();
    assert!(json["wall_seconds"].as_f64().unwrap() > 0.0);

    let other = dir.path().join("other");
    detect_study(&other, &["--shard", "2/2", "--floor", "0.0004"]);
    let e = merge_error(&merged, &[&s1, &other]);
    assert!(
        e.contains("other/manifest.json: line") && e.contains("field \"options.floor\" is 0.0004"),
        "{e}"
    );
    let e = merge_error(&merged, &[&s2]);
    assert!(e.contains("shard(s) 1/2") && e.contains("missing"), "{e}");
}

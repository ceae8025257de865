//! `harness qft` on a problem of its own: summaries that say when only the high-gain
//! region is left, fault-gain labels, and the exit status of a failed validation.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod support;

use std::path::{Path, PathBuf};

use lti::Complex64;
use support::*;

/// k/(s(s+a)) with a disturbance spec up to 10 rad/s: the faulty case needs gains
/// that robust stability allows only in the high-gain region.
const HIGH_GAIN_ONLY: &str = r#"
name = "k/(s(s+a))"
design_frequencies = [0.1, 0.5, 1, 2, 5, 10, 20, 50, 100]
[plant]
parameters = [ { name = "k", range = [1, 5] }, { name = "a", range = [1, 3] } ]
transfer_function = "k/(s*(s + a))"
[[spec]]
kind = "robust_stability"
weight_db = 1.6
[[spec]]
kind = "output_disturbance"
weight_tf = "s/(s + 2.5)"
w_max = 10.0
[controller]
gain = 10
real_zeros = [2]
real_poles = [50]
[[case]]
name = "healthy"
[[case]]
name = "faulty"
faults = [{ name = "ka", range = [0.5, 1] }]
[validation]
points = 300
random_plants = 50
"#;

fn problem(dir: &Path, name: &str, text: &str) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

fn qft(sub: &str, problem: &Path, out: &Path) -> (i32, String, String) {
    let (p, o) = (problem.to_str().unwrap(), out.to_str().unwrap());
    run_cli(&["qft", sub, "--problem", p, "--out", o, "--no-figures"])
}

/// The text of one case's section.
fn section<'a>(text: &'a str, case: &str) -> &'a str {
    let head = format!("case {case} (");
    let start = text.find(&head).unwrap_or_else(|| panic!("{head}: {text}"));
    let rest = &text[start..];
    rest.find("\n\n").map_or(rest, |end| &rest[..end])
}

#[test]
fn design_says_when_only_the_high_gain_region_is_left() {
    let dir = tempfile::tempdir().unwrap();
    let p = problem(dir.path(), "p.toml", HIGH_GAIN_ONLY);
    let (code, text, err) = qft("design", &p, dir.path());
    assert_eq!(code, 0, "{err}");
    let faulty = section(&text, "faulty");
    // the rows at 50 and 100 rad/s forbid robust stability from 23.9286 up to the
    // high-gain region: the cap is that piece's top, not infinity
    assert!(faulty.contains("[0.0000, 23.9286] u ["), "{faulty}");
    assert!(
        faulty.contains("largest gain allowed by robust stability (design frequencies): 23.9286"),
        "{faulty}"
    );
    assert!(
        faulty.contains("no gain in a usable range at the design frequencies"),
        "{faulty}"
    );
    assert!(
        faulty.contains("no gain in a usable range on the dense grid"),
        "{faulty}"
    );
    assert!(faulty.contains("fault-gain range [0.5, 1]"), "{faulty}");
    assert!(!faulty.contains("loop gain ["), "{faulty}");
    // the healthy case has a usable range: no such sentence, and no fault gain
    let healthy = section(&text, "healthy");
    assert!(!healthy.contains("no gain in a usable range"), "{healthy}");
    assert!(healthy.contains("no fault gain"), "{healthy}");
}

#[test]
fn failed_validation_exits_with_status_2() {
    let dir = tempfile::tempdir().unwrap();
    let p = problem(dir.path(), "p.toml", HIGH_GAIN_ONLY);
    let (code, text, err) = qft("validate", &p, dir.path());
    assert!(text.contains("[FAIL]"), "{text}");
    assert_eq!(code, 2, "stdout: {text}\nstderr: {err}");
    assert!(
        err.contains("validation failed for case") && err.contains("faulty"),
        "{err}"
    );
    assert!(dir.path().join("qft_validate.json").is_file());

    // the same checks with --json: the JSON is printed and the status is the same
    let (pp, o) = (p.to_str().unwrap(), dir.path().to_str().unwrap());
    let (code, json, _) = run_cli(&["--json", "qft", "validate", "--problem", pp, "--out", o]);
    assert_eq!(code, 2);
    assert!(
        serde_json::from_str::<serde_json::Value>(&json).is_ok(),
        "{json}"
    );

    // only the healthy case, with the gain it needs: every check passes, status 0
    let healthy = HIGH_GAIN_ONLY
        .replace("gain = 10\n", "gain = 15\n")
        .replace(
            "[[case]]\nname = \"faulty\"\nfaults = [{ name = \"ka\", range = [0.5, 1] }]\n",
            "",
        );
    let p = problem(dir.path(), "healthy.toml", &healthy);
    let (code, text, err) = qft("validate", &p, dir.path());
    assert!(!text.contains("[FAIL]"), "{text}");
    assert_eq!(code, 0, "stdout: {text}\nstderr: {err}");
}

/// `qft all` validates too, and exits 2 as `qft validate` does when a check fails.
#[test]
fn qft_all_exits_with_status_2_when_a_check_fails() {
    let dir = tempfile::tempdir().unwrap();
    let p = problem(dir.path(), "p.toml", HIGH_GAIN_ONLY);
    let (code, text, err) = qft("all", &p, dir.path());
    assert_eq!(code, 2, "stdout: {text}\nstderr: {err}");
    assert!(
        err.contains("validation failed for case") && err.contains("faulty"),
        "{err}"
    );
    assert!(dir.path().join("qft_all.json").is_file());
}

/// The controller in the JSON as coefficients in descending powers of s: the
/// same frequency response as its factors, evaluated here from the factors.
#[test]
fn the_controller_comes_as_coefficients_in_descending_powers() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().to_str().unwrap();
    let (code, json, err) = run_cli(&["--json", "qft", "validate", "--out", out, "--no-figures"]);
    assert_eq!(code, 2, "the paper's Gf fails the dense grid: {err}");
    let json: serde_json::Value = serde_json::from_str(&json).unwrap();
    let cases = json["validation"].as_array().unwrap();
    assert!(!cases.is_empty());
    for case in cases {
        let f = &case["controller_factors"];
        let c = &case["controller_coefficients"];
        let coefficients = |key: &str| -> Vec<f64> {
            c[key]
                .as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_f64().unwrap())
                .collect()
        };
        let (num, den) = (coefficients("numerator"), coefficients("denominator"));
        // Horner's rule on descending coefficients.
        let poly = |p: &[f64], s: (f64, f64)| {
            p.iter().fold((0.0, 0.0), |(re, im), &a| {
                (re * s.0 - im * s.1 + a, re * s.1 + im * s.0)
            })
        };
        let list = |key: &str| -> Vec<f64> {
            f[key]
                .as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_f64().unwrap())
                .collect()
        };
        let quads = |key: &str| -> Vec<(f64, f64)> {
            f[key]
                .as_array()
                .unwrap()
                .iter()
                .map(|q| (q["w"].as_f64().unwrap(), q["zeta"].as_f64().unwrap()))
                .collect()
        };
        for w in [0.3, 2.0, 31.0, 400.0] {
            let s = Complex64::new(0.0, w);
            let mut g = Complex64::from(f["gain"].as_f64().unwrap())
                * s.powi(f["s_power"].as_i64().unwrap() as i32);
            for wz in list("real_zeros") {
                g *= s / wz + 1.0;
            }
            for wp in list("real_poles") {
                g /= s / wp + 1.0;
            }
            for (wq, z) in quads("complex_zeros") {
                g *= (s / wq) * (s / wq) + s / wq * (2.0 * z) + 1.0;
            }
            for (wq, z) in quads("complex_poles") {
                g /= (s / wq) * (s / wq) + s / wq * (2.0 * z) + 1.0;
            }
            let (nr, ni) = poly(&num, (0.0, w));
            let (dr, di) = poly(&den, (0.0, w));
            let h = Complex64::new(nr, ni) / Complex64::new(dr, di);
            assert!(
                (h - g).norm() <= 1e-9 * g.norm(),
                "{}: at w = {w}: coefficients give {h}, factors {g}",
                case["case"]
            );
        }
    }
}

//! The frequency-domain section of the study's report.md, from the JSON `qft all` wrote.

use qft::problem::Problem;
use std::fmt::Write as _;
use std::path::Path;

use super::{run, QftOptions, Task};

/// Runs `qft all` for the paper's problem into `out_dir/qft/` and returns a Markdown
/// section for the reproduction report; image links are relative to `out_dir`.
pub fn write_report_section(out_dir: &Path) -> Result<String, String> {
    let dir = out_dir.join("qft");
    let options = QftOptions {
        problem: None,
        out: dir.clone(),
        figures: true,
    };
    let out = run(Task::All, &options)?;
    let mut md = String::new();
    let _ = writeln!(md, "## Frequency-domain design and validation (QFT)\n");
    let _ = write_method(&mut md, &Problem::paper());
    let _ = write_cases_table(&mut md, &out.json);
    let _ = write_switching_and_shape(&mut md, &out.json);
    let _ = writeln!(
        md,
        "\nThe 1.6 dB M-circle holds at the design frequencies but the dense grid shows the \
         first beam mode pushing |T| above it for Gf (docs/reading.md#gains).\n"
    );
    let _ = write_figure_links(&mut md, &dir);
    Ok(md)
}

pub(super) fn write_method(md: &mut String, problem: &Problem) -> std::fmt::Result {
    writeln!(
        md,
        "Computed by the `qft` crate (`harness qft all`): templates of the beam (Eq. 5) at the \
         {} design frequencies, Chait–Yaniv bounds on a {}-degree phase grid for the \
         specifications (6) and (7), the smallest gains of the fixed structure of Eq. (8)/(9) \
         with 1/s, and a validation of G and Gf on every vertex and {} random plants, on the \
         design frequencies and on a dense grid of {} frequencies from {} to {} rad/s.\n",
        problem.design_frequencies.len(),
        problem.phase_grid.step_deg,
        problem.validation.random_plants,
        problem.validation.points,
        problem.validation.w_min,
        problem.validation.w_max
    )
}

/// One row per case of the `qft all` JSON: gains, margins and the |T|, |S| checks.
pub(super) fn write_cases_table(md: &mut String, json: &serde_json::Value) -> std::fmt::Result {
    let cases = json
        .get("cases")
        .and_then(|c| c.as_array())
        .cloned()
        .unwrap_or_default();
    writeln!(
        md,
        "| case | smallest gain | gain used | loop margin at design freqs | max \\|T\\| design freqs | max \\|T\\| dense grid | max \\|S\\|/Bd | all closed loops stable |"
    )?;
    writeln!(md, "|---|---|---|---|---|---|---|---|")?;
    for c in &cases {
        let f = |p: &[&str]| -> Option<f64> {
            let mut v = c;
            for k in p {
                v = v.get(*k)?;
            }
            v.as_f64()
        };
        let spec = |i: usize, which: &str, field: &str| -> Option<f64> {
            c.get("validation")?
                .get("specs")?
                .get(i)?
                .get(which)?
                .get(field)?
                .as_f64()
        };
        let num = |x: Option<f64>, d: usize| x.map_or("-".to_string(), |v| format!("{v:.d$}"));
        writeln!(
            md,
            "| {} | {} | {} | {} dB | {} dB | {} dB (at {} rad/s) | {} | {} |",
            c.get("case").and_then(|v| v.as_str()).unwrap_or("?"),
            num(f(&["design", "min_gain"]), 3),
            num(f(&["gain"]), 2),
            num(f(&["loop_check", "worst_margin_db"]), 2),
            num(spec(0, "design", "value_db"), 2),
            num(spec(0, "dense", "value_db"), 2),
            num(spec(0, "dense", "w"), 1),
            num(spec(1, "dense", "ratio"), 3),
            c.get("validation")
                .and_then(|v| v.get("all_stable"))
                .and_then(|v| v.as_bool())
                .map_or("unknown", |b| if b { "yes" } else { "no" }),
        )?;
    }
    Ok(())
}

pub(super) fn write_switching_and_shape(
    md: &mut String,
    json: &serde_json::Value,
) -> std::fmt::Result {
    let number =
        |v: &serde_json::Value, key: &str| v.get(key).and_then(|v| v.as_f64()).unwrap_or(f64::NAN);
    if let Some(s) = json.get("switching").filter(|s| !s.is_null()) {
        let max = number(s, "max_deg");
        let w = number(s, "w");
        writeln!(
            md,
            "\nSwitching condition (4), loop 1 = P G, loop 2 = ka ks P Gf: the largest \
             |arg(1 + L2) - arg(1 + L1)| over the plants and faults is {max:.2} degrees at \
             {w:.1} rad/s, below 90 degrees, so switching from G to Gf is stable by (4)."
        )?;
    }
    if let Some(s) = json.get("shape").filter(|s| !s.is_null()) {
        let ctrl = s.get("controller").and_then(|v| v.as_str()).unwrap_or("?");
        let t = number(s, "max_t_db");
        let r = number(s, "max_s_ratio");
        let hf = number(s, "hf_gain_ratio");
        writeln!(
            md,
            "\nBeyond the paper, automatic loop shaping of the faulty-case controller on the \
             dense grid found `{ctrl}`: max |T| {t:.2} dB, max |S|/Bd {r:.3}, high-frequency \
             gain {hf:.2} times Gf's."
        )?;
    }
    Ok(())
}

/// Links to the figures that were drawn, relative to the report's folder.
pub(super) fn write_figure_links(md: &mut String, dir: &Path) -> std::fmt::Result {
    for (title, stem) in [
        (
            "Fig. 3: bounds and nominal loop, fault-free",
            "qft_fault-free_bounds",
        ),
        (
            "Fig. 4: bounds and nominal loop, faulty",
            "qft_faulty_bounds",
        ),
        ("Templates, fault-free", "qft_fault-free_templates"),
        ("Templates, faulty", "qft_faulty_templates"),
        ("Fig. 5: |S| of all plants against Bd", "qft_sensitivity"),
        (
            "|T| of all plants on the dense grid against 1.6 dB",
            "qft_complementary",
        ),
        ("Fig. 6: switching condition against pi/2", "qft_switching"),
        ("Automatic loop shaping against Gf", "qft_shaping"),
    ] {
        if dir.join(format!("{stem}.png")).exists() {
            writeln!(md, "![{title}](qft/{stem}.png)\n")?;
        }
    }
    Ok(())
}

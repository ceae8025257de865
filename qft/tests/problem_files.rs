//! Problem files: parsing, defaults, and errors that name the line and column.

use qft::analysis::analyze_case;
use qft::bounds::Bounds;
use qft::family::PlantModel;
use qft::problem::Problem;
use qft::template::Template;

fn err(src: &str) -> String {
    match Problem::from_toml(src, "p.toml") {
        Ok(_) => String::from("parsed"),
        Err(e) => e.to_string(),
    }
}

fn with(replace: &str, by: &str) -> String {
    assert!(Problem::PAPER_TOML.contains(replace), "{replace}");
    Problem::PAPER_TOML.replacen(replace, by, 1)
}

fn line_of(src: &str, needle: &str) -> usize {
    src.lines()
        .position(|l| l.contains(needle))
        .map(|i| i + 1)
        .unwrap_or(0)
}

#[test]
fn syntax_and_type_errors_carry_line_and_column() {
    let src = with("phase_step_deg = 1.0", "phase_step_deg = = 1.0");
    let e = err(&src);
    let line = line_of(&src, "phase_step_deg = =");
    assert!(e.starts_with(&format!("p.toml: line {line},")), "{e}");
    let src = with("seed = 1\n", "seed = \"one\"\n");
    let e = err(&src);
    assert!(
        e.starts_with(&format!(
            "p.toml: line {},",
            line_of(&src, "seed = \"one\"")
        )),
        "{e}"
    );
    let src = with("edge_points = 1 ", "edje_points = 1 ");
    let e = err(&src);
    assert!(e.contains("edje_points"), "{e}");
    assert!(
        e.starts_with(&format!("p.toml: line {},", line_of(&src, "edje_points"))),
        "{e}"
    );
}

#[test]
fn semantic_errors_point_at_the_value() {
    let src = with("range = [30, 36]", "range = [36, 30]");
    let e = err(&src);
    assert!(e.contains("parameter w1") && e.contains("lo > hi"), "{e}");
    assert!(
        e.starts_with(&format!("p.toml: line {},", line_of(&src, "[36, 30]"))),
        "{e}"
    );

    let src = with(
        "kind = \"output_disturbance\"",
        "kind = \"output_disturbanse\"",
    );
    let e = err(&src);
    assert!(e.contains("unknown spec kind 'output_disturbanse'"), "{e}");
    // column of the value
    let line = line_of(&src, "output_disturbanse");
    assert!(
        e.starts_with(&format!("p.toml: line {line}, column 8:")),
        "{e}"
    );

    let src = with("weight_tf = \"s/(s + 2.5)\"", "weight_tf = \"s/(s + 2.5\"");
    let e = err(&src);
    assert!(e.contains("weight_tf: expected ')'"), "{e}");
    // column points inside the string, at its end
    let line = line_of(&src, "weight_tf");
    let col = src
        .lines()
        .nth(line - 1)
        .map(|l| l.find('"').unwrap_or(0) + 2 + 10)
        .unwrap_or(0);
    assert!(
        e.starts_with(&format!("p.toml: line {line}, column {col}:")),
        "{e} (expected col {col})"
    );

    let src = with("from = \"fault-free\"", "from = \"healthy\"");
    assert!(err(&src).contains("switching.from: no case named 'healthy'"));

    let src = with(
        "{ name = \"ka\", range = [0.4, 0.6] }",
        "{ name = \"ka\", range = [-0.4, 0.6] }",
    );
    assert!(err(&src).contains("fault gain ka"), "{}", err(&src));

    let src = with("model = \"beam\"", "model = \"plate\"");
    assert!(err(&src).contains("unknown model 'plate'"));

    let src = with("w_min = 1e-2", "w_min = 1e5");
    assert!(err(&src).contains("validation range"), "{}", err(&src));

    let src = with("weight_db = 1.6", "weight_db = 1.6\nweight = 1.2");
    assert!(err(&src).contains("exactly one of weight"), "{}", err(&src));
}

#[test]
fn expression_plants_name_unknown_parameters() {
    let src = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/problems/two_lags.toml"
    ))
    .unwrap();
    let p = Problem::from_toml(&src, "two_lags.toml").unwrap();
    assert_eq!(p.family.params.len(), 3);
    assert!(matches!(p.family.model, PlantModel::Expr(_)));
    assert_eq!(p.cases.len(), 2);
    assert_eq!(p.specs.len(), 3);
    let bad = src.replace("k/((s + a)*(s + b))", "k/((s + a)*(s + c))");
    let e = Problem::from_toml(&bad, "two_lags.toml")
        .err()
        .map(|e| e.to_string())
        .unwrap_or_default();
    assert!(e.contains("unknown name 'c'"), "{e}");
    let line = line_of(&bad, "transfer_function");
    let col = bad
        .lines()
        .nth(line - 1)
        .map(|l| l.find("c))").unwrap_or(0) + 1)
        .unwrap_or(0);
    assert!(
        e.starts_with(&format!("two_lags.toml: line {line}, column {col}:")),
        "{e}"
    );
}

#[test]
fn general_family_runs_end_to_end() {
    let src = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/problems/two_lags.toml"
    ))
    .unwrap();
    let mut p = Problem::from_toml(&src, "two_lags.toml").unwrap();
    p.validation.random_plants = 200;
    p.validation.points = 400;
    let a = analyze_case(&p, 1).unwrap();
    assert_eq!(a.template_plants, 1 + 8 + 12 + 500);
    assert!(a.design.min_gain.is_some());
    assert_eq!(a.validation.all_stable, Some(true));
    assert_eq!(a.validation.specs.len(), 3);
}

#[test]
fn beam_as_expression_gives_the_same_bounds() {
    let src = with(
        "model = \"beam\"",
        "transfer_function = \"k*(s^2/w3^2 + 2*z3*s/w3 + 1)/((s^2/w1^2 + 2*z1*s/w1 + 1)*(s^2/w2^2 + 2*z2*s/w2 + 1))\"",
    );
    let e = Problem::from_toml(&src, "p.toml").unwrap();
    let b = Problem::paper();
    let fam_e = e.case_family(1).unwrap();
    let fam_b = b.case_family(1).unwrap();
    let set = fam_b.plant_set(&b.template).unwrap();
    let ks = set.loop_gain_samples(5, &fam_b);
    let te = Template::all(&fam_e, &set, &b.design_frequencies);
    let tb = Template::all(&fam_b, &set, &b.design_frequencies);
    let be = Bounds::compute(&te, &e.specs, &e.phase_grid, &ks);
    let bb = Bounds::compute(&tb, &b.specs, &b.phase_grid, &ks);
    for (fe, fb) in be.frequencies.iter().zip(&bb.frequencies) {
        for (se, sb) in fe.combined.iter().zip(&fb.combined) {
            assert_eq!(se.0.len(), sb.0.len());
            for (x, y) in se.0.iter().zip(&sb.0) {
                let rel = |a: f64, b: f64| if a == b { 0.0 } else { ((a - b) / b).abs() };
                assert!(rel(x.0, y.0) < 1e-9 && rel(x.1, y.1) < 1e-9, "{x:?} {y:?}");
            }
        }
    }
}

/// A robust-stability weight below 0 dB cannot be met by any loop with gain: refused
/// at the value; a negative dB weight on a disturbance spec is an attenuation and stays.
#[test]
fn robust_stability_below_0_db_is_refused_at_the_value() {
    let src = with("weight_db = 1.6", "weight_db = -2");
    let e = err(&src);
    let line = line_of(&src, "weight_db = -2");
    assert!(
        e.starts_with(&format!("p.toml: line {line}, column 13:")),
        "{e}"
    );
    assert!(e.contains("below 0 dB") && e.contains("weight_tf"), "{e}");
    let src = with("weight_db = 1.6", "weight = 0.5");
    let e = err(&src);
    assert!(
        e.starts_with(&format!(
            "p.toml: line {}, column 10:",
            line_of(&src, "weight = 0.5")
        )),
        "{e}"
    );
    let src = with("weight_tf = \"s/(s + 2.5)\"", "weight_db = -6");
    assert_eq!(err(&src), "parsed");
}

#[test]
fn sizes_beyond_their_limits_are_refused_at_their_table() {
    // Counts that would overflow the plant count, or allocate without bound.
    let huge = usize::MAX.to_string();
    let src = with("edge_points = 1 ", &format!("edge_points = {huge} "));
    let e = err(&src);
    assert!(e.contains("edge_points") && e.contains("at most"), "{e}");
    assert!(
        e.starts_with(&format!("p.toml: line {},", line_of(&src, "[template]"))),
        "{e}"
    );

    let src = with("points = 2000", "points = 1000000000000");
    let e = err(&src);
    assert!(e.contains("2 to 1000000 points"), "{e}");
    assert!(
        e.starts_with(&format!("p.toml: line {},", line_of(&src, "[validation]"))),
        "{e}"
    );

    let src = with("random_plants = 2000", "random_plants = 1000001");
    assert!(err(&src).contains("at most 1000000"), "{}", err(&src));

    let src = with("loop_gain_samples = 5", "loop_gain_samples = 100000");
    assert!(
        err(&src).contains("loop_gain_samples 100000"),
        "{}",
        err(&src)
    );

    // Within each limit but not together: refused when the set is drawn.
    let src = with("random_points = 500 ", "random_points = 1000000 ");
    let p = Problem::from_toml(&src, "p.toml").unwrap();
    let e = p.family.plant_set(&p.template).unwrap_err();
    assert!(e.contains("more than 1000000"), "{e}");
}

#[test]
fn design_frequencies_are_limited() {
    let many = vec!["1.0"; qft::problem::MAX_DESIGN_FREQUENCIES + 1].join(", ");
    let start = Problem::PAPER_TOML.find("design_frequencies = [").unwrap();
    let end = start + Problem::PAPER_TOML[start..].find(']').unwrap() + 1;
    let src = format!(
        "{}design_frequencies = [{many}]{}",
        &Problem::PAPER_TOML[..start],
        &Problem::PAPER_TOML[end..]
    );
    let e = err(&src);
    assert!(e.contains("10001 entries, more than 10000"), "{e}");
}

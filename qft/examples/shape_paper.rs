//! Automatic loop shaping of the paper's faulty-case controller.
//! Run: `cargo run --release -p qft --example shape_paper`.

fn main() -> Result<(), String> {
    let p = qft::problem::Problem::paper();
    let s = qft::shaping::shape(&p, 1, &qft::shaping::ShapeOptions::default())?;
    println!(
        "reference {}\n  max |T| {:.3} dB, max |S|/Bd {:.4}, hf gain {:.4e}",
        s.reference, s.reference_max_t_db, s.reference_max_s_ratio, s.reference_hf_gain
    );
    println!("found     {}\n  max |T| {:.3} dB, max |S|/Bd {:.4}, hf gain {:.4e} ({:.3} x), meets all: {}", s.controller, s.max_t_db, s.max_s_ratio, s.hf_gain, s.hf_gain_ratio, s.meets_all);
    println!(
        "{} evaluations, {:.0} ms, margins {:?}",
        s.evaluations, s.elapsed_ms, s.margins_db
    );
    Ok(())
}

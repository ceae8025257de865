use qft::*;
use qft::family::*;
use qft::spec::*;
use qft::template::Template;
use qft::bounds::*;
fn main() {
    let fam0 = PlantFamily::beam(&BeamSet::paper());
    let famf = fam0.clone().with_faults(vec![Param::new("ka", Interval::new(0.4,0.6)), Param::new("ks", Interval::new(0.4,0.6))]);
    let specs = vec![Spec::paper_stability(), Spec::paper_disturbance().unwrap()];
    let opts = TemplateOptions::default();
    let vopts = validate::ValidationOptions::default();
    let dense = vopts.grid();
    for (fam, g) in [(&fam0, 13.5), (&famf, 83.0)] {
        let set = fam.plant_set(&opts).unwrap();
        let ks = set.loop_gain_samples(opts.loop_gain_samples, fam);
        let t0 = std::time::Instant::now();
        let tpl = Template::all(fam, &set, &paper::DESIGN_FREQUENCIES);
        let b = Bounds::compute(&tpl, &specs, &PhaseGrid::default(), &ks);
        println!("bounds {:?} points {}", t0.elapsed(), set.len());
        let t0 = std::time::Instant::now();
        let d = design::design_gain(fam, &set, &tpl, &specs, &ks, &paper::controller(1.0), &dense);
        println!("design {:?}: min {:?} maxrs {:?} dense_rs {:?} dense_allowed {:?} stable {:?}", t0.elapsed(), d.min_gain, d.max_gain_robust_stability, d.dense_max_gain_robust_stability, d.dense_allowed.0, d.nominally_stable);
        for f in &d.per_frequency { println!("  w {} min {:?} allowed {:?}", f.w, f.min_gain, f.allowed.0); }
        let lc = check_loop(&tpl, &specs, &ks, |w| tpl[0].nominal / tpl[0].nominal * fam.freq_response(&set.nominal, w) * set.nominal_loop_gain * paper::controller(g).freq_response(w));
        println!("loop check worst {} at {} passes {}", lc.worst_margin_db, lc.worst_w, lc.passes);
        let vset = fam.plant_set(&TemplateOptions{edge_points:0, random_points:2000, seed:2, loop_gain_samples:5}).unwrap();
        let vk = vset.loop_gain_samples(5, fam);
        let t0 = std::time::Instant::now();
        let v = validate::validate(fam, &vset, &specs, &paper::controller(g), &paper::DESIGN_FREQUENCIES, &vopts, &vk);
        println!("validate {:?}", t0.elapsed());
        for s in &v.specs { println!("  {} design {:?}\n   dense {:?}", s.label, s.design.as_ref().map(|w| (w.value_db, w.ratio, w.w, w.loop_gain)), s.dense.as_ref().map(|w| (w.value_db, w.ratio, w.w, w.loop_gain))); }
        println!("  stable {:?} unstable {}", v.all_stable, v.unstable.len());
    }
    // switching
    let set = fam0.plant_set(&TemplateOptions{edge_points:0, random_points:2000, seed:2, loop_gain_samples:5}).unwrap();
    let ks: Vec<f64> = vec![0.16, 0.24, 0.36];
    let ws = design::logspace(1e-2, 1e4, 2000);
    let pairs_a: Vec<(f64,f64)> = ks.iter().map(|&k| (1.0, k)).collect();
    let pairs_b: Vec<(f64,f64)> = ks.iter().map(|&k| (k, k)).collect();
    let g1 = paper::controller(13.5); let g2 = paper::controller(83.0);
    let a = switching::switching(&fam0, &set, &g1, &g2, &pairs_a, &ws);
    let b = switching::switching(&fam0, &set, &g1, &g2, &pairs_b, &ws);
    println!("switch (1,k): {} at {} k {:?}", a.max_deg, a.w, (a.loop_gain_1, a.loop_gain_2));
    println!("switch (k,k): {} at {} k {:?}", b.max_deg, b.w, (b.loop_gain_1, b.loop_gain_2));
    let s2 = paper::DESIGN_FREQUENCIES;
    let a = switching::switching(&fam0, &set, &g1, &g2, &pairs_a, &s2);
    let b = switching::switching(&fam0, &set, &g1, &g2, &pairs_b, &s2);
    println!("design freqs: (1,k) {} at {}; (k,k) {} at {}", a.max_deg, a.w, b.max_deg, b.w);
}

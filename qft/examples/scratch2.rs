use qft::*;
use qft::family::*;
use qft::spec::*;
fn main() {
    let fam0 = PlantFamily::beam(&BeamSet::paper());
    let specs = vec![Spec::paper_stability()];
    for (ep, nr, pts) in [(0usize, 2000usize, 2000usize), (0, 2000, 20000), (3, 2000, 2000), (3, 2000, 20000), (0, 50000, 20000)] {
        let vopts = validate::ValidationOptions { points: pts, edge_points: ep, random_plants: nr, ..Default::default() };
        let vset = fam0.plant_set(&TemplateOptions{edge_points:ep, random_points:nr, seed:2, loop_gain_samples:5}).unwrap();
        let v = validate::validate(&fam0, &vset, &specs, &paper::controller(13.5), &paper::DESIGN_FREQUENCIES, &vopts, &[1.0]);
        let d = v.specs[0].dense.as_ref().unwrap();
        println!("ep {ep} nr {nr} pts {pts}: {} dB at {} plant {:?} kind {:?}", d.value_db, d.w, d.params, vset.kinds[d.plant]);
    }
}

use grainspread::pipeline::contact_fidelity::*;
use rapier3d::prelude::*;
#[test]
fn scratch() {
    let base = grainspread::scenario::parse_str(grainspread::scenario::QUICK_RON, "quick.ron").unwrap();
    let setting = Setting { dt: base.solver.dt, substeps: base.solver.substeps, mode: Some(base.solver.hook_mode) };
    for partner in [PairKind::Flat, PairKind::Bump{lambda:1.0}] {
    for (speed, ratio) in [(0.2, 0.0), (0.2, 0.5), (1.0, 1.5)] {
        let case = Case { d_a: 1.0, partner, v_n: speed / (1.0f64 + ratio * ratio).sqrt(), ratio };
        for lead in LEADS {
            let mid = rapier_at_place(&base, &case, &setting, lead, MID_BOX, |_| {});
            let place = Place { ly: 8.0, y: 0.3 };
            let seam = rapier_at_place(&base, &case, &setting, lead, place, |_| {});
            let pre = rapier_at_place(&base, &case, &setting, lead, place, |sim| sim.raw_step(Vector::ZERO, None));
            eprintln!("{} |v| {speed} r {ratio} lead {lead}: mid {:.4} {:.4} {:.4} | seam {:.4} {:.4} {:.4} | prestep {:.4} {:.4} {:.4}",
              case.pair_label(), mid.e_n, mid.v_t, mid.spin_a, seam.e_n, seam.v_t, seam.spin_a, pre.e_n, pre.v_t, pre.spin_a);
        }
    }}
}

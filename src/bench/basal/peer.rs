//! The peer's side of `bench-basal`: LAMMPS (`pair_style granular`, the study's contact) on
//! the layer's data file, with the repository's copy of the peer's `in.common` and `params.in`
//! and an input written here (`in.basal`): the plate moved as x = a sin(w t) (`fix move
//! wiggle`) with the frictionless x walls that hold the layer (`fix wall/gran/region` on a
//! block moving with the plate), dt 1e-4, and three outputs read back:
//!
//! - `grains.dump`: every grain (id radius x y z vx vy vz omegax omegay omegaz) at the phase
//!   bins' centres;
//! - `contacts.dump`: every pair in contact at the same instants (ids, F_n, |F_t| from
//!   `compute pair/local force p4`; the grain/plate ones are those with a plate atom);
//! - `basal_force.txt`: the force on the plate's spheres averaged over windows of
//!   [`FORCE_WINDOW`] steps (`fix ave/time`), whose opposite is the plate's force on the grains.

use super::stats::{Accum, Grain, Measure, PHASES};
use crate::io::lammps_run::{copy_inputs, read_dump, run_input};
use std::path::Path;

/// The peer's time step, in sqrt(d/g).
pub const DT: f64 = 1e-4;

/// Steps per window of the plate's force: 100 steps = 0.01, our default step, so that
/// <|F_x|> is taken at the same time resolution on both sides.
pub const FORCE_WINDOW: u64 = 100;

/// The input written beside the data file (units d = m = g = 1).
pub fn input(m: &Measure, walls: f64, nrun: u64, nsnap: u64) -> String {
    format!(
        "# grainspread bench-basal: the layer on the vibrated plate (written by grainspread)\n\
         include in.common\n\
         fix wig base move wiggle {a} NULL NULL {period}\n\
         # the frictionless x walls, moving with the plate (x = a sin(w t), as the base; fix\n\
         # wall/gran's own wiggle is a (1 - cos(w t))): e_n grain/grain with m_eff 1, mu 0\n\
         variable gn_w equal 2*sqrt(v_kn)*abs(ln(v_en_gg))/sqrt(PI^2+ln(v_en_gg)^2)\n\
         variable xw equal {a}*sin(2*PI*time/{period})\n\
         region xwalls block {lo} {walls} INF INF INF INF side in move v_xw NULL NULL units box\n\
         fix xw grains wall/gran/region hooke/history ${{kn}} NULL ${{gn_w}} NULL 0 0 region xwalls\n\
         timestep {DT}\n\
         compute fb base reduce sum fx fy fz\n\
         fix fav all ave/time 1 {FORCE_WINDOW} {FORCE_WINDOW} c_fb[1] c_fb[3] file basal_force.txt\n\
         compute pl all pair/local force p4\n\
         compute pp all property/local patom1 patom2\n\
         dump dc all local {nsnap} contacts.dump c_pp[1] c_pp[2] c_pl[1] c_pl[2]\n\
         dump dg grains custom {nsnap} grains.dump id radius x y z vx vy vz omegax omegay omegaz\n\
         dump_modify dg sort id\n\
         thermo_style custom step time v_kepg cpu\n\
         thermo {thermo}\n\
         run {nrun}\n",
        a = m.amplitude,
        period = m.period,
        lo = -walls,
        thermo = (nrun / 20).max(1),
    )
}

/// Runs LAMMPS in `work` (the data file `data.layer` and the peer's inputs copied there) on
/// `ranks` MPI ranks; returns the measurements and LAMMPS' loop time in s.
#[allow(clippy::too_many_arguments)]
pub fn run(
    inputs: &Path,
    work: &Path,
    m: &Measure,
    walls: f64,
    periods: f64,
    grains: u64,
    mu_p: f64,
    density: f64,
    ranks: usize,
) -> Result<(Accum, f64), String> {
    copy_inputs(inputs, work, &["in.common", "params.in"])?;
    let nsnap = (m.period / PHASES as f64 / DT).round() as u64;
    let nrun = nsnap * (periods * PHASES as f64).round() as u64;
    std::fs::write(work.join("in.basal"), input(m, walls, nrun, nsnap))
        .map_err(|e| format!("{}: {e}", work.display()))?;
    let loop_s = run_input(
        work,
        "in.basal",
        &[("data", "data.layer".into())],
        ranks,
        nrun,
    )?;
    // Snapshot k is at step k nsnap, time k nsnap dt: its bin is the one of k / PHASES.
    let mut acc = Accum::default();
    let snap_time = |step: u64| step as f64 / nsnap as f64 * (m.period / PHASES as f64);
    for (step, atoms) in read_dump(&work.join("grains.dump"), 11)? {
        let g: Vec<Grain> = atoms
            .iter()
            .map(|a| Grain {
                r: a[1],
                x: [a[2], a[3], a[4]],
                v: [a[5], a[6], a[7]],
                w: [a[8], a[9], a[10]],
                m: crate::geometry::grain_mass(density, a[1] as f32) as f64,
            })
            .collect();
        acc.snapshot(m, snap_time(step), &g);
    }
    for (step, rows) in read_dump(&work.join("contacts.dump"), 4)? {
        let t = snap_time(step);
        for r in rows {
            let (i, j) = (r[0] as u64, r[1] as u64);
            // Grains are atoms 1..=grains, plate spheres after them.
            if (i > grains) == (j > grains) || r[2] <= 0.0 {
                continue;
            }
            let ratio = r[3] / (mu_p * r[2]);
            acc.contact(m, t, ratio, ratio >= super::stats::SLIDING, false, false);
        }
    }
    let force = std::fs::read_to_string(work.join("basal_force.txt"))
        .map_err(|e| format!("{}: {e}", work.join("basal_force.txt").display()))?;
    for line in force.lines().filter(|l| !l.starts_with('#')) {
        let w: Vec<f64> = line
            .split_whitespace()
            .filter_map(|v| v.parse().ok())
            .collect();
        if w.len() < 3 {
            continue;
        }
        // The window's middle; the plate's force on the grains is minus the grains' on it.
        let t = (w[0] - (FORCE_WINDOW as f64 - 1.0) / 2.0) * DT;
        acc.force(m, t, -w[1], -w[2]);
    }
    Ok((acc, loop_s))
}

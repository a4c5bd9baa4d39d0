//! A LAMMPS data file written as text, made from spheres, and turned into a scene's parts.

use super::data::{err, Atom, LammpsData, LammpsError};
use crate::geometry::Sphere;
use crate::scenario::{Heap, Plate, Scenario};
use std::fmt::Write as _;

impl LammpsData {
    /// The data file as text (write_data layout), every number in Rust's shortest round-trip form.
    pub fn to_text(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(s, "{}", self.title.replace('\n', " "));
        let _ = writeln!(s);
        let _ = writeln!(s, "{} atoms", self.atoms.len());
        let _ = writeln!(s, "{} atom types", self.atom_types);
        let _ = writeln!(s);
        for (k, name) in ["xlo xhi", "ylo yhi", "zlo zhi"].iter().enumerate() {
            let _ = writeln!(s, "{} {} {name}", self.bounds[k][0], self.bounds[k][1]);
        }
        let _ = writeln!(s, "\nAtoms # sphere\n");
        for a in &self.atoms {
            let [x, y, z] = a.position;
            let _ = write!(
                s,
                "{} {} {} {} {x} {y} {z}",
                a.id, a.kind, a.diameter, a.density
            );
            if let Some([ix, iy, iz]) = a.image {
                let _ = write!(s, " {ix} {iy} {iz}");
            }
            s.push('\n');
        }
        if self.has_velocities {
            let _ = writeln!(s, "\nVelocities\n");
            for a in &self.atoms {
                let [vx, vy, vz] = a.velocity;
                let [wx, wy, wz] = a.omega;
                let _ = writeln!(s, "{} {vx} {vy} {vz} {wx} {wy} {wz}", a.id);
            }
        }
        s
    }

    /// A data file of grains (type 1) and plate spheres (type 2) in a box: x in
    /// [-lx/2, lx/2], y in [0, ly], z from below the plate to `z_hi`.
    pub fn from_spheres(
        title: &str,
        grains: &[(Sphere, [f64; 3], [f64; 3])],
        bumps: &[Sphere],
        density: f64,
        lx: f64,
        ly: f64,
        z_hi: f64,
    ) -> LammpsData {
        let mut atoms = Vec::with_capacity(grains.len() + bumps.len());
        for (g, v, w) in grains {
            atoms.push(sphere_atom(atoms.len() as u64 + 1, 1, g, density, *v, *w));
        }
        let mut z_lo = -1.0f64;
        for b in bumps {
            z_lo = z_lo.min(b.centre[2] - 2.0 * b.radius);
            atoms.push(sphere_atom(
                atoms.len() as u64 + 1,
                2,
                b,
                density,
                [0.0; 3],
                [0.0; 3],
            ));
        }
        LammpsData {
            title: title.to_string(),
            atom_types: 2,
            bounds: [[-lx / 2.0, lx / 2.0], [0.0, ly], [z_lo, z_hi]],
            atom_lines: vec![0; atoms.len()],
            atoms,
            has_velocities: true,
        }
    }

    /// The run's pieces from this file: the scenario with box.lx and box.ly from the header and
    /// the grain count from the file; grains (sphere, velocity, spin), x centred on the box and y
    /// from 0; the plate spheres. Refuses files that do not fit the scenario's plate or grains.
    #[allow(clippy::type_complexity)]
    pub fn to_scene_parts(
        &self,
        s: &Scenario,
        file: &str,
    ) -> Result<
        (
            Scenario,
            (Vec<Sphere>, Vec<[f64; 3]>, Vec<[f64; 3]>),
            Vec<Sphere>,
        ),
        LammpsError,
    > {
        let mut s2 = s.clone();
        let [bx, by, _] = self.bounds;
        s2.domain.lx = bx[1] - bx[0];
        s2.domain.ly = by[1] - by[0];
        let (dx, dy) = (-(bx[0] + bx[1]) / 2.0, -by[0]);
        let (mut grains, mut vels, mut spins, mut bumps) = (vec![], vec![], vec![], vec![]);
        let atom_line = |k: usize| self.atom_lines.get(k).copied().unwrap_or(0);
        let (dmin, dmax) = (s.grains.diameter_min, s.grains.diameter_max);
        for (k, a) in self.atoms.iter().enumerate() {
            let line = atom_line(k);
            let sphere = Sphere {
                centre: [a.position[0] + dx, a.position[1] + dy, a.position[2]],
                radius: a.diameter / 2.0,
            };
            if a.kind == 1 {
                if (a.density - s.grains.density).abs() > 1e-6 * s.grains.density {
                    return err(
                        file,
                        line,
                        format!(
                            "atom {}: density {} differs from the scenario's grains.density {}",
                            a.id, a.density, s.grains.density
                        ),
                    );
                }
                if a.diameter < dmin * (1.0 - 1e-6) || a.diameter > dmax * (1.0 + 1e-6) {
                    return err(
                        file,
                        line,
                        format!(
                            "atom {}: diameter {} is outside the scenario's grains.diameter_min..diameter_max = {dmin}..{dmax}",
                            a.id,
                            a.diameter
                        ),
                    );
                }
                let x = sphere.centre[0];
                if x.abs() >= s2.domain.lx / 2.0 {
                    return err(
                        file,
                        line,
                        format!(
                            "atom {}: x = {} is outside the box (xlo xhi)",
                            a.id, a.position[0]
                        ),
                    );
                }
                grains.push(sphere);
                vels.push(a.velocity);
                spins.push(a.omega);
            } else {
                bumps.push(sphere);
            }
        }
        if grains.is_empty() {
            return err(file, 0, "no grains (atoms of type 1)");
        }
        match s.plate {
            Plate::Smooth if !bumps.is_empty() => {
                return err(
                    file,
                    0,
                    format!(
                        "{} plate spheres (type 2), but the scenario's plate is Smooth",
                        bumps.len()
                    ),
                )
            }
            Plate::Bumpy { lambda } => {
                if bumps.is_empty() {
                    return err(file, 0, format!("no plate spheres (type 2), but the scenario's plate is Bumpy(lambda: {lambda})"));
                }
                let mean = bumps.iter().map(|b| 2.0 * b.radius).sum::<f64>() / bumps.len() as f64;
                if (mean - lambda).abs() > 0.25 * lambda {
                    return err(file, 0, format!("the plate spheres' mean diameter is {mean:.3}, the scenario's plate is Bumpy(lambda: {lambda})"));
                }
            }
            _ => {}
        }
        s2.grains.heap = Heap::Count(grains.len() as u64);
        Ok((s2, (grains, vels, spins), bumps))
    }
}

/// Atom `id` of type `kind` for sphere `s`, moving with `v` and spinning with `w`.
fn sphere_atom(id: u64, kind: u32, s: &Sphere, density: f64, v: [f64; 3], w: [f64; 3]) -> Atom {
    Atom {
        id,
        kind,
        diameter: 2.0 * s.radius,
        density,
        position: s.centre,
        image: None,
        velocity: v,
        omega: w,
    }
}

//! LAMMPS data files with `atom_style sphere` (read_data / write_data format), import and export.
//!
//! Supported: the title line; header keywords `atoms`, `atom types` (1 or 2), `xlo xhi`,
//! `ylo yhi`, `zlo zhi` (and zero counts of bonds, angles, dihedrals, impropers and their types);
//! sections `Atoms` (style comment absent or `# sphere`; columns `id type diameter density x y z`
//! with optional image flags `ix iy iz`) and `Velocities` (`id vx vy vz wx wy wz`). `#` starts a
//! comment. Type 1 atoms are grains, type 2 the fixed spheres of the plate. Anything else
//! (triclinic boxes, other atom styles, other sections) is refused with an error naming the line.
//! Units are grainspread's (LAMMPS `units lj` with d = m = g = 1).

use crate::geometry::Sphere;
use crate::scenario::{Heap, Plate, Scenario};
use std::collections::HashMap;
use std::fmt::Write as _;
use std::path::Path;

/// One atom of a data file.
#[derive(Debug, Clone, PartialEq)]
pub struct Atom {
    pub id: u64,
    /// 1 = grain, 2 = plate sphere.
    pub kind: u32,
    /// Diameter, in d.
    pub diameter: f64,
    /// Density, in m / d^3.
    pub density: f64,
    /// Centre, in d.
    pub position: [f64; 3],
    /// Periodic image flags, when the file had them.
    pub image: Option<[i64; 3]>,
    /// Velocity (sqrt(g d)) and spin (sqrt(g/d)); zero when the file has no Velocities section.
    pub velocity: [f64; 3],
    pub omega: [f64; 3],
}

/// A parsed data file.
#[derive(Debug, Clone, PartialEq)]
pub struct LammpsData {
    /// The first line, verbatim (without the newline).
    pub title: String,
    /// Number of atom types declared in the header (1 or 2).
    pub atom_types: u32,
    /// Box bounds (lo, hi) in x, y, z, in d.
    pub bounds: [[f64; 2]; 3],
    pub atoms: Vec<Atom>,
    /// Whether the file had a Velocities section (written back only then).
    pub has_velocities: bool,
    /// 1-based line of each atom in the file it was read from (0 when built in memory); for
    /// errors only (a round trip compares everything else).
    pub atom_lines: Vec<usize>,
}

/// A data file that cannot be used: the file, the 1-based line (0: the file as a whole), why.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{file}:{line}: {message}")]
pub struct LammpsError {
    pub file: String,
    pub line: usize,
    pub message: String,
}

fn err<T>(file: &str, line: usize, message: impl Into<String>) -> Result<T, LammpsError> {
    Err(LammpsError {
        file: file.to_string(),
        line,
        message: message.into(),
    })
}

fn num<T: std::str::FromStr>(
    file: &str,
    line: usize,
    what: &str,
    s: &str,
) -> Result<T, LammpsError> {
    s.parse::<T>().or_else(|_| {
        err(
            file,
            line,
            format!("{what}: `{s}` is not a valid number of the expected kind"),
        )
    })
}

fn real(file: &str, line: usize, what: &str, s: &str) -> Result<f64, LammpsError> {
    let v: f64 = num(file, line, what, s)?;
    if !v.is_finite() {
        return err(file, line, format!("{what}: `{s}` is not finite"));
    }
    Ok(v)
}

/// Header keywords, longest first (so that `atom types` is not read as `types`).
const HEADER_KEYWORDS: [&str; 18] = [
    "extra dihedral per atom",
    "extra improper per atom",
    "extra special per atom",
    "extra angle per atom",
    "extra bond per atom",
    "dihedral types",
    "improper types",
    "angle types",
    "bond types",
    "atom types",
    "dihedrals",
    "impropers",
    "xy xz yz",
    "xlo xhi",
    "ylo yhi",
    "zlo zhi",
    "angles",
    "atoms",
];

const SECTIONS: [&str; 18] = [
    "Atoms",
    "Velocities",
    "Masses",
    "Ellipsoids",
    "Lines",
    "Triangles",
    "Bodies",
    "Bonds",
    "Angles",
    "Dihedrals",
    "Impropers",
    "Pair Coeffs",
    "PairIJ Coeffs",
    "Bond Coeffs",
    "Angle Coeffs",
    "Dihedral Coeffs",
    "Improper Coeffs",
    "BondBond Coeffs",
];

/// Parses data-file text; `file` names it in errors. Never panics on any input.
pub fn parse(text: &str, file: &str) -> Result<LammpsData, LammpsError> {
    let lines: Vec<&str> = text.lines().collect();
    if lines.is_empty() {
        return err(
            file,
            0,
            "empty file: a LAMMPS data file starts with a title line",
        );
    }
    let title = lines[0].trim_end_matches('\r').to_string();
    let strip = |l: &str| l.split('#').next().unwrap_or("").trim().to_string();
    let mut n_atoms: Option<(u64, usize)> = None;
    let mut atom_types: Option<u32> = None;
    let mut bounds: [Option<[f64; 2]>; 3] = [None; 3];
    let mut i = 1;
    // Header.
    while i < lines.len() {
        let ln = i + 1;
        let l = strip(lines[i]);
        if l.is_empty() {
            i += 1;
            continue;
        }
        if SECTIONS.iter().any(|s| l.starts_with(s)) {
            break;
        }
        let w: Vec<&str> = l.split_whitespace().collect();
        let keyword = HEADER_KEYWORDS
            .iter()
            .find(|k| l.ends_with(*k) && w.len() > k.split(' ').count())
            .map_or_else(|| w[1..].join(" "), |k| k.to_string());
        match keyword.as_str() {
            "atoms" | "atom types" if w.len() != keyword.split(' ').count() + 1 => {
                return err(file, ln, format!("`{l}`: expected `N {keyword}`"));
            }
            "atoms" => n_atoms = Some((num(file, ln, "atoms", w[0])?, ln)),
            "atom types" => {
                let t: u32 = num(file, ln, "atom types", w[0])?;
                if !(1..=2).contains(&t) {
                    return err(
                        file,
                        ln,
                        format!(
                            "{t} atom types: grainspread reads type 1 (grains) and type 2 (plate spheres) only"
                        ),
                    );
                }
                atom_types = Some(t);
            }
            "xlo xhi" | "ylo yhi" | "zlo zhi" => {
                if w.len() != 4 {
                    return err(file, ln, format!("`{l}`: expected `lo hi {keyword}`"));
                }
                let k = (keyword.as_bytes()[0] - b'x') as usize;
                let lo = real(file, ln, &keyword, w[0])?;
                let hi = real(file, ln, &keyword, w[1])?;
                if hi <= lo {
                    return err(file, ln, format!("{keyword}: hi {hi} must exceed lo {lo}"));
                }
                bounds[k] = Some([lo, hi]);
            }
            "xy xz yz" => {
                return err(file, ln, "triclinic boxes (xy xz yz) are not supported")
            }
            "bonds" | "angles" | "dihedrals" | "impropers" | "bond types" | "angle types"
            | "dihedral types" | "improper types" | "extra bond per atom"
            | "extra angle per atom" | "extra dihedral per atom" | "extra improper per atom"
            | "extra special per atom" => {
                let c: u64 = num(file, ln, &keyword, w[0])?;
                if c != 0 {
                    return err(
                        file,
                        ln,
                        format!("{c} {keyword}: molecular topology is not supported"),
                    );
                }
            }
            _ => {
                return err(
                    file,
                    ln,
                    format!("unsupported header line `{l}` (supported: atoms, atom types, xlo xhi, ylo yhi, zlo zhi)"),
                )
            }
        }
        i += 1;
    }
    let Some((n, n_line)) = n_atoms else {
        return err(file, 0, "the header has no `N atoms` line");
    };
    let Some(atom_types) = atom_types else {
        return err(file, 0, "the header has no `N atom types` line");
    };
    let mut b = [[0.0; 2]; 3];
    for (k, name) in ["xlo xhi", "ylo yhi", "zlo zhi"].iter().enumerate() {
        match bounds[k] {
            Some(v) => b[k] = v,
            None => return err(file, 0, format!("the header has no `{name}` line")),
        }
    }
    let mut atoms: Vec<Atom> = Vec::new();
    let mut index: HashMap<u64, usize> = HashMap::new();
    let mut has_velocities = false;
    let mut seen_atoms = false;
    let mut atom_lines = Vec::new();
    // Sections.
    while i < lines.len() {
        let ln = i + 1;
        let raw = lines[i];
        let l = strip(raw);
        if l.is_empty() {
            i += 1;
            continue;
        }
        let (name, style) = {
            let mut parts = raw.splitn(2, '#');
            (
                parts.next().unwrap_or("").trim().to_string(),
                parts.next().map(|s| s.trim().to_string()),
            )
        };
        let section = name.as_str();
        if section != "Atoms" && section != "Velocities" {
            if SECTIONS.contains(&section) {
                return err(
                    file,
                    ln,
                    format!("section `{section}` is not supported (atom_style sphere: Atoms, Velocities)"),
                );
            }
            return err(
                file,
                ln,
                format!("expected a section keyword (Atoms, Velocities), found `{l}`"),
            );
        }
        if section == "Atoms" {
            if seen_atoms {
                return err(file, ln, "a second Atoms section");
            }
            seen_atoms = true;
            if let Some(st) = style.as_deref().filter(|s| !s.is_empty()) {
                if st.split_whitespace().next() != Some("sphere") {
                    return err(
                        file,
                        ln,
                        format!("atom style `{st}` is not supported: only `Atoms # sphere`"),
                    );
                }
            }
        } else {
            if !seen_atoms {
                return err(file, ln, "Velocities before Atoms");
            }
            if has_velocities {
                return err(file, ln, "a second Velocities section");
            }
            has_velocities = true;
        }
        i += 1;
        let mut read = 0u64;
        while read < n {
            if i >= lines.len() {
                return err(
                    file,
                    lines.len(),
                    format!("the {section} section ends after {read} of the {n} atoms declared on line {n_line}"),
                );
            }
            let ln = i + 1;
            let l = strip(lines[i]);
            i += 1;
            if l.is_empty() {
                continue;
            }
            let w: Vec<&str> = l.split_whitespace().collect();
            if section == "Atoms" {
                if w.len() != 7 && w.len() != 10 {
                    return err(
                        file,
                        ln,
                        format!(
                            "{} columns: atom_style sphere has `id type diameter density x y z` (+ optional `ix iy iz`)",
                            w.len()
                        ),
                    );
                }
                let id: u64 = num(file, ln, "atom id", w[0])?;
                let kind: u32 = num(file, ln, "atom type", w[1])?;
                if kind == 0 || kind > atom_types {
                    return err(
                        file,
                        ln,
                        format!(
                            "atom type {kind} is not in 1..={atom_types} (the header's atom types)"
                        ),
                    );
                }
                let diameter = real(file, ln, "diameter", w[2])?;
                let density = real(file, ln, "density", w[3])?;
                if diameter <= 0.0 || density <= 0.0 {
                    return err(
                        file,
                        ln,
                        format!("diameter {diameter} and density {density} must be > 0 (point particles are not supported)"),
                    );
                }
                let mut position = [0.0; 3];
                for k in 0..3 {
                    position[k] = real(file, ln, ["x", "y", "z"][k], w[4 + k])?;
                }
                let image = if w.len() == 10 {
                    let mut im = [0i64; 3];
                    for k in 0..3 {
                        im[k] = num(file, ln, "image flag", w[7 + k])?;
                    }
                    Some(im)
                } else {
                    None
                };
                atom_lines.push(ln);
                if index.insert(id, atoms.len()).is_some() {
                    return err(file, ln, format!("atom id {id} appears twice"));
                }
                atoms.push(Atom {
                    id,
                    kind,
                    diameter,
                    density,
                    position,
                    image,
                    velocity: [0.0; 3],
                    omega: [0.0; 3],
                });
            } else {
                if w.len() != 7 {
                    return err(
                        file,
                        ln,
                        format!("{} columns: Velocities of atom_style sphere have `id vx vy vz wx wy wz`", w.len()),
                    );
                }
                let id: u64 = num(file, ln, "atom id", w[0])?;
                let Some(&k) = index.get(&id) else {
                    return err(
                        file,
                        ln,
                        format!("velocity of atom {id}, which is not in Atoms"),
                    );
                };
                for c in 0..3 {
                    atoms[k].velocity[c] = real(file, ln, "velocity", w[1 + c])?;
                    atoms[k].omega[c] = real(file, ln, "angular velocity", w[4 + c])?;
                }
            }
            read += 1;
        }
    }
    if !seen_atoms {
        return err(file, 0, "no Atoms section");
    }
    Ok(LammpsData {
        title,
        atom_types,
        bounds: b,
        atoms,
        has_velocities,
        atom_lines,
    })
}

/// Reads and parses a data file; a name ending in `.gz` is read through gzip.
pub fn read(path: &Path) -> Result<LammpsData, LammpsError> {
    let file = path.display().to_string();
    let text = if path.extension().is_some_and(|e| e == "gz") {
        use std::io::Read as _;
        let f =
            std::fs::File::open(path).or_else(|e| err(&file, 0, format!("cannot read: {e}")))?;
        let mut s = String::new();
        flate2::read::GzDecoder::new(f)
            .read_to_string(&mut s)
            .or_else(|e| err(&file, 0, format!("cannot read it as gzip text: {e}")))?;
        s
    } else {
        std::fs::read_to_string(path).or_else(|e| err(&file, 0, format!("cannot read: {e}")))?
    };
    parse(&text, &file)
}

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
            atoms.push(Atom {
                id: atoms.len() as u64 + 1,
                kind: 1,
                diameter: 2.0 * g.radius,
                density,
                position: g.centre,
                image: None,
                velocity: *v,
                omega: *w,
            });
        }
        let mut z_lo = -1.0f64;
        for b in bumps {
            z_lo = z_lo.min(b.centre[2] - 2.0 * b.radius);
            atoms.push(Atom {
                id: atoms.len() as u64 + 1,
                kind: 2,
                diameter: 2.0 * b.radius,
                density,
                position: b.centre,
                image: None,
                velocity: [0.0; 3],
                omega: [0.0; 3],
            });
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

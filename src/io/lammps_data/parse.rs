//! Reading a LAMMPS data file: the header keywords and sections supported, every refusal naming
//! the line.

use super::data::{err, Atom, LammpsData, LammpsError};
use std::collections::HashMap;
use std::path::Path;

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
    let text = crate::io::text_file::read_text(path)
        .or_else(|e| err(&file, 0, format!("cannot read: {e}")))?;
    parse(&text, &file)
}

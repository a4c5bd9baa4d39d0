//! LAMMPS text dump files (the `dump custom` layout OVITO reads):
//!
//! ```text
//! ITEM: TIMESTEP
//! <step>
//! ITEM: NUMBER OF ATOMS
//! <N>
//! ITEM: BOX BOUNDS mm pp mm        (mm ff mm with walls in y)
//! <xlo> <xhi>
//! <ylo> <yhi>
//! <zlo> <zhi>
//! ITEM: ATOMS id type x y z vx vy vz radius
//! <one line per atom>
//! ```
//! Type 1 = grain, type 2 = plate sphere. Lab frame, units d, sqrt(g d). The boundary flags say:
//! free (shrink-wrapped) in x and z, fixed walls in y. Numbers are written in their shortest
//! round-trip form (f32 values read back as f32 are exact).

use std::fmt::Write as _;

/// One atom of a dump frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DumpAtom {
    pub id: u64,
    pub kind: u32,
    pub position: [f64; 3],
    pub velocity: [f64; 3],
    pub radius: f64,
}

/// One frame (snapshot).
#[derive(Debug, Clone, PartialEq)]
pub struct DumpFrame {
    pub timestep: u64,
    /// Boundary flags as written after `BOX BOUNDS`, e.g. `mm ff mm`.
    pub flags: String,
    pub bounds: [[f64; 2]; 3],
    pub atoms: Vec<DumpAtom>,
}

/// The column list we write.
pub const COLUMNS: &str = "id type x y z vx vy vz radius";

impl DumpFrame {
    /// Box bounds that hold every atom: x and y given, z from the atoms (at least [z_lo, z_hi]).
    pub fn fit_bounds(&mut self, x: [f64; 2], y: [f64; 2], z_lo: f64, z_hi: f64) {
        let (mut lo, mut hi) = (z_lo, z_hi);
        for a in &self.atoms {
            lo = lo.min(a.position[2] - a.radius);
            hi = hi.max(a.position[2] + a.radius);
        }
        self.bounds = [x, y, [lo, hi]];
    }

    /// The frame as dump text (one snapshot).
    pub fn to_text(&self) -> String {
        let mut s = String::with_capacity(64 * self.atoms.len() + 200);
        let _ = writeln!(s, "ITEM: TIMESTEP\n{}", self.timestep);
        let _ = writeln!(s, "ITEM: NUMBER OF ATOMS\n{}", self.atoms.len());
        let _ = writeln!(s, "ITEM: BOX BOUNDS {}", self.flags);
        for [lo, hi] in self.bounds {
            let _ = writeln!(s, "{lo} {hi}");
        }
        let _ = writeln!(s, "ITEM: ATOMS {COLUMNS}");
        for a in &self.atoms {
            let [x, y, z] = a.position;
            let [vx, vy, vz] = a.velocity;
            let _ = writeln!(
                s,
                "{} {} {x} {y} {z} {vx} {vy} {vz} {}",
                a.id, a.kind, a.radius
            );
        }
        s
    }
}

/// Writes an f32 through f64 so that `{}` prints the f32's shortest form: f32 values are
/// stored as f64 of the f32's shortest decimal.
pub fn f32_exact(v: f32) -> f64 {
    format!("{v}").parse().unwrap_or(v as f64)
}

/// Parses dump text (one or more snapshots with our columns, in any order). For tests and
/// tools; errors name the 1-based line.
pub fn parse(text: &str) -> Result<Vec<DumpFrame>, String> {
    let lines: Vec<&str> = text.lines().collect();
    let mut frames = Vec::new();
    let mut i = 0;
    let at = |i: usize| format!("line {}", i + 1);
    let next = |i: &mut usize| -> Result<&str, String> {
        let l = lines
            .get(*i)
            .ok_or(format!("line {}: unexpected end", *i + 1))?;
        *i += 1;
        Ok(l.trim())
    };
    while i < lines.len() {
        if lines[i].trim().is_empty() {
            i += 1;
            continue;
        }
        if next(&mut i)? != "ITEM: TIMESTEP" {
            return Err(format!("{}: expected ITEM: TIMESTEP", at(i - 1)));
        }
        let timestep = next(&mut i)?
            .parse()
            .map_err(|_| format!("{}: bad timestep", at(i - 1)))?;
        if next(&mut i)? != "ITEM: NUMBER OF ATOMS" {
            return Err(format!("{}: expected ITEM: NUMBER OF ATOMS", at(i - 1)));
        }
        let n: usize = next(&mut i)?
            .parse()
            .map_err(|_| format!("{}: bad atom count", at(i - 1)))?;
        let b = next(&mut i)?;
        let flags = b
            .strip_prefix("ITEM: BOX BOUNDS")
            .ok_or(format!("{}: expected ITEM: BOX BOUNDS", at(i - 1)))?
            .trim()
            .to_string();
        let mut bounds = [[0.0; 2]; 3];
        for bd in &mut bounds {
            let l = next(&mut i)?;
            let v: Vec<f64> = l
                .split_whitespace()
                .filter_map(|w| w.parse().ok())
                .collect();
            if v.len() != 2 {
                return Err(format!("{}: expected two box bounds", at(i - 1)));
            }
            *bd = [v[0], v[1]];
        }
        let head = next(&mut i)?;
        let cols: Vec<&str> = head
            .strip_prefix("ITEM: ATOMS")
            .ok_or(format!("{}: expected ITEM: ATOMS", at(i - 1)))?
            .split_whitespace()
            .collect();
        let col = |name: &str| {
            cols.iter()
                .position(|c| *c == name)
                .ok_or(format!("column {name} missing"))
        };
        let idx = [
            col("id")?,
            col("type")?,
            col("x")?,
            col("y")?,
            col("z")?,
            col("vx")?,
            col("vy")?,
            col("vz")?,
            col("radius")?,
        ];
        let mut atoms = Vec::with_capacity(n.min(1 << 24));
        for _ in 0..n {
            let l = next(&mut i)?;
            let w: Vec<&str> = l.split_whitespace().collect();
            if w.len() != cols.len() {
                return Err(format!(
                    "{}: {} values, {} columns",
                    at(i - 1),
                    w.len(),
                    cols.len()
                ));
            }
            let f = |k: usize| -> Result<f64, String> {
                w[idx[k]]
                    .parse()
                    .map_err(|_| format!("{}: bad number {}", at(i - 1), w[idx[k]]))
            };
            atoms.push(DumpAtom {
                id: w[idx[0]]
                    .parse()
                    .map_err(|_| format!("{}: bad id", at(i - 1)))?,
                kind: w[idx[1]]
                    .parse()
                    .map_err(|_| format!("{}: bad type", at(i - 1)))?,
                position: [f(2)?, f(3)?, f(4)?],
                velocity: [f(5)?, f(6)?, f(7)?],
                radius: f(8)?,
            });
        }
        frames.push(DumpFrame {
            timestep,
            flags,
            bounds,
            atoms,
        });
    }
    Ok(frames)
}

/// The `BOX BOUNDS` flags of our box: x and z free (`mm`, shrink-wrapped with a minimum), y
/// periodic (`pp`, so that OVITO and LAMMPS wrap it) or between walls (`ff`).
pub fn box_flags(periodic_y: bool) -> &'static str {
    if periodic_y {
        "mm pp mm"
    } else {
        "mm ff mm"
    }
}

/// Grains (f32, lab frame) and plate spheres (plate frame, shifted by `plate_x`, moving at
/// `plate_v`) as one dump frame in the box x in [-lx/2, lx/2], y in [0, ly], z fitted
/// (at least [-1, lz]). Grains get ids 1..=N and type 1, plate spheres N+1.. and type 2.
#[allow(clippy::too_many_arguments)]
pub fn frame_of(
    timestep: u64,
    positions: &[[f32; 3]],
    velocities: &[[f32; 3]],
    radii: &[f32],
    bumps: &[crate::geometry::Sphere],
    plate_x: f64,
    plate_v: f64,
    domain: &crate::scenario::Domain,
) -> DumpFrame {
    let mut atoms = Vec::with_capacity(positions.len() + bumps.len());
    for i in 0..positions.len() {
        let (p, v) = (positions[i], velocities[i]);
        atoms.push(DumpAtom {
            id: i as u64 + 1,
            kind: 1,
            position: p.map(f32_exact),
            velocity: v.map(f32_exact),
            radius: f32_exact(radii[i]),
        });
    }
    for b in bumps {
        atoms.push(DumpAtom {
            id: atoms.len() as u64 + 1,
            kind: 2,
            position: [b.centre[0] + plate_x, b.centre[1], b.centre[2]],
            velocity: [plate_v, 0.0, 0.0],
            radius: b.radius,
        });
    }
    let mut f = DumpFrame {
        timestep,
        flags: box_flags(domain.y_boundary == crate::scenario::YBoundary::Periodic).to_string(),
        bounds: [[0.0; 2]; 3],
        atoms,
    };
    f.fit_bounds(
        [-domain.lx / 2.0, domain.lx / 2.0],
        [0.0, domain.ly],
        -1.0,
        domain.lz,
    );
    f
}

//! What a LAMMPS data file holds (its atoms and box), and the error naming a file's line.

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

pub(super) fn err<T>(
    file: &str,
    line: usize,
    message: impl Into<String>,
) -> Result<T, LammpsError> {
    Err(LammpsError {
        file: file.to_string(),
        line,
        message: message.into(),
    })
}

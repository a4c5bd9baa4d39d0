//! A snapshot of every grain, in the lab frame.

/// The state of all grains at one instant, lab frame, f32 as stored in the log.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Frame {
    /// Time since the drive started, t, in sqrt(d/g).
    pub t: f64,
    /// Plate position x_p(t) = a sin(w t), in d.
    pub plate_x: f64,
    /// Grain centres, in d.
    pub positions: Vec<[f32; 3]>,
    /// Grain radii, in d.
    pub radii: Vec<f32>,
    /// Grain velocities, in sqrt(g d).
    pub velocities: Vec<[f32; 3]>,
    /// Grain spins, in sqrt(g/d).
    pub spins: Vec<[f32; 3]>,
    /// Grain masses, in m.
    pub masses: Vec<f32>,
}

impl Frame {
    pub fn len(&self) -> usize {
        self.positions.len()
    }

    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }

    /// Kinetic energy per grain, translational plus rotational, in m g d (lab frame).
    pub fn kinetic_energy_per_grain(&self) -> f64 {
        if self.is_empty() {
            return 0.0;
        }
        let mut e = 0.0f64;
        for i in 0..self.len() {
            let (m, r) = (self.masses[i] as f64, self.radii[i] as f64);
            let v2: f64 = self.velocities[i].iter().map(|&c| (c as f64).powi(2)).sum();
            let w2: f64 = self.spins[i].iter().map(|&c| (c as f64).powi(2)).sum();
            e += 0.5 * m * v2 + 0.5 * 0.4 * m * r * r * w2;
        }
        e / self.len() as f64
    }
}

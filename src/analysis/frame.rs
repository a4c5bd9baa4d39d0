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
        let (t, r) = self.kinetic_energy_split();
        t + r
    }

    /// Kinetic energy per grain (translational 1/2 m v^2, rotational 1/2 (2/5 m r^2) w^2), in m g d.
    pub fn kinetic_energy_split(&self) -> (f64, f64) {
        if self.is_empty() {
            return (0.0, 0.0);
        }
        let (mut et, mut er) = (0.0f64, 0.0f64);
        for i in 0..self.len() {
            let (m, r) = (self.masses[i] as f64, self.radii[i] as f64);
            let v2: f64 = self.velocities[i].iter().map(|&c| (c as f64).powi(2)).sum();
            let w2: f64 = self.spins[i].iter().map(|&c| (c as f64).powi(2)).sum();
            et += 0.5 * m * v2;
            er += 0.5 * 0.4 * m * r * r * w2;
        }
        (et / self.len() as f64, er / self.len() as f64)
    }
}

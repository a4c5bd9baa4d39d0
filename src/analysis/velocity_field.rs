//! The study's coarse-grained velocity field of the half droplet x >= centre: a grid of step
//! 0.2 d in (x, z); at each node the mean v_x, v_z and |v| of the grains within 2.5 d of it
//! (distance in x and z: the average runs over the y thickness), accumulated over all frames of a
//! time window (the study: two periods). Lab-frame velocities, in sqrt(g d); x relative to the
//! droplet's centre.

use serde::{Deserialize, Serialize};

/// Grid step, in d (study: 0.2).
pub const GRID_STEP: f64 = 0.2;
/// Coarse-graining radius, in d (study: 2.5).
pub const RADIUS: f64 = 2.5;

/// Accumulating field over a window of frames.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct VelocityField {
    /// Centre of the window, in t/T.
    pub t_over_period: f64,
    pub step: f64,
    pub radius: f64,
    /// Nodes: x = i step (from the centre), z = z0 + k step.
    pub nx: usize,
    pub nz: usize,
    pub z0: f64,
    sum_vx: Vec<f64>,
    sum_vz: Vec<f64>,
    sum_speed: Vec<f64>,
    count: Vec<u32>,
    /// Frames added.
    pub frames: usize,
    /// Sum over the frames of the droplet's centre-of-mass v_x (all grains, both halves).
    #[serde(default)]
    sum_drift_vx: f64,
    /// Once the window is over ([`VelocityField::finish`]): each node's means, and the sums
    /// above emptied: 16 bytes a node in a checkpoint or relay against 28 (its means as f32,
    /// which round them by about 1e-7 relative; the empty nodes' zeros compress). Not in the
    /// field's own serialized form, which stays that of the fields written before they were
    /// finished (bincode reads fields by position): a checkpoint carries the means after the
    /// rest of the analysis ([`VelocityField::finished_means`], [`VelocityField::restore_means`]).
    #[serde(skip)]
    means: Option<NodeMeans>,
}

/// Per node (index i nz + k) the mean v_x, v_z and |v| of a finished field; 0 where no grain
/// came.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct NodeMeans {
    vx: Vec<f32>,
    vz: Vec<f32>,
    speed: Vec<f32>,
}

/// One node's means; None where no grain came within the radius.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq)]
pub struct Node {
    pub x: f64,
    pub z: f64,
    pub vx: f64,
    pub vz: f64,
    pub speed: f64,
    pub samples: u32,
}

impl VelocityField {
    /// A grid covering x in [0, x_extent] and z in [z0, z0 + z_extent].
    pub fn new(t_over_period: f64, x_extent: f64, z0: f64, z_extent: f64) -> VelocityField {
        let nx = (x_extent / GRID_STEP).ceil() as usize + 1;
        let nz = (z_extent / GRID_STEP).ceil() as usize + 1;
        VelocityField {
            t_over_period,
            step: GRID_STEP,
            radius: RADIUS,
            nx,
            nz,
            z0,
            sum_vx: vec![0.0; nx * nz],
            sum_vz: vec![0.0; nx * nz],
            sum_speed: vec![0.0; nx * nz],
            count: vec![0; nx * nz],
            frames: 0,
            sum_drift_vx: 0.0,
            means: None,
        }
    }

    /// Ends the window: the sums become per-node means (f32) and are dropped. No frame is added
    /// after (`add` of a finished field is refused by a panic: a bug, not input).
    pub fn finish(&mut self) {
        if self.means.is_some() {
            return;
        }
        let mean = |sums: &[f64]| -> Vec<f32> {
            sums.iter()
                .zip(&self.count)
                .map(|(&s, &c)| if c > 0 { (s / c as f64) as f32 } else { 0.0 })
                .collect()
        };
        self.means = Some(NodeMeans {
            vx: mean(&self.sum_vx),
            vz: mean(&self.sum_vz),
            speed: mean(&self.sum_speed),
        });
        self.sum_vx = Vec::new();
        self.sum_vz = Vec::new();
        self.sum_speed = Vec::new();
    }

    /// Whether [`VelocityField::finish`] has ended the window.
    pub fn is_finished(&self) -> bool {
        self.means.is_some()
    }

    /// The means of a finished field, for a checkpoint (None while the window is open).
    pub fn finished_means(&self) -> Option<&NodeMeans> {
        self.means.as_ref()
    }

    /// A finished field again from a checkpoint: its state (the sums emptied) and its means;
    /// [`VelocityField::check`] then holds them to the grid.
    pub fn restore_means(&mut self, means: NodeMeans) {
        self.means = Some(means);
    }

    /// Whether a field read from a checkpoint is whole: what it holds per node (its means once
    /// finished, else its sums) and its counts cover its grid (a finished field read without its
    /// means, or means of another grid, do not).
    pub fn check(&self) -> Result<(), String> {
        let n = self.nx * self.nz;
        let held = match &self.means {
            Some(m) => [m.vx.len(), m.vz.len(), m.speed.len()],
            None => [self.sum_vx.len(), self.sum_vz.len(), self.sum_speed.len()],
        };
        if held.iter().chain([&self.count.len()]).all(|&l| l == n) {
            return Ok(());
        }
        let what = if self.means.is_some() {
            "means"
        } else {
            "sums"
        };
        Err(format!(
            "the {} T velocity field holds {} nodes' {what}, its grid {n}",
            self.t_over_period, held[0]
        ))
    }

    /// Node n's mean (v_x, v_z, |v|); its sample count is c > 0.
    fn means_at(&self, n: usize, c: u32) -> (f64, f64, f64) {
        match &self.means {
            Some(m) => (m.vx[n] as f64, m.vz[n] as f64, m.speed[n] as f64),
            None => {
                let c = c as f64;
                (
                    self.sum_vx[n] / c,
                    self.sum_vz[n] / c,
                    self.sum_speed[n] / c,
                )
            }
        }
    }

    /// Adds the grains of one frame; `centre` the droplet's centre in x, `drift_vx` the
    /// droplet's centre-of-mass v_x in this frame ([`centre_of_mass_vx`]).
    pub fn add(
        &mut self,
        positions: &[[f32; 3]],
        velocities: &[[f32; 3]],
        centre: f64,
        drift_vx: f64,
    ) {
        assert!(
            self.means.is_none(),
            "a frame added to a finished velocity field"
        );
        self.sum_drift_vx += drift_vx;
        let (h, r2) = (self.step, self.radius * self.radius);
        let reach = (self.radius / h).ceil() as i64;
        for (p, v) in positions.iter().zip(velocities) {
            let x = p[0] as f64 - centre;
            let z = p[2] as f64 - self.z0;
            if x < 0.0 {
                continue;
            }
            let (vx, vz) = (v[0] as f64, v[2] as f64);
            let speed = (v.iter().map(|&c| (c as f64).powi(2)).sum::<f64>()).sqrt();
            let (ic, kc) = ((x / h).round() as i64, (z / h).round() as i64);
            for i in (ic - reach).max(0)..=(ic + reach).min(self.nx as i64 - 1) {
                let dx = i as f64 * h - x;
                for k in (kc - reach).max(0)..=(kc + reach).min(self.nz as i64 - 1) {
                    let dz = k as f64 * h - z;
                    if dx * dx + dz * dz <= r2 {
                        let n = i as usize * self.nz + k as usize;
                        self.sum_vx[n] += vx;
                        self.sum_vz[n] += vz;
                        self.sum_speed[n] += speed;
                        self.count[n] += 1;
                    }
                }
            }
        }
        self.frames += 1;
    }

    /// Node (i, k): x = i step, z = z0 + k step.
    pub fn node(&self, i: usize, k: usize) -> Option<Node> {
        let n = i * self.nz + k;
        let c = self.count[n];
        (c > 0).then(|| {
            let (vx, vz, speed) = self.means_at(n, c);
            Node {
                x: i as f64 * self.step,
                z: self.z0 + k as f64 * self.step,
                vx,
                vz,
                speed,
                samples: c,
            }
        })
    }

    /// Every node with data.
    pub fn nodes(&self) -> Vec<Node> {
        (0..self.nx)
            .flat_map(|i| (0..self.nz).filter_map(move |k| self.node(i, k)))
            .collect()
    }

    /// The droplet's mean centre-of-mass v_x over the window, in sqrt(g d): its drift as a whole
    /// (a heap a little asymmetric moves off; over whole periods the plate's oscillation
    /// cancels). The lab-frame field carries it in every node's v_x; the spreading flow is
    /// v_x minus it. 0 with no frame.
    pub fn drift_vx(&self) -> f64 {
        if self.frames == 0 {
            0.0
        } else {
            self.sum_drift_vx / self.frames as f64
        }
    }

    /// Index of the column nearest x (from the centre).
    fn column(&self, x: f64) -> usize {
        ((x / self.step).round().max(0.0) as usize).min(self.nx - 1)
    }

    /// The vertical profile at the column nearest x (from the centre): nodes from bottom to top.
    pub fn vertical_profile(&self, x: f64) -> Vec<Node> {
        let i = self.column(x);
        (0..self.nz).filter_map(|k| self.node(i, k)).collect()
    }

    /// Depth-averaged (v_x, v_z) of the column nearest x, in sqrt(g d): the node sums over the
    /// whole column divided by its samples, so each node weighs by the grains that reached it
    /// (the dense bulk more than the surface's last node). The single numbers set beside the
    /// study's "bulk flow through the whole depth, v_x ~ 0.1, v_z ~ -0.02 at 30 T". None for a
    /// column no grain reached.
    pub fn column_mean(&self, x: f64) -> Option<(f64, f64)> {
        let i = self.column(x);
        let cells = i * self.nz..(i + 1) * self.nz;
        let c: u64 = self.count[cells.clone()].iter().map(|&c| c as u64).sum();
        (c > 0).then(|| {
            let (vx, vz): (f64, f64) = match &self.means {
                None => (
                    self.sum_vx[cells.clone()].iter().sum(),
                    self.sum_vz[cells].iter().sum(),
                ),
                // The sums again from the means: sample-weighted as before the window ended.
                Some(m) => cells.fold((0.0, 0.0), |(x, z), n| {
                    let cn = self.count[n] as f64;
                    (x + m.vx[n] as f64 * cn, z + m.vz[n] as f64 * cn)
                }),
            };
            (vx / c as f64, vz / c as f64)
        })
    }
}

/// The centre-of-mass v_x of the grains, sum m v_x / sum m, in sqrt(g d) (0 for none).
pub fn centre_of_mass_vx(velocities: &[[f32; 3]], masses: &[f32]) -> f64 {
    let (mut p, mut m) = (0.0, 0.0);
    for (v, &mi) in velocities.iter().zip(masses) {
        p += mi as f64 * v[0] as f64;
        m += mi as f64;
    }
    if m > 0.0 {
        p / m
    } else {
        0.0
    }
}

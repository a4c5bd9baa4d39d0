//! A simulation's grains as a heap file (the prepared heap, and the benches' settled heaps).

use crate::pipeline::simulation::Simulation;
use crate::scenario::Scenario;

impl Simulation {
    /// The grains as they are now (lab frame), as a heap file for scenario `s`: its name,
    /// preparation hash, box, plate and bumps, with `protocol` and `report` as given.
    pub fn heap_file(
        &self,
        s: &Scenario,
        protocol: String,
        report: serde_json::Value,
    ) -> crate::io::heap_file::HeapFile {
        use crate::io::heap_file::{self, HeapFile};
        let f = self.frame();
        let grains = (0..f.len())
            .map(|i| {
                let (p, v, w) = (f.positions[i], f.velocities[i], f.spins[i]);
                [
                    p[0], p[1], p[2], f.radii[i], v[0], v[1], v[2], w[0], w[1], w[2],
                ]
            })
            .collect();
        HeapFile {
            format: heap_file::FORMAT.to_string(),
            version: heap_file::VERSION,
            name: s.name.clone(),
            preparation_hash: heap_file::preparation_hash(s),
            protocol,
            scenario_ron: s.to_ron(),
            domain: s.domain.clone(),
            plate: s.plate.clone(),
            bumps: self
                .scene
                .bumps
                .iter()
                .map(|b| [b.centre[0], b.centre[1], b.centre[2], b.radius])
                .collect(),
            grains,
            report,
        }
    }
}

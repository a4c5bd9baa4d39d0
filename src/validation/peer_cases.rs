//! The peer tier's cases: a heap both codes start from, driven at a Gamma from two or more starts
//! (seed 1: the heap as it is; seed k > 1: every grain's velocity kicked by up to `NOISE` sqrt(g d),
//! drawn from seed k),
//! and the peer's reference series for each, made by running LAMMPS (`make_reference`) on the
//! same start. The heaps ([`HEAPS`]): the peer's own settled heap (`quarter`, 11,958 grains, 20
//! periods at Gamma 0.62, 1.10, 2.47: the first regime) and the quick tier's settled heap
//! (`small`, 1,500 grains, 32 periods at Gamma 1.10: both regimes, so m and n are compared).

use crate::analysis::centre_rule;
use crate::io::lammps_data;
use crate::io::lammps_run::{copy_inputs, read_dump, run_input, PEER_DT};
use crate::pipeline::start::velocity_kicks;
use crate::scenario::{self, Derived, Scenario, Start};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// One heap of the tier: its scenarios are `validation/peer/<name>_gamma_<G>.ron`, its peer
/// references `validation/peer/<name>/gamma<G>-s<seed>-HW.csv.gz`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Heap {
    pub name: &'static str,
    /// The Gamma it is driven at (a = 1 d), each with its number of starts (seeds 1 to K).
    pub gammas: &'static [(&'static str, u64)],
    /// Periods compared (and driven by the peer).
    pub periods: usize,
    /// Whether the periods reach the second regime (t0 + 16 T), so that m and n are checked.
    pub exponents: bool,
}

/// The tier's heaps.
pub const HEAPS: [Heap; 2] = [
    Heap {
        name: "quarter",
        // Gamma 1.10 has a third start: its two-seed gains left the model error at the bar.
        gammas: &[("0.62", 2), ("1.10", 3), ("2.47", 2)],
        periods: 20,
        exponents: false,
    },
    Heap {
        name: "small",
        gammas: &[("1.10", 2)],
        periods: 32,
        exponents: true,
    },
];
/// The later starts' `velocity_noise`, in sqrt(g d) (the noise floor of the settings bench).
pub const NOISE: f64 = 1e-4;
/// Steps between the peer's frames: 0.5 time units, as its own reference run.
pub const PEER_FRAME_STEPS: u64 = 5000;

/// One run of the tier: a heap, a Gamma and a start.
#[derive(Debug, Clone, PartialEq)]
pub struct Case {
    pub heap: Heap,
    pub gamma: &'static str,
    pub seed: u64,
}

impl Case {
    /// Every case, Gamma by Gamma.
    pub fn all() -> Vec<Case> {
        HEAPS
            .iter()
            .flat_map(|h| {
                h.gammas.iter().flat_map(move |&(gamma, seeds)| {
                    (1..=seeds).map(move |seed| Case {
                        heap: *h,
                        gamma,
                        seed,
                    })
                })
            })
            .collect()
    }

    /// The heap and Gamma, `gamma<G>` on the peer's heap and `small-gamma<G>` on the small
    /// one: the cases compared together, and the stem of their figures.
    pub fn group(&self) -> String {
        match self.heap.name {
            "quarter" => format!("gamma{}", self.gamma),
            h => format!("{h}-gamma{}", self.gamma),
        }
    }

    /// `<group>-s<seed>`, the name `--only` selects.
    pub fn label(&self) -> String {
        format!("{}-s{}", self.group(), self.seed)
    }

    pub fn scenario_path(&self, root: &Path) -> PathBuf {
        root.join(format!("peer/{}_gamma_{}.ron", self.heap.name, self.gamma))
    }

    /// Where `make_reference` writes the peer's H and W of this case (gzipped CSV: t, t_over_T,
    /// H, W).
    pub fn made_reference(&self, root: &Path) -> PathBuf {
        root.join(format!(
            "peer/{}/gamma{}-s{}-HW.csv.gz",
            self.heap.name, self.gamma, self.seed
        ))
    }

    /// Where `make_reference` writes the peer's centre profiles of this case (gzipped CSV: t, x,
    /// z, one row per bin and frame, as the peer's own `gamma1.10-profiles.csv.gz`), from which
    /// other width rules can be taken (`scripts/front-rule.py`).
    pub fn made_profiles(&self, root: &Path) -> PathBuf {
        root.join(format!(
            "peer/{}/gamma{}-s{}-profiles.csv.gz",
            self.heap.name, self.gamma, self.seed
        ))
    }

    /// The peer's H and W of this case: the one `make_reference` made, or for Gamma 1.10 seed 1
    /// (the heap as settled, w = 1.05: the run the peer made itself with the heap) the peer's
    /// own `gamma1.10-HW.csv` until the project's command has made it again.
    pub fn reference(&self, root: &Path) -> PathBuf {
        let made = self.made_reference(root);
        let own = root.join("peer/quarter/gamma1.10-HW.csv");
        let first = self.heap.name == "quarter" && self.gamma == "1.10" && self.seed == 1;
        if !made.exists() && first && own.exists() {
            own
        } else {
            made
        }
    }

    /// The case's scenario (seed k > 1: `seed` k, `velocity_noise` NOISE, `_s<k>` on the name)
    /// and its text.
    pub fn scenario(&self, root: &Path) -> Result<(Scenario, String), String> {
        let path = self.scenario_path(root);
        let (mut s, text) = scenario::load_file(&path).map_err(|e| e.to_string())?;
        if self.seed != 1 {
            s.seed = self.seed;
            s.velocity_noise = NOISE;
            s.name = format!("{}_s{}", s.name, self.seed);
        }
        Ok((s, text))
    }
}

/// Runs the peer (LAMMPS `in.vibrate` from `inputs`, unchanged) on the case's start in `work`
/// and writes its H and W by the centre rule, every 0.5 time units, to `case.reference(root)`
/// and its centre profiles to `case.made_profiles(root)` (both gzipped); the dumps are removed
/// afterwards. Returns LAMMPS' loop time in s.
pub fn make_reference(
    case: &Case,
    root: &Path,
    inputs: &Path,
    work: &Path,
    ranks: usize,
) -> Result<f64, String> {
    let (s, _) = case.scenario(root)?;
    let Start::LammpsData(file) = &s.start else {
        return Err(format!(
            "{}: the peer tier starts from a LAMMPS data file (start: LammpsData(...))",
            case.scenario_path(root).display()
        ));
    };
    let mut data = lammps_data::read(Path::new(file)).map_err(|e| e.to_string())?;
    let grains = data.atoms.iter().filter(|a| a.kind == 1).count();
    if s.velocity_noise > 0.0 {
        let kicks = velocity_kicks(grains, s.velocity_noise, s.seed);
        for (a, k) in data.atoms.iter_mut().filter(|a| a.kind == 1).zip(kicks) {
            for (v, dv) in a.velocity.iter_mut().zip(k) {
                *v += dv;
            }
        }
        data.has_velocities = true;
    }
    let plate: Vec<f64> = data
        .atoms
        .iter()
        .filter(|a| a.kind == 2)
        .map(|a| a.position[2])
        .collect();
    let z0 = plate.iter().sum::<f64>() / plate.len().max(1) as f64;
    let _ = std::fs::remove_dir_all(work);
    std::fs::create_dir_all(work).map_err(|e| format!("{}: {e}", work.display()))?;
    std::fs::write(work.join("start.data"), data.to_text())
        .map_err(|e| format!("{}: {e}", work.display()))?;
    copy_inputs(inputs, work, &["in.vibrate", "in.common", "params.in"])?;
    let der = Derived::of(&s);
    let frames =
        (case.heap.periods as f64 * der.period / PEER_DT / PEER_FRAME_STEPS as f64).ceil() as u64;
    let nrun = frames * PEER_FRAME_STEPS;
    let loop_s = run_input(
        work,
        "in.vibrate",
        &[
            ("data", "start.data".into()),
            ("a", format!("{}", s.drive.amplitude)),
            ("w", format!("{}", der.omega)),
            ("nrun", nrun.to_string()),
            ("ndump", PEER_FRAME_STEPS.to_string()),
            ("dprefix", "dump.vib".into()),
            ("nthermo", (10 * PEER_FRAME_STEPS).to_string()),
        ],
        ranks,
        nrun,
    )?;
    let mut csv = String::from("t,t_over_T,H,W\n");
    let mut profiles = String::from("t,x,z\n");
    for k in 0..frames {
        let step = k * PEER_FRAME_STEPS;
        let dump = work.join(format!("dump.vib.{step}"));
        let rows = read_dump(&dump, 4)?;
        let Some((_, atoms)) = rows.first() else {
            return Err(format!("{}: no frame", dump.display()));
        };
        let pos: Vec<[f32; 3]> = atoms
            .iter()
            .map(|a| [a[2] as f32, 0.0, a[3] as f32])
            .collect();
        let bins = centre_rule::profile(&pos, z0, s.grains.diameter_max);
        let (h, w) = centre_rule::height_width(&bins).unwrap_or((0.0, 0.0));
        let t = step as f64 * PEER_DT;
        let _ = writeln!(csv, "{t:.3},{:.4},{h:.4},{w:.4}", t / der.period);
        for (x, z) in &bins {
            let _ = writeln!(profiles, "{t:.3},{x:.4},{z:.4}");
        }
        let _ = std::fs::remove_file(&dump);
    }
    write_gz(&case.made_profiles(root), &profiles)?;
    let out = case.made_reference(root);
    write_gz(&out, &csv)?;
    Ok(loop_s)
}

/// Writes `text` gzipped to `path` (through a temporary file beside it).
fn write_gz(path: &Path, text: &str) -> Result<(), String> {
    use std::io::Write as _;
    let tmp = path.with_extension("gz.tmp");
    let f = std::fs::File::create(&tmp).map_err(|e| format!("{}: {e}", tmp.display()))?;
    let mut gz = flate2::write::GzEncoder::new(f, flate2::Compression::best());
    gz.write_all(text.as_bytes())
        .and_then(|_| gz.finish().map(|_| ()))
        .map_err(|e| format!("{}: {e}", tmp.display()))?;
    std::fs::rename(&tmp, path).map_err(|e| format!("{}: {e}", path.display()))
}

//! Range checks on a parsed scenario: every refusal names the field and the allowed range.

use super::{ContactLaw, Derived, Heap, Plate, Scenario};

/// One refused value.
#[derive(Debug)]
pub(crate) struct Invalid {
    pub field: String,
    pub message: String,
}

fn bad(field: &str, message: String) -> Result<(), Invalid> {
    Err(Invalid {
        field: field.to_string(),
        message,
    })
}

/// `lo < v` (open) or `lo <= v` (closed), and `v <= hi`, with a message giving the range.
fn range(field: &str, v: f64, lo: f64, lo_open: bool, hi: f64) -> Result<(), Invalid> {
    let ok = v.is_finite() && if lo_open { v > lo } else { v >= lo } && v <= hi;
    if ok {
        return Ok(());
    }
    let l = if lo_open { "(" } else { "[" };
    let h = if hi.is_infinite() {
        "inf)".to_string()
    } else {
        format!("{hi}]")
    };
    bad(
        field,
        format!("value {v} is out of range; allowed: {l}{lo}, {h}"),
    )
}

fn law(prefix: &str, c: &ContactLaw) -> Result<(), Invalid> {
    range(&format!("{prefix}.e_n"), c.e_n, 0.0, false, 1.0)?;
    range(&format!("{prefix}.e_t"), c.e_t, 0.0, false, 1.0)?;
    range(&format!("{prefix}.mu_p"), c.mu_p, 0.0, false, 10.0)
}

pub(crate) fn validate(s: &Scenario) -> Result<(), Invalid> {
    const INF: f64 = f64::INFINITY;
    if s.name.is_empty()
        || !s
            .name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_.".contains(c))
    {
        bad(
            "name",
            format!(
                "value {:?} is not a usable file name; allowed: letters, digits, - _ .",
                s.name
            ),
        )?;
    }
    let g = &s.grains;
    range("grains.diameter_min", g.diameter_min, 0.0, true, 10.0)?;
    range(
        "grains.diameter_max",
        g.diameter_max,
        g.diameter_min,
        false,
        10.0,
    )?;
    range("grains.density", g.density, 0.0, true, INF)?;
    range("box.lx", s.domain.lx, 0.0, true, 1e5)?;
    range("box.ly", s.domain.ly, 2.5 * g.diameter_max, false, 1e4)?;
    range("box.lz", s.domain.lz, 0.0, true, 1e5)?;
    if let Some(xw) = s.domain.x_walls {
        // The grains between the walls must stay inside the box while the walls move.
        range(
            "box.x_walls",
            xw,
            g.diameter_max,
            false,
            (s.domain.lx / 2.0 - s.drive.amplitude.abs() - g.diameter_max).max(g.diameter_max),
        )?;
    }
    match &g.heap {
        Heap::Count(n) => {
            if *n == 0 || *n > 5_000_000 {
                bad(
                    "grains.heap.Count",
                    format!("value {n} is out of range; allowed: [1, 5000000]"),
                )?;
            }
        }
        Heap::Trapezoid {
            base_width,
            top_width,
            height,
        } => {
            range("grains.heap.base_width", *base_width, 0.0, true, INF)?;
            range("grains.heap.top_width", *top_width, 0.0, false, *base_width)?;
            range("grains.heap.height", *height, 0.0, true, INF)?;
        }
    }
    if let Plate::Bumpy { lambda } = s.plate {
        range("plate.lambda", lambda, 0.05, false, 2.0)?;
    }
    let d = &s.drive;
    range("drive.amplitude", d.amplitude, 0.0, false, 100.0)?;
    match (d.gamma, d.omega) {
        (Some(gm), None) => range("drive.gamma", gm, 0.0, true, 100.0)?,
        (None, Some(w)) => range("drive.omega", w, 0.0, true, 100.0)?,
        (Some(_), Some(_)) => bad(
            "drive.omega",
            "give either drive.gamma or drive.omega, not both".into(),
        )?,
        (None, None) => bad(
            "drive",
            "give one of drive.gamma (Gamma = a w^2 / g) or drive.omega (w)".into(),
        )?,
    }
    law("contacts.grain_grain", &s.contacts.grain_grain)?;
    law("contacts.grain_plate", &s.contacts.grain_plate)?;
    let r = &s.contacts.rolling;
    range(
        "contacts.rolling.grain_grain",
        r.grain_grain,
        0.0,
        false,
        1.0,
    )?;
    range(
        "contacts.rolling.grain_plate",
        r.grain_plate,
        0.0,
        false,
        1.0,
    )?;
    let v = &s.solver;
    range("solver.dt", v.dt, 0.0, true, 0.05)?;
    if v.substeps == 0 || v.substeps > 64 {
        bad(
            "solver.substeps",
            format!("value {} is out of range; allowed: [1, 64]", v.substeps),
        )?;
    }
    if v.stabilization_iterations > 8 {
        bad(
            "solver.stabilization_iterations",
            format!(
                "value {} is out of range; allowed: [0, 8]",
                v.stabilization_iterations
            ),
        )?;
    }
    if v.pgs_iterations == 0 || v.pgs_iterations > 16 {
        bad(
            "solver.pgs_iterations",
            format!(
                "value {} is out of range; allowed: [1, 16]",
                v.pgs_iterations
            ),
        )?;
    }
    range(
        "solver.contact_stiffness",
        v.contact_stiffness,
        0.0,
        true,
        100.0,
    )?;
    range(
        "solver.contact_damping",
        v.contact_damping,
        0.0,
        true,
        100.0,
    )?;
    range("solver.allowed_overlap", v.allowed_overlap, 0.0, false, 0.1)?;
    range("solver.soft_ccd", v.soft_ccd, 0.0, false, 1.0)?;
    range("solver.impact_speed", v.impact_speed, 0.0, false, 10.0)?;
    range(
        "solver.plate_impact_speed",
        v.plate_impact_speed,
        0.0,
        false,
        10.0,
    )?;
    range(
        "solver.prediction_distance",
        v.prediction_distance,
        0.0,
        true,
        0.5,
    )?;
    range("settle.ke_threshold", s.settle.ke_threshold, 0.0, true, INF)?;
    range("settle.max_time", s.settle.max_time, 0.0, false, 1e6)?;
    range(
        "settle.packing_fraction",
        s.settle.packing_fraction,
        0.3,
        false,
        0.74,
    )?;
    range("duration_periods", s.duration_periods, 0.0, true, 1e5)?;
    range("velocity_noise", s.velocity_noise, 0.0, false, 1.0)?;
    if s.velocity_noise > 0.0 && s.start == crate::scenario::Start::Generated {
        bad(
            "velocity_noise",
            format!(
                "value {} needs a start that is not settled again (Prepared, HeapFile or LammpsData); start Generated settles the kicks away",
                s.velocity_noise
            ),
        )?;
    }
    if s.output.frame_every_eighths == 0 {
        bad(
            "output.frame_every_eighths",
            "value 0 is out of range; allowed: [1, inf)".into(),
        )?;
    }
    if s.output.grains_every_frames == 0 {
        bad(
            "output.grains_every_frames",
            "value 0 is out of range; allowed: [1, inf)".into(),
        )?;
    }
    if s.output.scene_every_frames == 0 {
        bad(
            "output.scene_every_frames",
            "value 0 is out of range; allowed: [1, inf)".into(),
        )?;
    }
    let a = &s.analysis;
    range("analysis.t0_periods", a.t0_periods, 0.0, false, 1e5)?;
    range("analysis.break_periods", a.break_periods, 0.0, true, 1e5)?;
    range(
        "analysis.min_periods",
        a.min_periods,
        0.0,
        true,
        a.break_periods,
    )?;
    range("analysis.window_periods", a.window_periods, 0.0, true, 1e5)?;
    range("analysis.body_height", a.body_height, 0.0, true, 1e3)?;
    for (i, &x) in a.velocity_profiles_at.iter().enumerate() {
        range(
            &format!("analysis.velocity_profiles_at[{i}]"),
            x,
            0.0,
            false,
            2.0,
        )?;
    }
    for (i, &t) in a.velocity_at_periods.iter().enumerate() {
        range(
            &format!("analysis.velocity_at_periods[{i}]"),
            t,
            0.0,
            false,
            1e5,
        )?;
    }
    super::preparation::validate(&s.preparation, g.diameter_max)
        .map_err(|(field, message)| Invalid { field, message })?;
    if s.start == super::Start::Prepared {
        pour_fits_the_box(s)?;
    }
    if s.output.flush_every_samples == 0 {
        bad(
            "output.flush_every_samples",
            "value 0 is out of range; allowed: [1, inf)".into(),
        )?;
    }
    if let Some(p) = s.output.checkpoint_every_periods {
        if !(p.is_finite() && p > 0.0) {
            bad(
                "output.checkpoint_every_periods",
                format!("value {p} is out of range; allowed: (0, inf) periods"),
            )?;
        }
    }
    // Geometry that only the derived values can judge.
    let der = Derived::of(s);
    let (field, base) = match g.heap {
        Heap::Count(_) => ("grains.heap.Count", der.heap_base_width),
        Heap::Trapezoid { .. } => ("grains.heap.base_width", der.heap_base_width),
    };
    let room = s.domain.lx - 2.0 * d.amplitude - 4.0 * g.diameter_max;
    if base > room {
        bad(
            field,
            format!(
                "the heap is {base:.1} d wide at the base, wider than the box allows: box.lx = {} leaves {room:.1} d \
                 (lx - 2 a - 4 d_max); allowed: base width <= {room:.1}",
                s.domain.lx
            ),
        )?;
    }
    let top = der.heap_lattice_height + der.plate_top + g.diameter_max;
    // (only the generated start builds that lattice)
    if top > s.domain.lz && s.start == super::Start::Generated {
        bad(
            field,
            format!(
                "the generated heap reaches z = {top:.1} d before settling, above box.lz = {}; allowed: <= box.lz",
                s.domain.lz
            ),
        )?;
    }
    if let Some(dt) = s.settle.dt {
        range("settle.dt", dt, 0.0, true, 0.05)?;
    }
    if let Some((field, m)) = super::dt_limit::DtLimit::from_derived(s, &der).refusal(s) {
        bad(field, m)?;
    }
    Ok(())
}

/// The preparation's pouring lattice must fit under `box.lz` (the watchdog stops any grain
/// above it): `prepare` and `start: Prepared` check this before anything runs.
pub(crate) fn pour_fits_the_box(s: &Scenario) -> Result<(), Invalid> {
    let n = match s.grains.heap {
        Heap::Count(n) => n as usize,
        Heap::Trapezoid { .. } => super::derived::lattice_sites(s, &Derived::of(s), 1.0).len(),
    };
    let top = super::preparation::pour_top_estimate(s, n);
    let need = (top + 2.0 * s.grains.diameter_max).ceil();
    if s.domain.lz < need {
        bad(
            "box.lz",
            format!(
                "value {} is below the preparation's pouring lattice (its top layer at about \
                 z = {top:.0} d for {n} grains); allowed: [{need}, inf)",
                s.domain.lz
            ),
        )?;
    }
    Ok(())
}

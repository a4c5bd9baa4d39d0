//! Hard cases, small and fast (the documented sizes: `grainspread stability`,
//! validation/stability/stability.md). Overlap bound: OVERLAP_BOUND = 0.05 d.

use grainspread::scenario::Plate;
use grainspread::validation::stability::*;

#[test]
fn shaking_hard_at_gamma_6_32_keeps_grains_above_the_plate_and_energy_bounded() {
    for plate in [Plate::Bumpy { lambda: 0.25 }, Plate::Smooth] {
        let r = shake(&shake_hard(plate.clone(), 200, 3.0));
        assert!(r.error.is_none(), "{plate:?}: {}", r.error.unwrap());
        assert!(r.periods_done >= 3.0 - 1e-9);
        for o in [r.settle_overlap, r.drive_overlap] {
            assert!(o.grain_grain.overlap < OVERLAP_BOUND, "{plate:?}: {o:?}");
            assert!(o.grain_plate.overlap < OVERLAP_BOUND, "{plate:?}: {o:?}");
        }
        // Bounded: no sample above the energy of a grain moving with the plate, and the last
        // period below 2 x the first.
        let (first, last) = (r.ke_per_period[0], *r.ke_per_period.last().unwrap());
        assert!(r.ke_max < r.ke_plate, "{plate:?}: {r:?}");
        assert!(
            last < 2.0 * first,
            "{plate:?}: KE per period {:?}",
            r.ke_per_period
        );
    }
}

#[test]
fn grains_wedged_between_tiny_bumps_neither_jitter_nor_sink() {
    for lambda in [0.25, 0.1] {
        let r = wedged(lambda, 30.0, 10.0);
        assert!(r.error.is_none(), "lambda {lambda}: {:?}", r.error);
        assert!(r.jitter < JITTER_BOUND, "lambda {lambda}: {r:?}");
        assert!(r.sink < SINK_BOUND, "lambda {lambda}: {r:?}");
        assert!(r.overlap.grain_plate.overlap < OVERLAP_BOUND, "{r:?}");
    }
}

#[test]
fn a_60_d_column_settles_with_bounded_overlap_and_decaying_energy() {
    let (mut s, walls) = column(2.4, 3.0, 60.0);
    // The derived limit for a 60 d drop (about 0.009): dt 0.01 is refused for this scenario.
    s.solver.dt = grainspread::scenario::dt_limit::DtLimit::of(&s).dt;
    assert!(s.solver.dt < 0.01, "{}", s.solver.dt);
    let r = pile(&s, Some(walls), 3.0);
    assert!(r.error.is_none(), "{:?}", r.error);
    assert!(r.n_grains > 300, "{}", r.n_grains);
    for o in [r.settle_overlap, r.rest_overlap] {
        assert!(o.grain_grain.overlap < OVERLAP_BOUND, "{o:?}");
        assert!(o.grain_plate.overlap < OVERLAP_BOUND, "{o:?}");
    }
    let peak = r.ke.iter().map(|k| k.1).fold(0.0, f64::max);
    let end = r.ke.last().unwrap().1;
    assert!(end < 1e-3 * peak, "KE {peak} -> {end}");
    assert!(r.ke_rest < 1e-3, "{}", r.ke_rest);
    assert!((r.top_after - r.top_before).abs() < 0.05, "{r:?}");
}

#[test]
fn a_grain_thrown_at_20_onto_the_plate_rebounds_with_e_n_and_onto_a_heap_does_not_tunnel() {
    for target in [Target::Smooth, Target::Bump] {
        let r = impact(target, 20.0, 0.01, false);
        assert!(r.error.is_none(), "{target:?}: {:?}", r.error);
        assert!(
            (r.restitution - 0.8).abs() < 0.008,
            "{target:?}: e = {}",
            r.restitution
        );
        // One step of travel at most (v dt / 2 = 0.1 d), then pushed out.
        assert!(
            r.overlap.grain_plate.overlap <= 0.1 + 1e-3,
            "{target:?}: {r:?}"
        );
    }
    let off = impact(Target::Heap(150), 20.0, 0.01, false);
    let on = impact(Target::Heap(150), 20.0, 0.01, true);
    for r in [&off, &on] {
        assert!(r.error.is_none(), "{:?}", r.error);
        assert!(r.overlap.grain_grain.overlap < 0.1, "{r:?}");
        assert!(r.energy_ratio < 1.0, "{r:?}");
        assert!(r.penetration < 2.0, "into the heap by {}", r.penetration);
    }
    assert!(
        (off.penetration - on.penetration).abs() < 0.05,
        "{off:?} {on:?}"
    );
}

#[test]
fn a_heap_at_the_time_step_limit_stays_below_the_overlap_bound() {
    let mut s = base("dt-limit", 200);
    s.duration_periods = 1.0;
    s.domain.lx = 200.0;
    s.solver.dt = grainspread::scenario::dt_limit::DtLimit::of(&s).dt;
    let r = shake(&s);
    assert!(r.error.is_none(), "{:?}", r.error);
    for o in [r.settle_overlap, r.drive_overlap] {
        assert!(
            o.grain_grain.overlap.max(o.grain_plate.overlap) < OVERLAP_BOUND,
            "dt {}: {o:?}",
            s.solver.dt
        );
    }
}

/// Slow (45,847 grains, 1,425 s measured on 2 cores): `cargo test --release --test stability --
/// --ignored --nocapture` (prints the kinetic energy as it settles). Also a row of
/// `grainspread stability` (validation/stability/stability.md).
#[test]
#[ignore]
fn a_heap_twice_the_study_height_is_stable_at_rest() {
    use grainspread::validation::stability::{
        pile_logged, twice_study_heap, OVERLAP_BOUND, STUDY_HEIGHT,
    };
    let mut s = twice_study_heap(3.0);
    s.solver.dt = grainspread::scenario::dt_limit::DtLimit::of(&s).dt;
    let t0 = std::time::Instant::now();
    let r = pile_logged(&s, None, 20.0, |phase, t, ke| {
        eprintln!(
            "{phase} t {t:.1} KE/grain {ke:.3e} wall {:.0} s",
            t0.elapsed().as_secs_f64()
        )
    });
    eprintln!(
        "grains {} error {:?} settle {:.1} top {:.3} -> {:.3} half width {:.2} -> {:.2} KE rest {:.2e} overlap settle {:.4}/{:.4} rest {:.4}/{:.4} wall {:.0} s",
        r.n_grains, r.error.as_ref().map(|e| e.to_string()), r.settle_time, r.top_before, r.top_after,
        r.half_width_before, r.half_width_after, r.ke_rest,
        r.settle_overlap.grain_grain.overlap, r.settle_overlap.grain_plate.overlap,
        r.rest_overlap.grain_grain.overlap, r.rest_overlap.grain_plate.overlap, r.wall_s
    );
    assert!(r.error.is_none(), "{:?}", r.error);
    // Twice the study's height after settling, not only as generated: a 58 d heap generated with
    // 25 deg faces slumped to 48.96 d (measured 2026-12-13), hence the 16 deg faces.
    assert!(
        r.top_before >= 2.0 * STUDY_HEIGHT,
        "settled top {:.2} d < twice the study's {STUDY_HEIGHT} d",
        r.top_before
    );
    assert!((r.top_before - r.top_after).abs() < 0.5);
    assert!((r.half_width_before - r.half_width_after).abs() < 0.5);
    assert!(r.ke_rest < s.settle.ke_threshold);
    assert!(r.rest_overlap.grain_grain.overlap <= OVERLAP_BOUND);
    assert!(r.rest_overlap.grain_plate.overlap <= OVERLAP_BOUND);
}

//! The study's profile: on grains placed in a known heap, H and W come out as constructed.

use grainspread::analysis::profile::ProfileGrid;

/// Grains of radius 0.5 (cells 1 d) with their tops at exactly `height(x)` in every y cell of
/// the bins whose centre x has height > 0.
fn heap(grid: &ProfileGrid, height: impl Fn(f64) -> f64) -> (Vec<[f32; 3]>, Vec<f32>) {
    let (mut p, mut r) = (Vec::new(), Vec::new());
    let dy = grid.ly / grid.ny() as f64;
    for i in 0..grid.nx() {
        let x = grid.x_min + (i as f64 + 0.5) * grid.cell();
        let h = height(x);
        if h <= 0.0 {
            continue;
        }
        for j in 0..grid.ny() {
            // a column of grains, the top one with its top at h
            let mut z = h - 0.5;
            while z > 0.0 {
                p.push([x as f32, ((j as f64 + 0.5) * dy) as f32, z as f32]);
                r.push(0.5);
                z -= 1.0;
            }
        }
    }
    (p, r)
}

#[test]
fn triangular_heap_on_smooth_plate_gives_constructed_h_and_w() {
    let grid = ProfileGrid::flat(-50.0, 50.0, 10.0, 0.5, 0.0);
    // 40 bins (x centres -19.5 .. 19.5) of a triangle on a one-grain skirt: tops 1 + 11 (1 - |x| / 20).
    let (p, r) = heap(&grid, |x| {
        if x.abs() < 20.0 {
            1.0 + 11.0 * (1.0 - x.abs() / 20.0)
        } else {
            0.0
        }
    });
    let prof = grid.measure(&p, &r, 0.0);
    assert_eq!(prof.width, 40.0);
    assert!(
        (prof.height - (1.0 + 11.0 * (1.0 - 0.5 / 20.0))).abs() < 1e-5,
        "H = {}",
        prof.height
    );
    assert!(prof.centre.abs() < 1e-9);
}

#[test]
fn solitary_grains_beyond_the_floor_do_not_count() {
    let grid = ProfileGrid::flat(-50.0, 50.0, 10.0, 0.5, 0.0);
    let (mut p, mut r) = heap(&grid, |x| if (x - 5.0).abs() < 10.0 { 6.0 } else { 0.0 });
    // one lone grain 15 d off the right foot, one far left
    p.push([30.5, 5.0, 0.5]);
    r.push(0.5);
    p.push([-40.5, 2.0, 0.5]);
    r.push(0.5);
    let prof = grid.measure(&p, &r, 0.0);
    assert_eq!(prof.width, 20.0);
    assert!((prof.height - 6.0).abs() < 1e-5);
    assert!((prof.centre - 5.0).abs() < 1e-9);
}

/// Bumps of radius 0.5 (tops at 0.5) in every cell of 100 x 10 d, and a block 30 d wide with its
/// tops at 8.5 on them.
fn block_on_unit_bumps() -> (ProfileGrid, Vec<[f32; 3]>, Vec<f32>) {
    let bumps: Vec<([f64; 3], f64)> = (0..100)
        .flat_map(|i| (0..10).map(move |j| ([-49.5 + i as f64, 0.5 + j as f64, 0.0], 0.5)))
        .collect();
    let grid = ProfileGrid::with_bumps(-50.0, 50.0, 10.0, 0.5, &bumps);
    let (p, r) = heap(&grid, |x| if x.abs() < 15.0 { 8.5 } else { 0.0 });
    (grid, p, r)
}

#[test]
fn bumpy_floor_is_subtracted_and_thin_layers_are_floor() {
    // bumps of top 0.5 in every cell: the floor is 0.5, and a bin only 10 % above it is floor.
    let (grid, mut p, mut r) = block_on_unit_bumps();
    // a skirt of grains whose tops are at 0.55 (within 1.2 x 0.5): still floor
    for k in 0..10 {
        p.push([16.5, k as f32 + 0.5, 0.05]);
        r.push(0.5);
    }
    let prof = grid.measure(&p, &r, 0.0);
    assert_eq!(prof.width, 30.0);
    assert!((prof.height - 8.0).abs() < 1e-5, "H = {}", prof.height);
}

#[test]
fn empty_plate_has_no_droplet() {
    let grid = ProfileGrid::flat(-10.0, 10.0, 4.0, 0.5, 0.0);
    let prof = grid.measure(&[], &[], 0.0);
    assert_eq!(prof.width, 0.0);
    assert_eq!(prof.height, 0.0);
}

#[test]
fn body_width_leaves_out_a_foot_of_loose_grains_that_w_counts() {
    // bumps of top 0.5 in every cell; a body 30 d wide (tops 8.5) and on each side a foot 6 d
    // long of loose grains, one in every other y cell (tops 1.5): the foot's bins average 1.0,
    // 0.5 over the minimum, above the floor rule's 1.2 x 0.5 but below a body height of 1 d.
    let (grid, mut p, mut r) = block_on_unit_bumps();
    for i in 0..6 {
        for side in [-1.0f32, 1.0] {
            let x = side * (15.5 + i as f32);
            for j in (0..10).step_by(2) {
                p.push([x, j as f32 + 0.5, 1.0]);
                r.push(0.5);
            }
        }
    }
    let prof = grid.measure(&p, &r, 0.0);
    assert_eq!(prof.width, 42.0, "W counts the foot");
    assert_eq!(prof.body_width(1.0), 30.0, "W_body leaves it out");
    assert_eq!(
        prof.body_width(0.4),
        42.0,
        "a body height below the foot's keeps it"
    );
    assert_eq!(
        prof.body_width(9.0),
        0.0,
        "no bin stands 9 d over the minimum"
    );
}

//! Every figure a run writes keeps its legend clear of its data: the figures of a small run's
//! analysis are drawn, and no plotted data point falls inside the legend's box, which sits
//! beside the plotting area.

mod common;
use grainspread::analysis::analyzer::Analyzer;
use grainspread::geometry::plate;
use grainspread::io::mcap_reader::read_log;
use grainspread::output::analysis_files::figures;
use grainspread::pipeline::run::{run, RunOptions};

#[test]
fn no_data_point_of_any_run_figure_falls_inside_its_legend() {
    let dir = common::temp_dir("figures");
    let s = common::small("figs", 300, 8.0);
    run(&s, &s.to_ron(), &RunOptions::in_dir(&dir)).expect("run succeeds");
    let mut analyzer: Option<Analyzer> = None;
    read_log(&dir.join("figs.mcap"), |s, frame, basal, bumps| {
        let a = analyzer.get_or_insert_with(|| match bumps {
            [] => Analyzer::new(s, &plate::bumps(s)),
            b => Analyzer::new(s, b),
        });
        a.add(&frame, basal);
    })
    .unwrap();
    let a = analyzer.expect("frames");
    let figs = figures(&a, &a.report());
    let stems: Vec<&str> = figs.iter().map(|(s, _)| s.as_str()).collect();
    for kind in [
        "profiles",
        "normalised_profiles",
        "height_width",
        "spreading_loglog",
        "w_cubed",
        "packing_fraction",
        "basal_friction",
        "kinetic_energy",
        "velocity_profiles_3p0T",
    ] {
        assert!(stems.contains(&kind), "{kind} not among {stems:?}");
    }
    for (stem, fig) in &figs {
        let (svg, d) = fig.render_svg().unwrap();
        assert!(svg.contains("<svg"), "{stem}");
        assert!(!d.points.is_empty(), "{stem}: no data drawn");
        let Some(((lx0, ly0), (lx1, ly1))) = d.legend else {
            continue;
        };
        let ((px0, _), (px1, _)) = d.plot;
        assert!(
            lx0 >= px1 && lx1 > lx0 && ly1 > ly0,
            "{stem}: legend {:?} against the plot {:?}",
            d.legend,
            d.plot
        );
        assert!(px1 > px0);
        assert_eq!(d.points_in_legend(), 0, "{stem}");
        // Every data point is drawn inside the plotting area (clipped there), so none can
        // reach the legend's column.
        let outside = d.points.iter().filter(|p| p.0 > px1 + 1).count();
        assert_eq!(
            outside, 0,
            "{stem}: {outside} points right of the plotting area"
        );
    }
}

#[test]
fn a_point_inside_the_legend_box_is_counted() {
    let d = grainspread::plot::Drawn {
        plot: ((0, 0), (100, 100)),
        legend: Some(((110, 0), (200, 50))),
        points: vec![(50, 50), (150, 20), (150, 80)],
    };
    assert_eq!(d.points_in_legend(), 1);
}

//! Every figure a run writes keeps its legend clear of its data: the figures of a small run's
//! analysis are drawn, and no plotted data point falls inside the legend's box, which sits
//! beside the plotting area.

mod common;
use grainspread::analysis::analyzer::Analyzer;
use grainspread::geometry::plate;
use grainspread::io::mcap_reader::read_log;
use grainspread::io::series_csv::RunSeries;
use grainspread::output::across_figures::{collapse, m_n, COLLAPSE_PERIODS};
use grainspread::output::analysis_files::figures;
use grainspread::pipeline::run::{run, RunOptions};

#[test]
fn no_data_point_of_any_run_figure_falls_inside_its_legend() {
    let dir = common::temp_dir("figures");
    let mut s = common::small("figs", 300, 8.0);
    // Both fits inside 8 periods: t0 = 1 T, the first regime 0.5-3 T after it, the second later.
    (
        s.analysis.t0_periods,
        s.analysis.min_periods,
        s.analysis.break_periods,
    ) = (1.0, 0.5, 3.0);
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
    for kind in common::RUN_FIGURES
        .into_iter()
        .chain(["velocity_profiles_3p0T"])
    {
        assert!(stems.contains(&kind), "{kind} not among {stems:?}");
    }
    // The study's exponent beside each fit of the log-log figure (this run: Gamma 1.10, lambda 1,
    // Table 3.1: m 0.82, n 0.46), drawn with the study's slope over the fit's window.
    let ll = &figs
        .iter()
        .find(|(s, _)| s == "spreading_loglog")
        .unwrap()
        .1;
    for (fit, study, slope) in [
        ("m = ", "study m = 0.82 (Table 3.1)", 0.82),
        ("n = ", "study n = 0.46 (Table 3.1)", 0.46),
    ] {
        let Some(ours) = ll.series.iter().find(|s| s.name.starts_with(fit)) else {
            continue;
        };
        let line = ll.series.iter().find(|s| s.name == study);
        let line = line.unwrap_or_else(|| panic!("no {study:?} beside {:?}", ours.name));
        let (a, b) = (line.points[0], *line.points.last().unwrap());
        assert!(((b.1 / a.1).ln() / (b.0 / a.0).ln() - slope).abs() < 1e-9);
        assert_eq!(
            (a.0, b.0),
            (ours.points[0].0, ours.points.last().unwrap().0)
        );
    }
    // Each fit's band (`Report::exponent_band`) as the slopes e -/+ band over the fit's window,
    // dotted: the first named with the band's range, the second beside it.
    let rep = a.report();
    let band = rep
        .exponent_band
        .expect("a band where the run has profiles");
    let fits = [
        ("m = ", rep.spreading.first, band.m),
        ("n = ", rep.spreading.second, band.n),
    ];
    for (fit, f, b) in fits {
        let ours = ll.series.iter().position(|s| s.name.starts_with(fit));
        let (Some(ours), Some(f), Some(b)) = (ours, f, b) else {
            continue;
        };
        let e = f.exponent;
        let label = format!("{} band {:.3} to {:.3}", &fit[..1], e - b, e + b);
        let lo = ll.series.iter().position(|s| s.name.starts_with(&label));
        let lo = lo.unwrap_or_else(|| panic!("no {label:?} beside {:?}", ll.series[ours].name));
        for (k, slope) in [(lo, e - b), (lo + 1, e + b)] {
            let pts = &ll.series[k].points;
            let (p, q) = (pts[0], *pts.last().unwrap());
            assert!(((q.1 / p.1).ln() / (q.0 / p.0).ln() - slope).abs() < 1e-9);
            assert_eq!(
                (p.0, q.0),
                (
                    ll.series[ours].points[0].0,
                    ll.series[ours].points.last().unwrap().0
                )
            );
        }
        assert!(ll.series[lo + 1].name.is_empty(), "one legend row a band");
    }
    assert!(
        ["m = ", "n = ", "study m", "study n"]
            .iter()
            .all(|p| ll.series.iter().any(|s| s.name.starts_with(p))),
        "this run fits m and n, each beside the study's: {:?}",
        ll.series.iter().map(|s| &s.name).collect::<Vec<_>>()
    );
    for (stem, fig) in &figs {
        assert_legend_clear(stem, fig);
    }
    // The figures across runs, from this run's report and series set at several Gamma and
    // plates: each is drawn with the study's table beside ours, legend clear of the data.
    let r = a.report();
    let series = RunSeries {
        t_over_period: a.rows.iter().map(|r| r.t_over_period).collect(),
        height: a.rows.iter().map(|r| r.height).collect(),
        width: a.rows.iter().map(|r| r.width).collect(),
        phi: a.rows.iter().map(|r| r.phi.unwrap_or(f64::NAN)).collect(),
        mu: vec![f64::NAN; a.rows.len()],
    };
    let at = |gamma: f64, lambda: f64| {
        let mut x = r.clone();
        (x.gamma, x.lambda) = (gamma, lambda);
        x
    };
    let reports = [at(0.62, 1.0), at(1.1025, 1.0), at(2.47, 1.0), at(1.10, 0.5)];
    let refs: Vec<&_> = reports.iter().collect();
    let pairs: Vec<_> = reports.iter().map(|r| (r, &series)).collect();
    let across: Vec<(String, _)> = m_n(&refs)
        .into_iter()
        .chain(collapse(&pairs, COLLAPSE_PERIODS))
        .collect();
    let stems: Vec<&str> = across.iter().map(|(s, _)| s.as_str()).collect();
    // One plate with several Gamma has a collapse figure; lambda 0.5 has one run, so none.
    assert_eq!(
        stems,
        ["m_n_vs_gamma", "m_n_vs_lambda", "collapse_lambda_1"]
    );
    for (stem, study) in [
        ("m_n_vs_gamma", "study m, lambda = 1 (Table 3.1)"),
        ("m_n_vs_lambda", "study m, Gamma = 1.10 (Table 3.2)"),
    ] {
        let fig = &across.iter().find(|(s, _)| s == stem).unwrap().1;
        let line = fig.series.iter().find(|s| s.name == study);
        assert!(
            line.is_some_and(|l| l.points.len() == if stem == "m_n_vs_gamma" { 9 } else { 4 }),
            "{stem}: {:?}",
            fig.series.iter().map(|s| &s.name).collect::<Vec<_>>()
        );
        assert!(
            grainspread::output::gallery::caption(stem).is_some(),
            "{stem}"
        );
    }
    let c = &across[2].1;
    assert_eq!(c.series.len(), 6, "W and H of three Gamma");
    assert!(c
        .series
        .iter()
        .all(|s| s.points.iter().all(|p| p.0 <= COLLAPSE_PERIODS)));
    for (stem, fig) in &across {
        assert_legend_clear(stem, fig);
    }
    for (stem, _) in figs.iter().chain(&across) {
        assert!(
            grainspread::output::gallery::caption(stem).is_some(),
            "{stem} has no caption for the galleries"
        );
    }
}

/// `fig` keeps its legend beside its plotting area: no data point inside the legend's box.
fn assert_legend_clear(stem: &str, fig: &grainspread::plot::Figure) {
    let (svg, d) = fig.render_svg().unwrap();
    assert!(svg.contains("<svg"), "{stem}");
    assert!(!d.points.is_empty(), "{stem}: no data drawn");
    let Some(((lx0, ly0), (lx1, ly1))) = d.legend else {
        return;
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

#[test]
fn a_point_inside_the_legend_box_is_counted() {
    let d = grainspread::plot::Drawn {
        plot: ((0, 0), (100, 100)),
        legend: Some(((110, 0), (200, 50))),
        points: vec![(50, 50), (150, 20), (150, 80)],
    };
    assert_eq!(d.points_in_legend(), 1);
}

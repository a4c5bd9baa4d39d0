//! A gallery page: every figure of a tier's or a sweep's report, each with one line saying what
//! to look at. The captions are kept here, once, for every figure kind.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// What to look at in each figure kind, by its file stem (a stem ending in `_` is a prefix:
/// `velocity_map_` for `velocity_map_30p0T`).
pub const CAPTIONS: &[(&str, &str)] = &[
    ("profiles", "the surface z(x) at the chosen times and its parabola (dashed): how the droplet flattens and widens"),
    ("normalised_profiles", "z/H against (x - centre)/W beside the parabola and the triangle: whether the shape goes from parabolic to triangular, as the study's does"),
    ("height_width", "H and W against t/T, one colour a quantity, solid by the study's rule and dashed by the peer's grain-centre rule: the two rules differ by a bin, not in trend"),
    ("spreading_loglog", "W - W(t0) against (t - t0)/T in log-log, the period means that are fitted, each regime's fit over its own window with m or n and its band (dotted: the slopes e -/+ band), and the study's exponent (dashed): the slopes to compare"),
    ("w_cubed", "W^3 - W(t0)^3 against time and its straight line: the experiment's W^3 law holds if the points lie on it (the study finds they do not)"),
    ("packing_fraction", "phi against t/T: the decompaction in the transient and the plateau after"),
    ("basal_friction", "mu above the cut plane and mu_plate against t/T with mu_p: the friction the droplet receives stays below mu_p, rises, then plateaus"),
    ("kinetic_energy", "translational and rotational KE per grain: the drive's periodic forcing and whether the droplet heats up over the run"),
    ("velocity_map_", "the mean velocity field of the right half over a 2 T window: where the grains flow (the study: outward and sinking through the whole depth in the second regime)"),
    ("velocity_profiles_", "v_x and v_z against height at 0.25, 0.5 and 0.75 W/2: the depth of the flow"),
    ("m_n_vs_gamma", "m and n of every run against Gamma, each bar the larger of its fit error and its band, the study's Table 3.1 dashed: where ours leave the study's"),
    ("m_n_vs_lambda", "m and n against the plate's bumpiness at each Gamma, the study's Table 3.2 dashed: whether the exponents depend on the plate"),
    ("mu_of_I", "the second regime's mu against I = a w / sqrt(g d) per plate with its fitted line mu_0 + a I"),
    ("phi_of_I", "the second regime's phi against I per plate with its fitted line phi_0 - b I: phi should fall with I"),
    ("collapse_lambda_", "W / W(0) (solid) and H / H(0) (dashed) of every Gamma on one plate, period means: one curve up to about 5 T (the study's transient), apart after it"),
    ("peer_width_", "W against t/T by the grain-centre rule, every seed of both codes: ours against the peer's"),
    ("peer_height_", "H against t/T by the grain-centre rule, every seed of both codes: ours against the peer's"),
];

/// The figure kind of a file stem: its place in `CAPTIONS`.
fn kind(stem: &str) -> Option<usize> {
    CAPTIONS.iter().position(|(k, _)| {
        if k.ends_with('_') {
            stem.starts_with(k)
        } else {
            stem == *k
        }
    })
}

/// The caption of a figure by its file stem; None for a figure kind without one.
pub fn caption(stem: &str) -> Option<&'static str> {
    kind(stem).map(|i| CAPTIONS[i].1)
}

/// Sorts figure stems by kind, in the order of `CAPTIONS` (kinds without a caption last), then
/// by name.
pub fn sort_stems(stems: &mut [String]) {
    stems.sort_by(|a, b| {
        let k = |s: &str| kind(s).unwrap_or(usize::MAX);
        k(a).cmp(&k(b)).then(a.cmp(b))
    });
}

/// The stems of the SVG figures in folder `dir` (a run's analysis folder), sorted by
/// `sort_stems`; none if it cannot be read.
pub fn figures_in(dir: &Path) -> Vec<String> {
    let files: Vec<PathBuf> = std::fs::read_dir(dir)
        .map(|d| d.filter_map(|e| e.ok()).map(|e| e.path()).collect())
        .unwrap_or_default();
    let mut stems = svg_stems(&files);
    sort_stems(&mut stems);
    stems
}

/// The stems of the SVG files among `files` (what a figure writer returned), in their order.
pub fn svg_stems(files: &[PathBuf]) -> Vec<String> {
    files
        .iter()
        .filter(|p| p.extension().is_some_and(|x| x == "svg"))
        .filter_map(|p| p.file_stem().map(|s| s.to_string_lossy().into_owned()))
        .collect()
}

/// One section of a gallery: a heading and its figures, each a path relative to the page
/// without the extension (the SVG is shown, the PNG linked).
pub struct Section {
    pub heading: String,
    pub figures: Vec<String>,
}

impl Section {
    /// The section of run `run`'s own figures: those in `<parent>/<run>.analysis/`, linked as
    /// `<link><run>.analysis/<stem>` (`link`: the way from the page to `parent`, "" or "../").
    pub fn of_run(heading: String, parent: &Path, run: &str, link: &str) -> Section {
        Section {
            heading,
            figures: figures_in(&parent.join(format!("{run}.analysis")))
                .into_iter()
                .map(|s| format!("{link}{run}.analysis/{s}"))
                .collect(),
        }
    }
}

/// The gallery page's Markdown: `title`, a line linking back to `report`, then each section's
/// figures with their captions (a figure kind without a caption is an error of the caller, so
/// the page says "no caption" rather than hiding it).
pub fn gallery(title: &str, report: &str, sections: &[Section]) -> String {
    let mut md = format!(
        "# {title}: figures\n\nEvery figure of [the report]({report}), with what to look at. \
         Each is drawn as SVG (shown) and PNG (linked).\n"
    );
    for s in sections {
        let _ = write!(md, "\n## {}\n\n", s.heading);
        for f in &s.figures {
            let stem = f.rsplit('/').next().unwrap_or(f);
            let _ = writeln!(
                md,
                "![{stem}]({f}.svg)\n\n`{stem}` ([PNG]({f}.png)): {}\n",
                caption(stem).unwrap_or("no caption")
            );
        }
    }
    md
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_stem_finds_its_caption_and_prefixes_match_only_their_kind() {
        assert!(caption("velocity_map_30p0T")
            .unwrap()
            .contains("velocity field"));
        assert!(caption("profiles").unwrap().contains("surface"));
        assert!(caption("normalised_profiles")
            .unwrap()
            .contains("parabola and the triangle"));
        assert_eq!(caption("profile"), None);
        assert_eq!(caption("unknown"), None);
        let md = gallery(
            "t",
            "validation.md",
            &[Section {
                heading: "a".into(),
                figures: vec!["run.analysis/w_cubed".into(), "odd".into()],
            }],
        );
        assert!(md.contains("![w_cubed](run.analysis/w_cubed.svg)"), "{md}");
        assert!(md.contains("[PNG](run.analysis/w_cubed.png)"), "{md}");
        assert!(md.contains("`odd` ([PNG](odd.png)): no caption"), "{md}");
    }
}

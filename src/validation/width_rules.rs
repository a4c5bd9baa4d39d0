//! The spreading exponents m and n of one run by three width rules side by side: the study's W
//! (floor rule, `analysis::profile`), the peer's grain-centre rule (`analysis::centre_rule`) and
//! the body width W_body (`Profile::body_width`, bins at least `analysis.body_height` d over the
//! profile's minimum), which leaves out the droplet's foot of loose grains. A diagnostic of what
//! drives the exponents, not a check: only the study's W is held against the study.

use crate::analysis::analyzer::Report;
use crate::analysis::fit::PowerLaw;
use crate::analysis::spreading::Spreading;
use std::fmt::Write as _;

/// The Markdown table of the three rules' W(t0), W at the last frame, m and n of `r`, in d.
pub fn width_rules_table(r: &Report) -> String {
    let fmt = |f: Option<PowerLaw>| {
        f.map_or("-".to_string(), |f| {
            format!("{:.3} +/- {:.3}", f.exponent, f.exponent_err)
        })
    };
    let body = r.spreading_body.as_ref();
    let rules: [(String, Option<&Spreading>, Option<f64>); 3] = [
        (
            "W, the study's floor rule".into(),
            Some(&r.spreading),
            r.last.map(|l| l.width),
        ),
        (
            "W_centre, the peer's grain-centre rule".into(),
            r.spreading_centre.as_ref(),
            r.last.map(|l| l.width_centre),
        ),
        (
            body.map_or(
                "W_body (not in this analysis, written before W_body was: \
                 `grainspread analyze` of the log adds it)"
                    .to_string(),
                |b| {
                    format!(
                        "W_body, bins >= {} d over the profile's minimum (no foot)",
                        b.body_height
                    )
                },
            ),
            body.map(|b| &b.spreading),
            body.map(|b| b.last_width),
        ),
    ];
    let mut md = String::from(
        "Spreading exponents by width rule (a diagnostic, not a check; `analysis.body_height`):\n\n\
         | width rule | W(t0) (d) | W at the end (d) | m | n |\n|---|---|---|---|---|\n",
    );
    for (label, sp, last) in rules {
        let _ = writeln!(
            md,
            "| {label} | {} | {} | {} | {} |",
            sp.map_or("-".into(), |s| format!("{:.1}", s.w0)),
            last.map_or("-".into(), |w| format!("{w:.1}")),
            fmt(sp.and_then(|s| s.first)),
            fmt(sp.and_then(|s| s.second)),
        );
    }
    md
}

//! The CSV series read back from a run's analysis or the peer's run: a run's T/8 series
//! (`RunSeries`: the tiers' checks and figures across runs, the settings bench) and H, W against
//! t/T (`HwSeries`, ours and the peer's), over one CSV reader; plain or gzipped.

use super::text_file::read_text;
use crate::analysis::spreading::period_means;
use std::path::Path;

/// Reads CSV file `path`: its header's column names, the positions of columns `names` in it
/// (the error names the file and the first missing one), and its data lines.
fn read_csv<const N: usize>(
    path: &Path,
    names: [&str; N],
) -> Result<(Vec<String>, [usize; N], Vec<String>), String> {
    let text = read_text(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut lines = text.lines();
    let head: Vec<String> = lines
        .next()
        .unwrap_or("")
        .split(',')
        .map(str::to_string)
        .collect();
    let mut cols = [0; N];
    for (c, name) in cols.iter_mut().zip(names) {
        *c = head
            .iter()
            .position(|h| *h == name)
            .ok_or(format!("{}: no column `{name}`", path.display()))?;
    }
    Ok((head, cols, lines.map(str::to_string).collect()))
}

/// The T/8 series of one run that the checks across runs use (from its `series.csv`).
#[derive(Debug, Clone, Default)]
pub struct RunSeries {
    pub t_over_period: Vec<f64>,
    pub height: Vec<f64>,
    pub width: Vec<f64>,
    pub phi: Vec<f64>,
    /// The basal friction mu (column `mu`, `analysis::basal_friction`); NaN where a row has
    /// none (before it is measured) and everywhere in a series without the column.
    pub mu: Vec<f64>,
}

impl RunSeries {
    /// Reads columns `t_over_T`, `H`, `W`, `phi` and, where the file has it, `mu` (rows without
    /// phi or mu keep NaN there).
    pub fn read(path: &Path) -> Result<RunSeries, String> {
        let (head, [ct, ch, cw, cp], lines) = read_csv(path, ["t_over_T", "H", "W", "phi"])?;
        let cm = head.iter().position(|h| h == "mu");
        let mut s = RunSeries::default();
        for l in &lines {
            let c: Vec<&str> = l.split(',').collect();
            let get = |k: usize| c.get(k).and_then(|v| v.parse::<f64>().ok());
            if let (Some(t), Some(h), Some(w)) = (get(ct), get(ch), get(cw)) {
                s.t_over_period.push(t);
                s.height.push(h);
                s.width.push(w);
                s.phi.push(get(cp).unwrap_or(f64::NAN));
                s.mu.push(cm.and_then(get).unwrap_or(f64::NAN));
            }
        }
        Ok(s)
    }

    /// The period means of `v` (one of this series' columns): (t/T at each period's middle, mean).
    pub fn means(&self, v: &[f64]) -> (Vec<f64>, Vec<f64>) {
        period_means(&self.t_over_period, v).into_iter().unzip()
    }
}

/// H and W against t/T.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct HwSeries {
    pub t_over_period: Vec<f64>,
    pub height: Vec<f64>,
    pub width: Vec<f64>,
}

impl HwSeries {
    /// Reads columns `t_over_T`, `h_col` and `w_col` of a CSV file.
    pub fn read(path: &Path, h_col: &str, w_col: &str) -> Result<HwSeries, String> {
        let (head, [ct, ch, cw], lines) = read_csv(path, ["t_over_T", h_col, w_col])?;
        let mut s = HwSeries::default();
        for (i, l) in lines.iter().enumerate() {
            let c: Vec<&str> = l.split(',').collect();
            let get = |k: usize| {
                c.get(k)
                    .and_then(|v| v.trim().parse::<f64>().ok())
                    .ok_or(format!(
                        "{}:{}: column {} is not a number",
                        path.display(),
                        i + 2,
                        head[k]
                    ))
            };
            s.t_over_period.push(get(ct)?);
            s.height.push(get(ch)?);
            s.width.push(get(cw)?);
        }
        Ok(s)
    }

    /// Means of `v` over the samples with k <= t/T < k + 1, k = 0 .. periods - 1 (None where a
    /// period has no sample).
    pub fn period_means(&self, v: &[f64], periods: usize) -> Vec<Option<f64>> {
        period_means_of(&self.t_over_period, v, periods)
    }
}

/// Means of `v` (against `t_over_period`) over the samples with k <= t/T < k + 1,
/// k = 0 .. periods - 1; samples that are NaN (phi where it was not measured) are left out, and a
/// period with no sample is None.
pub fn period_means_of(t_over_period: &[f64], v: &[f64], periods: usize) -> Vec<Option<f64>> {
    (0..periods)
        .map(|k| {
            let (lo, hi) = (k as f64 - 1e-9, (k + 1) as f64 - 1e-9);
            let x: Vec<f64> = t_over_period
                .iter()
                .zip(v)
                .filter(|(t, v)| **t >= lo && **t < hi && !v.is_nan())
                .map(|(_, v)| *v)
                .collect();
            (!x.is_empty()).then(|| x.iter().sum::<f64>() / x.len() as f64)
        })
        .collect()
}

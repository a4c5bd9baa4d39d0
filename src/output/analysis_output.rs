//! The analysis as an observer of the run: every frame goes to an `Analyzer`; at the end its
//! results are written to `<out>/<name>.analysis/` (see `analysis_files`).

use super::{analysis_files, Output, RunInfo, Sample};
use crate::analysis::analyzer::Analyzer;
use crate::analysis::basal_friction::BasalForce;
use std::io;
use std::path::PathBuf;

pub struct AnalysisOutput {
    dir: PathBuf,
    analyzer: Option<Analyzer>,
    /// Plate force of the samples since the last frame (samples that are not frames).
    pending: Option<BasalForce>,
}

impl AnalysisOutput {
    pub fn new(dir: PathBuf) -> AnalysisOutput {
        AnalysisOutput {
            dir,
            analyzer: None,
            pending: None,
        }
    }
}

impl Output for AnalysisOutput {
    fn kind(&self) -> super::OutputKind {
        super::OutputKind::Analysis
    }

    fn setup(&mut self, info: &RunInfo) -> io::Result<()> {
        self.analyzer = Some(Analyzer::new(info.scenario, info.bumps));
        Ok(())
    }

    fn write(&mut self, s: &Sample) -> io::Result<()> {
        self.pending = BasalForce::merge(self.pending, s.basal);
        if s.is_frame {
            if let Some(a) = self.analyzer.as_mut() {
                a.add(s.frame, self.pending.take());
            }
        }
        Ok(())
    }

    fn finish(&mut self) -> io::Result<Vec<PathBuf>> {
        match self.analyzer.take() {
            Some(a) if !a.rows.is_empty() => Ok(analysis_files::write(&a, &self.dir)?.1),
            _ => Ok(vec![]),
        }
    }
}

//! The analysis as an observer of the run: every frame goes to an `Analyzer`; at the end its
//! results are written to `<out>/<name>.analysis/` (see `analysis_files`).

use super::{analysis_files, Output, RunInfo, Sample};
use crate::analysis::analyzer::{Analyzer, AnalyzerState};
use crate::analysis::basal_friction::BasalForce;
use crate::analysis::velocity_field::NodeMeans;
use bincode::Options;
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

    /// The share: (the analyzer's state, the pending plate force, the finished velocity
    /// fields' means). The means come last so that a share written before fields were
    /// finished, which ends after the pending force, still reads (see `resume`).
    fn checkpoint(&mut self) -> io::Result<Vec<u8>> {
        let (state, means) = match &self.analyzer {
            Some(a) => (Some(a.state()), a.field_means()),
            None => (None, Vec::new()),
        };
        bincode::serialize(&(state, self.pending, means)).map_err(io::Error::other)
    }

    fn resume(&mut self, info: &RunInfo, state: &[u8]) -> io::Result<()> {
        type Share = (
            Option<AnalyzerState>,
            Option<BasalForce>,
            Vec<Option<NodeMeans>>,
        );
        type Earlier = (Option<AnalyzerState>, Option<BasalForce>);
        // A share without the means (written before fields were finished) ends where the
        // means would begin: reading them runs past its end, and it reads as the two first.
        // It must end there (bincode's own layout, with trailing bytes refused).
        let earlier = bincode::DefaultOptions::new()
            .with_fixint_encoding()
            .reject_trailing_bytes();
        let (state, pending, means): Share = bincode::deserialize(state)
            .or_else(|_| {
                earlier
                    .deserialize::<Earlier>(state)
                    .map(|(s, p)| (s, p, Vec::new()))
            })
            .map_err(|e| super::bad_state("the analysis", e))?;
        self.setup(info)?;
        if let (Some(a), Some(s)) = (self.analyzer.as_mut(), state) {
            a.restore(s, means)
                .map_err(|e| super::bad_state("the analysis", e))?;
        }
        self.pending = pending;
        Ok(())
    }

    /// The analysis so far is all in its share: it travels as it is.
    fn carry(&self, state: &[u8]) -> io::Result<Vec<u8>> {
        Ok(state.to_vec())
    }

    fn finish(&mut self) -> io::Result<Vec<PathBuf>> {
        match self.analyzer.take() {
            Some(a) if !a.rows.is_empty() => Ok(analysis_files::write(&a, &self.dir)?.1),
            _ => Ok(vec![]),
        }
    }
}

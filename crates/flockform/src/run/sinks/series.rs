//! `timeseries.csv`: the collector's rows as they come
//! ([`TimeSeries::push_csv_row`]).

use crate::metrics::{SeriesRow, TimeSeries};
use crate::run::{RunSink, RunSummary, SinkError};
use crate::sim::Simulation;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// Writes `timeseries.csv` into a folder.
pub struct SeriesSink {
    dir: PathBuf,
    path: PathBuf,
    out: Option<BufWriter<File>>,
    line: String,
}

impl SeriesSink {
    /// The file name.
    pub const FILE: &'static str = "timeseries.csv";

    /// A sink writing `dir/timeseries.csv` (created when the run begins).
    pub fn new(dir: &Path) -> Self {
        SeriesSink {
            dir: dir.to_path_buf(),
            path: dir.join(Self::FILE),
            out: None,
            line: String::new(),
        }
    }
}

impl RunSink for SeriesSink {
    fn name(&self) -> &str {
        "timeseries"
    }
    fn begin(&mut self, sim: &Simulation) -> Result<(), SinkError> {
        let (path, mut w) = super::create(&self.dir, Self::FILE)?;
        writeln!(w, "{}", TimeSeries::csv_header(sim.groups().len()))
            .map_err(SinkError::io("writing", &path))?;
        self.out = Some(w);
        Ok(())
    }
    fn series(&mut self, row: &SeriesRow, groups: usize) -> Result<(), SinkError> {
        let Some(w) = self.out.as_mut() else {
            return Ok(());
        };
        self.line.clear();
        TimeSeries::push_csv_row(&mut self.line, row, groups);
        w.write_all(self.line.as_bytes())
            .map_err(SinkError::io("writing", &self.path))
    }
    fn finish(
        &mut self,
        _: &Simulation,
        _: &RunSummary,
    ) -> Result<Vec<(Option<&'static str>, PathBuf)>, SinkError> {
        if let Some(mut w) = self.out.take() {
            w.flush().map_err(SinkError::io("writing", &self.path))?;
        }
        Ok(vec![(None, self.path.clone())])
    }
}

//! `flockform compare`: argument checks, progress bars, printing and exit
//! codes around the library's [`Comparison`] (every method on every seed
//! of one scenario, in parallel, summarised per metric and compared
//! pairwise over seeds against the first method).

use crate::BadInput;
use crate::output::Progress;
use flockform::experiment::{
    CompareError, CompareProgress, CompareSpec, Comparison, Job, RunRecord,
};
use std::path::Path;
use std::sync::Mutex;

pub use flockform::experiment::Speeds;

/// Parses `--speeds`: `method`, `matched`, or `VF,VA` in m/s.
pub fn parse_speeds(s: &str) -> Result<Speeds, String> {
    s.parse()
}

/// The two bars: scenes checked, then runs.
#[derive(Default)]
pub(crate) struct Bars {
    bar: Mutex<Option<Progress>>,
}

impl Bars {
    pub(crate) fn start(&self, total: u64, unit: &str) {
        *self.bar.lock().unwrap_or_else(|p| p.into_inner()) = Some(Progress::new(total, unit));
    }
    pub(crate) fn inc(&self) {
        if let Some(b) = self.bar.lock().unwrap_or_else(|p| p.into_inner()).as_ref() {
            b.inc();
        }
    }
    pub(crate) fn finish(&self) {
        if let Some(b) = self.bar.lock().unwrap_or_else(|p| p.into_inner()).take() {
            b.finish();
        }
    }
}

impl CompareProgress for Bars {
    fn checking(&self, total: u64) {
        self.start(total, "scenes checked");
    }
    fn checked(&self) {
        self.inc();
    }
    fn running(&self, todo: u64, kept: usize, total: usize, journal: &Path) {
        self.finish();
        if kept > 0 {
            eprintln!(
                "resuming: {kept} of {total} runs already done (kept in {})",
                journal.display()
            );
        }
        self.start(todo, "runs");
    }
    fn finished(&self, _: &Job, _: &RunRecord) {
        self.inc();
    }
    fn done(&self) {
        self.finish();
    }
}

/// Maps a comparison error to the CLI's: bad input (exit 2), an
/// interruption (exit 130), or a failure whose chain `main` inspects.
fn compare_error(e: CompareError) -> anyhow::Error {
    match e {
        e @ (CompareError::Bad(_) | CompareError::Journal { .. }) => BadInput(e.to_string()).into(),
        e @ CompareError::Interrupted { .. } => crate::Interrupted(e.to_string()).into(),
        other => anyhow::Error::new(other),
    }
}

/// Runs the comparison `spec` into `out` and prints its table.
pub fn compare(spec: CompareSpec, out: &Path) -> anyhow::Result<()> {
    let bars = Bars::default();
    let comparison = Comparison::prepare(spec, &bars).map_err(compare_error);
    bars.finish();
    let comparison = comparison?.with_command(std::env::args().collect());
    for w in comparison.warnings() {
        eprintln!("{w}");
    }
    let result = comparison
        .run_in(out, crate::interrupt_flag(), &bars)
        .map_err(compare_error)?;
    say!("{}", result.markdown);
    say!(
        "wrote {} (table.md, summary.csv/json, runs.csv/json, paired.csv/json, bar_*.svg/png, plan.toml, meta.json)",
        out.display()
    );
    Ok(())
}

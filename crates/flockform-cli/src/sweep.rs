//! `flockform sweep`: a plan file's runs (one shard of them) into a
//! folder, and `sweep merge`: shard folders joined. Progress bars, printing
//! and exit codes around the library's [`Sweep`].

use crate::BadInput;
use crate::compare::Bars;
use flockform::experiment::sweep::{
    MergeReport, Pictures, Shard, Sweep, SweepError, SweepPlan, SweepProgress, SweepRow, merge,
};
use std::path::{Path, PathBuf};

impl SweepProgress for Bars {
    fn checking(&self, cells: u64) {
        self.start(cells, "cells checked");
    }
    fn checked(&self) {
        self.inc();
    }
    fn running(&self, todo: u64, kept: usize, total: usize) {
        self.finish();
        if kept > 0 {
            eprintln!("resuming: {kept} of this shard's {total} runs already done");
        }
        self.start(todo, "runs");
    }
    fn finished(&self, _: &SweepRow) {
        self.inc();
    }
    fn done(&self) {
        self.finish();
    }
}

fn sweep_error(e: SweepError) -> anyhow::Error {
    match e {
        e @ (SweepError::Plan(_) | SweepError::Bad(_) | SweepError::Journal { .. }) => {
            BadInput(e.to_string()).into()
        }
        e @ SweepError::Interrupted { .. } => crate::Interrupted(e.to_string()).into(),
        other => anyhow::Error::new(other),
    }
}

/// Parses `--pictures`.
pub fn parse_pictures(s: &str) -> Result<Pictures, String> {
    match s {
        "none" => Ok(Pictures::None),
        "failed" => Ok(Pictures::Failed),
        _ => Err(format!(
            "`{s}` is not a picture choice: use `none` or `failed`"
        )),
    }
}

/// Parses `--shard` (`K/N` or `slurm`).
pub fn parse_shard(s: &str) -> Result<Shard, String> {
    Shard::parse(s, &|k| std::env::var(k).ok())
}

/// The folder a sweep writes by default: `out/sweep-<plan stem>`, with
/// `-shard-K-of-N` for a shard.
pub fn default_out(plan: &Path, shard: Shard) -> PathBuf {
    let stem = plan
        .file_stem()
        .map_or("plan".into(), |s| s.to_string_lossy().into_owned());
    if shard.count > 1 {
        PathBuf::from(format!(
            "out/sweep-{stem}-shard-{}-of-{}",
            shard.index, shard.count
        ))
    } else {
        PathBuf::from(format!("out/sweep-{stem}"))
    }
}

/// Runs the plan at `plan_path` (its first `seeds` seeds, when given): the
/// runs of `shard` into `out`.
pub fn sweep(
    plan_path: &Path,
    out: &Path,
    shard: Shard,
    seeds: Option<usize>,
    pictures: Pictures,
) -> anyhow::Result<()> {
    let mut plan = SweepPlan::read(plan_path).map_err(|e| BadInput(e.to_string()))?;
    if let Some(n) = seeds {
        plan = plan.first_seeds(n);
    }
    let bars = Bars::default();
    let sweep = Sweep::prepare(plan, &bars);
    bars.finish();
    let sweep = sweep.map_err(sweep_error)?;
    let command: Vec<String> = std::env::args().collect();
    let rows = sweep
        .run_in(
            out,
            shard,
            pictures,
            &command,
            crate::interrupt_flag(),
            &bars,
        )
        .map_err(sweep_error)?;
    let refused = rows
        .iter()
        .filter(|r| r.status != flockform::experiment::sweep::Status::Ok)
        .count();
    say!(
        "{}",
        std::fs::read_to_string(out.join("table.md")).unwrap_or_default()
    );
    say!(
        "{} runs of shard {shard} ({} in the plan), {refused} refused; wrote {} (table.md, summary.csv, runs.csv/jsonl, plan.toml, meta.json, plot_*.png/svg)",
        rows.len(),
        sweep.jobs().len(),
        out.display()
    );
    Ok(())
}

/// `sweep merge DIRS --out OUT`.
pub fn merge_cmd(dirs: &[PathBuf], out: &Path, partial: bool) -> anyhow::Result<()> {
    let command: Vec<String> = std::env::args().collect();
    let MergeReport {
        rows,
        missing,
        duplicated,
    } = merge(dirs, out, partial, &command).map_err(sweep_error)?;
    for d in &duplicated {
        eprintln!("warning: run {d}: identical, kept once");
    }
    if !missing.is_empty() {
        eprintln!(
            "warning: {} runs missing (--partial: the tables are over the others); listed in meta.json",
            missing.len()
        );
    }
    say!(
        "merged {rows} runs from {} folders into {}",
        dirs.len(),
        out.display()
    );
    Ok(())
}

//! `sweep merge`: shard folders of one plan joined into the files an
//! unsharded sweep writes, naming missing and duplicated runs.

use super::plan::SweepPlan;
use super::{ROWS, SweepError, SweepRow, report, run_id, write_whole};
use crate::experiment::journal;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// What a merge found.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MergeReport {
    /// Rows of the plan merged.
    pub rows: usize,
    /// Runs of the plan in no folder: `run_id (cell, method, seed, shard K/N)`.
    pub missing: Vec<String>,
    /// Runs in more than one folder (identical apart from timings; kept once).
    pub duplicated: Vec<String>,
}

/// Merges the sweep folders `dirs` (shards of one plan: the same
/// `plan.toml`) into `out`. Runs missing from every folder are an error
/// naming them unless `partial` (then the tables are over what there is);
/// a run in two folders with different results is an error; one with the
/// same results is kept once and reported.
pub fn merge(
    dirs: &[PathBuf],
    out: &Path,
    partial: bool,
    command: &[String],
) -> Result<MergeReport, SweepError> {
    let bad = SweepError::Bad;
    let Some(first) = dirs.first() else {
        return Err(bad("sweep merge needs at least one folder\n  hint: flockform sweep merge out/shard-0 out/shard-1 … --out out/merged".into()));
    };
    let plan_text = |d: &Path| {
        let p = d.join("plan.toml");
        std::fs::read_to_string(&p).map_err(|e| {
            bad(format!(
                "{}: cannot read the plan as run: {e}\n  hint: give folders written by `flockform sweep`",
                p.display()
            ))
        })
    };
    let text = plan_text(first)?;
    let plan = SweepPlan::parse(&text, &first.join("plan.toml"))?;
    let Some(key) = plan.key.clone() else {
        return Err(bad(format!(
            "{}: no [sweep] key: not a plan written by `flockform sweep`",
            first.join("plan.toml").display()
        )));
    };
    let mut shards = Vec::new();
    let mut have: BTreeMap<String, (SweepRow, &PathBuf)> = BTreeMap::new();
    let mut report = MergeReport::default();
    for d in dirs {
        if plan_text(d)? != text {
            return Err(bad(format!(
                "{} and {} ran different plans (their plan.toml differ)\n  hint: merge only the shards of one plan, run with the same plan file and options",
                first.display(),
                d.display()
            )));
        }
        let rows: Vec<SweepRow> =
            journal::read_rows(&d.join(ROWS), &key).map_err(|e| SweepError::Journal {
                path: d.join(ROWS),
                source: e,
            })?;
        if let Ok(m) = std::fs::read_to_string(d.join("meta.json"))
            && let Ok(v) = serde_json::from_str::<serde_json::Value>(&m)
        {
            shards.push(v);
        }
        for r in rows {
            match have.get(&r.run_id) {
                Some((old, from)) => {
                    if r != *old {
                        return Err(bad(format!(
                            "run {} is in {} and {} with different results\n  hint: the folders come from different builds or plans; merge one set of shards",
                            r.run_id,
                            from.display(),
                            d.display()
                        )));
                    }
                    report.duplicated.push(format!(
                        "{} (in {} and {})",
                        r.run_id,
                        from.display(),
                        d.display()
                    ));
                }
                None => {
                    have.insert(r.run_id.clone(), (r, d));
                }
            }
        }
    }
    let count = shard_count(&shards);
    let mut rows = Vec::new();
    let mut index = 0usize;
    for cell in plan.cells() {
        for m in &plan.methods {
            for &seed in &plan.seeds {
                let id = run_id(&key, &cell, m, seed);
                match have.remove(&id) {
                    Some((r, _)) => rows.push(r),
                    None => report.missing.push(format!(
                        "{id} ({}, {m}, seed {seed}{})",
                        super::describe(&cell),
                        count.map_or(String::new(), |n| format!(
                            ", shard {}/{n}",
                            index as u64 % n
                        ))
                    )),
                }
                index += 1;
            }
        }
    }
    if !report.missing.is_empty() && !partial {
        let n = report.missing.len();
        let list: Vec<&str> = report.missing.iter().take(10).map(String::as_str).collect();
        return Err(bad(format!(
            "{n} runs of the plan are in none of the folders, e.g.:\n  {}\n  hint: run the shards that hold them again (`flockform sweep PLAN --shard K/N --out DIR` completes a shard), or merge with --partial",
            list.join("\n  ")
        )));
    }
    report.rows = rows.len();
    let extra: Vec<SweepRow> = have.into_values().map(|(r, _)| r).collect();
    crate::run::create_out_dir(out).map_err(|e| match e {
        crate::run::FolderError::Bad(m) => SweepError::Bad(m),
        crate::run::FolderError::Io { what, source } => SweepError::Io { what, source },
    })?;
    let _lock = crate::run::FolderLock::acquire(out).map_err(super::folder_err)?;
    write_whole(&out.join("plan.toml"), &text)?;
    let meta = serde_json::json!({
        "flockform_version": env!("CARGO_PKG_VERSION"),
        "command": command,
        "finished_utc": super::now_utc(),
        "key": key,
        "merged_from": dirs.iter().map(|d| d.display().to_string()).collect::<Vec<_>>(),
        "shards": shards,
        "missing": report.missing,
        "duplicated": report.duplicated,
    });
    report::write_folder(out, &plan, &key, &rows, &extra, &meta)?;
    Ok(report)
}

/// The shard count the folders' meta.json agree on.
fn shard_count(metas: &[serde_json::Value]) -> Option<u64> {
    let counts: Vec<u64> = metas
        .iter()
        .filter_map(|m| m.get("shard")?.as_str()?.split_once('/')?.1.parse().ok())
        .collect();
    let first = *counts.first()?;
    counts.iter().all(|&c| c == first).then_some(first)
}

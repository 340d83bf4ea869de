//! A sweep folder's files from its rows: `runs.csv` (live, then sorted),
//! `runs.jsonl` sorted, `summary.csv` and `table.md` per cell and method
//! (mean, 95 % bootstrap CI, n), a plot per metric and swept axis, and
//! `meta.json`. Everything but `meta.json` and the `wall_s` column is a
//! function of the rows, so shards merged give the files an unsharded
//! sweep writes.

use super::{Cell, Status, SweepError, SweepPlan, SweepRow, axes_of, io_err, write_whole};
use crate::experiment::{Stat, cell_stream, metric_label, metric_value, stat_in_stream};
use crate::math::{Fnv1a, Real};
use std::collections::{BTreeMap, HashMap};
use std::fs::{File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};

/// Whether a run failed: refused, not every agent home, or a collision.
#[cfg(feature = "render")]
pub(super) fn failed(r: &SweepRow) -> bool {
    match (&r.status, &r.metrics) {
        (Status::Ok, Some(m)) => {
            m.arrival_fraction < 1.0
                || m.agent_agent_collisions > 0
                || m.agent_obstacle_collisions > 0
        }
        _ => true,
    }
}

/// Removes `path` if it is there.
pub(super) fn remove(path: &Path) -> Result<(), SweepError> {
    match std::fs::remove_file(path) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
            Err(io_err(format!("removing {}", path.display()))(e))
        }
        _ => Ok(()),
    }
}

/// One CSV field, quoted when it must be.
fn field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\"").replace(['\n', '\r'], " "))
    } else {
        s.to_string()
    }
}

/// A JSON value as CSV text: strings bare, null empty.
fn json_text(v: &serde_json::Value) -> String {
    match v {
        serde_json::Value::Null => String::new(),
        serde_json::Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

/// A row's cells by column name.
fn cells(r: &SweepRow) -> BTreeMap<String, String> {
    let mut c = BTreeMap::new();
    c.insert("run_id".into(), r.run_id.clone());
    for (k, v) in &r.axes {
        c.insert(k.clone(), json_text(v));
    }
    c.insert("method".into(), r.method.clone());
    c.insert("seed".into(), r.seed.to_string());
    c.insert(
        "status".into(),
        match r.status {
            Status::Ok => "ok".into(),
            Status::Refused => "refused".into(),
        },
    );
    c.insert(
        "state_hash".into(),
        r.state_hash.clone().unwrap_or_default(),
    );
    for (k, v) in &r.params {
        c.insert(format!("param.{k}"), v.clone());
    }
    if let Some(m) = &r.metrics {
        for (k, v) in crate::experiment::flat_metrics(m) {
            if !super::RowTimings::COLUMNS.contains(&k.as_str()) {
                c.insert(k, json_text(&v));
            }
        }
    }
    c.insert("reason".into(), r.reason.clone().unwrap_or_default());
    let t = &r.timings;
    let opt = |x: Option<f64>| x.map_or(String::new(), |v| v.to_string());
    for (k, v) in super::RowTimings::COLUMNS.iter().zip([
        t.wall_s.to_string(),
        opt(t.step_mean_ms),
        opt(t.step_p95_ms),
        opt(t.step_max_ms),
    ]) {
        c.insert(k.to_string(), v);
    }
    c
}

/// The columns of `rows`: run id, the axes, method, seed, status, hash,
/// generator parameters, metrics (first seen order), reason, wall_s.
fn columns<'a>(axes: &[String], rows: impl Iterator<Item = &'a SweepRow>) -> Vec<String> {
    let mut cols: Vec<String> = vec!["run_id".into()];
    cols.extend(axes.iter().cloned());
    cols.extend(["method", "seed", "status", "state_hash"].map(String::from));
    let mut params: Vec<String> = Vec::new();
    let mut metrics: Vec<String> = Vec::new();
    for r in rows {
        for k in r.params.keys() {
            let k = format!("param.{k}");
            if !params.contains(&k) {
                params.push(k);
            }
        }
        if let Some(m) = &r.metrics {
            for (k, _) in crate::experiment::flat_metrics(m) {
                if !metrics.contains(&k) && !super::RowTimings::COLUMNS.contains(&k.as_str()) {
                    metrics.push(k);
                }
            }
        }
    }
    params.sort();
    cols.extend(params);
    cols.extend(metrics);
    cols.push("reason".into());
    cols.extend(super::RowTimings::COLUMNS.map(String::from));
    cols
}

fn line(cols: &[String], r: &SweepRow) -> String {
    let c = cells(r);
    let mut s = cols
        .iter()
        .map(|k| field(c.get(k).map_or("", String::as_str)))
        .collect::<Vec<_>>()
        .join(",");
    s.push('\n');
    s
}

/// runs.csv of `rows`, sorted by run id.
pub(super) fn csv_text(axes: &[String], rows: &[&SweepRow]) -> String {
    let mut rows = rows.to_vec();
    rows.sort_by(|a, b| a.run_id.cmp(&b.run_id));
    let cols = columns(axes, rows.iter().copied());
    let mut s = cols.iter().map(|c| field(c)).collect::<Vec<_>>().join(",");
    s.push('\n');
    for r in rows {
        s.push_str(&line(&cols, r));
    }
    s
}

/// runs.csv while a sweep runs: the kept rows, then a line per finished run.
pub(super) struct LiveCsv {
    path: PathBuf,
    file: File,
    axes: Vec<String>,
    cols: Option<Vec<String>>,
}

impl LiveCsv {
    /// Writes the kept rows and opens the file for appending.
    pub(super) fn start<'a>(
        path: &Path,
        axes: &[String],
        kept: impl Iterator<Item = &'a SweepRow>,
    ) -> Result<LiveCsv, SweepError> {
        let kept: Vec<&SweepRow> = kept.collect();
        let text = if kept.is_empty() {
            String::new()
        } else {
            csv_text(axes, &kept)
        };
        write_whole(path, &text)?;
        let file = OpenOptions::new()
            .append(true)
            .open(path)
            .map_err(io_err(format!("opening {}", path.display())))?;
        Ok(LiveCsv {
            path: path.into(),
            file,
            axes: axes.to_vec(),
            cols: (!kept.is_empty()).then(|| columns(axes, kept.into_iter())),
        })
    }

    /// Appends one row (the header first, from it, when there is none).
    pub(super) fn append(&mut self, r: &SweepRow) -> Result<(), SweepError> {
        let mut text = String::new();
        if self.cols.is_none() {
            let cols = columns(&self.axes, std::iter::once(r));
            text = cols.iter().map(|c| field(c)).collect::<Vec<_>>().join(",") + "\n";
            self.cols = Some(cols);
        }
        text.push_str(&line(self.cols.as_deref().unwrap_or_default(), r));
        self.file
            .write_all(text.as_bytes())
            .map_err(io_err(format!("writing {}", self.path.display())))
    }
}

/// A cell's rows by method.
type Groups<'a> = HashMap<(String, String), Vec<&'a SweepRow>>;

fn group<'a>(rows: &[&'a SweepRow]) -> Groups<'a> {
    let mut g: Groups = HashMap::new();
    for r in rows {
        let k = serde_json::to_string(&r.axes).unwrap_or_default();
        g.entry((k, r.method.clone())).or_default().push(r);
    }
    g
}

/// Statistics of `metric` over `rows` (the ran ones) in the bootstrap
/// stream of (metric, method, `cell`).
fn stat_of(rows: &[&SweepRow], metric: &str, method: &str, cell: &str) -> Stat {
    let vals: Vec<Option<Real>> = rows
        .iter()
        .filter(|r| r.status == Status::Ok)
        .map(|r| r.metrics.as_ref().and_then(|m| metric_value(m, metric)))
        .collect();
    let mut h = Fnv1a::default();
    h.write(cell.as_bytes());
    stat_in_stream(&vals, cell_stream(metric, method) ^ h.0)
}

fn num(x: Option<Real>) -> String {
    x.map_or(String::new(), |v| v.to_string())
}

/// The cell's values as text, one per axis.
fn cell_values(axes: &[String], cell: &Cell) -> Vec<String> {
    let by = axes_of(cell);
    axes.iter()
        .map(|a| by.get(a).map_or(String::new(), json_text))
        .collect()
}

/// Writes the finished folder: runs.jsonl and runs.csv sorted, the
/// aggregates, the plots, meta.json, and table.md last (it marks a
/// finished sweep). `extra` are rows of runs no longer in the plan (kept
/// in runs.jsonl only).
pub(super) fn write_folder(
    out: &Path,
    plan: &SweepPlan,
    key: &str,
    rows: &[SweepRow],
    extra: &[SweepRow],
    meta: &serde_json::Value,
) -> Result<(), SweepError> {
    let axes = plan.axis_names();
    let mut all: Vec<&SweepRow> = rows.iter().chain(extra).collect();
    all.sort_by(|a, b| a.run_id.cmp(&b.run_id));
    let mut jsonl = crate::experiment::journal::Journal::header_line(key);
    for r in &all {
        jsonl.push_str(&serde_json::to_string(r).unwrap_or_default());
        jsonl.push('\n');
    }
    write_whole(&out.join(super::ROWS), &jsonl)?;
    let refs: Vec<&SweepRow> = rows.iter().collect();
    write_whole(&out.join("runs.csv"), &csv_text(&axes, &refs))?;
    let groups = group(&refs);
    let cells = plan.cells();
    // summary.csv
    let mut sum = axes.iter().map(|a| field(a)).collect::<Vec<_>>();
    sum.extend(
        [
            "method", "metric", "mean", "std", "n", "of", "ci_lo", "ci_hi",
        ]
        .map(String::from),
    );
    let mut summary = sum.join(",") + "\n";
    let mut md = heading(plan, rows);
    for metric in &plan.metrics {
        md.push_str(&format!("\n#### {}\n\n|", metric_label(metric)));
        for a in &axes {
            md.push_str(&format!(" {a} |"));
        }
        for m in &plan.methods {
            md.push_str(&format!(" {m} |"));
        }
        md.push_str("\n|");
        md.push_str(&"---|".repeat(axes.len() + plan.methods.len()));
        md.push('\n');
        for cell in &cells {
            let ck = serde_json::to_string(&axes_of(cell)).unwrap_or_default();
            let values = cell_values(&axes, cell);
            md.push('|');
            for v in &values {
                md.push_str(&format!(" {v} |"));
            }
            for m in &plan.methods {
                let rs = groups
                    .get(&(ck.clone(), m.clone()))
                    .map_or(&[][..], |v| v.as_slice());
                let st = stat_of(rs, metric, m, &ck);
                md.push_str(&format!(" {} |", st.markdown()));
                let mut line: Vec<String> = values.iter().map(|v| field(v)).collect();
                line.extend([
                    m.clone(),
                    metric.clone(),
                    num(st.mean),
                    num(st.std),
                    st.n.to_string(),
                    st.of.to_string(),
                    num(st.ci_lo),
                    num(st.ci_hi),
                ]);
                summary.push_str(&(line.join(",") + "\n"));
            }
            md.push('\n');
        }
    }
    md.push_str(
        "\nCells: mean [95 % bootstrap CI of the mean] (runs where the metric is defined).\n",
    );
    write_whole(&out.join("summary.csv"), &summary)?;
    #[cfg(feature = "render")]
    plots(out, plan, &refs)?;
    write_whole(
        &out.join("meta.json"),
        &serde_json::to_string_pretty(meta).unwrap_or_default(),
    )?;
    write_whole(&out.join("table.md"), &md)
}

/// table.md's first lines.
fn heading(plan: &SweepPlan, rows: &[SweepRow]) -> String {
    let name = plan
        .path
        .file_stem()
        .map_or("sweep".into(), |s| s.to_string_lossy().into_owned());
    let base = match &plan.base {
        _ if plan.axis_names().iter().any(|a| a == "scenario") => "several scenes".to_string(),
        super::Base::Named { written, .. } => written.clone(),
        super::Base::Map { written, .. } => format!("map {written}"),
        super::Base::MapPairs { written, .. } => {
            format!("map {written}, a start/goal pair drawn from each seed")
        }
    };
    let refused = rows.iter().filter(|r| r.status == Status::Refused).count();
    let seeds = &plan.seeds;
    let fixed = if plan.fixed.is_empty() {
        String::new()
    } else {
        format!(
            "Fixed: {}.\n",
            plan.fixed
                .iter()
                .map(|s| format!("{} = {}", s.name, s.value))
                .collect::<Vec<_>>()
                .join(", ")
        )
    };
    format!(
        "### Sweep {name}: {base}\n\n{} runs ({} cells × {} methods × {} seeds, {}–{}); {refused} refused.\n{fixed}",
        rows.len(),
        plan.cells().len(),
        plan.methods.len(),
        seeds.len(),
        seeds.iter().min().copied().unwrap_or(0),
        seeds.iter().max().copied().unwrap_or(0),
    )
}

/// A file-name part of `s`.
#[cfg(feature = "render")]
fn slug(s: &str) -> String {
    s.chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect()
}

/// One plot per report metric and axis with two or more values: per
/// method, the mean over the runs at each axis value (pooling the other
/// axes and the seeds) with its 95 % bootstrap interval as a band.
#[cfg(feature = "render")]
fn plots(out: &Path, plan: &SweepPlan, rows: &[&SweepRow]) -> Result<(), SweepError> {
    use crate::render::{LinePlot, Series, line_plot, save_png, save_svg};
    let axes = plan.axis_names();
    for axis in &axes {
        let mut values: Vec<serde_json::Value> = Vec::new();
        for cell in plan.cells() {
            if let Some(v) = axes_of(&cell).remove(axis)
                && !values.contains(&v)
            {
                values.push(v);
            }
        }
        if values.len() < 2 {
            continue;
        }
        let numeric = values.iter().all(|v| v.is_number());
        let x_of = |i: usize| {
            if numeric {
                values[i].as_f64().unwrap_or(i as f64)
            } else {
                i as f64
            }
        };
        for metric in &plan.metrics {
            let series: Vec<Series> = plan
                .methods
                .iter()
                .map(|m| {
                    let mut s = Series {
                        name: m.clone(),
                        ..Series::default()
                    };
                    for (i, v) in values.iter().enumerate() {
                        let at: Vec<&SweepRow> = rows
                            .iter()
                            .filter(|r| &r.method == m && r.axes.get(axis) == Some(v))
                            .copied()
                            .collect();
                        let st = stat_of(&at, metric, m, &format!("{axis}={v}"));
                        if let Some(mean) = st.mean {
                            s.points.push((x_of(i), mean));
                            s.band.push((
                                x_of(i),
                                st.ci_lo.unwrap_or(mean),
                                st.ci_hi.unwrap_or(mean),
                            ));
                        }
                    }
                    s
                })
                .collect();
            if series.iter().all(|s| s.points.is_empty()) {
                continue;
            }
            let plot = LinePlot {
                title: format!("{} against {axis}", metric_label(metric)),
                x_label: format!("{axis} (mean and 95 % CI over seeds and the other axes)"),
                y_label: metric_label(metric),
                series,
                y_range: None,
                x_ticks: (!numeric).then(|| {
                    values
                        .iter()
                        .enumerate()
                        .map(|(i, v)| (i as f64, json_text(v)))
                        .collect()
                }),
                size: (720, 440),
            };
            let scene = line_plot(&plot);
            let stem = format!("plot_{}_vs_{}", slug(metric), slug(axis));
            save_png(&scene, &out.join(format!("{stem}.png")))
                .and_then(|_| save_svg(&scene, &out.join(format!("{stem}.svg"))))
                .map_err(|e| SweepError::Bad(e.to_string()))?;
        }
    }
    Ok(())
}

//! Experiments: many runs of one scenario over methods × seeds, and their
//! aggregation per metric and method (mean, standard deviation, bootstrap
//! confidence interval of the mean) and paired tests between methods over
//! seeds ([`stats`]).
//!
//! This is the library side of `flockform compare`, and what a sweep driver
//! (Python, Slurm) calls: [`run_one`] is a pure function of a scenario, and
//! [`compare`] runs a grid of them in parallel with results in a fixed order
//! (method-major, then seed), whatever the thread count.

mod comparison;
pub mod journal;
pub mod pairs;
pub mod stats;
pub mod sweep;

pub use comparison::{
    CompareError, CompareProgress, CompareSpec, Comparison, ComparisonResult, JOURNAL, MAX_SEEDS,
    Refused, Speeds,
};

use crate::math::{Fnv1a, Real};
use crate::metrics::RunMetrics;
use crate::rng::Rng;
use crate::run::{RunError, RunOptions, RunSummary, Runner};
use crate::scenario::{Plan, Scenario, ScenarioError};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::sync::atomic::{AtomicBool, Ordering};

/// One finished run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunRecord {
    /// Method name.
    pub method: String,
    /// Seed.
    pub seed: u64,
    /// Stable hash of the final poses (reproducibility check).
    pub state_hash: String,
    /// What the run measured.
    pub metrics: RunMetrics,
}

/// Runs one scenario to its end and measures it (an invalid scenario is
/// refused with its problems, [`Scenario::build`]) through the one run
/// pipeline ([`Runner`], no sinks). Steps run serially: parallelism comes
/// from running many scenarios at once.
pub fn run_one(sc: &Scenario) -> Result<RunRecord, ScenarioError> {
    run_one_planned(sc, None)
}

/// [`run_one`] from the check's plan (its world and routes, not made
/// again) when the plan is this scenario's.
pub fn run_one_planned(sc: &Scenario, plan: Option<&Plan>) -> Result<RunRecord, ScenarioError> {
    let options = RunOptions {
        serial: true,
        ..RunOptions::default()
    };
    let runner = Runner::new(sc).options(options);
    let runner = match plan {
        Some(p) => runner.plan(p),
        None => runner,
    };
    match runner.run(&mut []) {
        Ok(outcome) => Ok(RunRecord::from(&outcome.summary)),
        Err(RunError::Scenario(e)) => Err(e),
        Err(RunError::Sink(e)) => unreachable!("a run without sinks failed in a sink: {e}"),
    }
}

impl From<&RunSummary> for RunRecord {
    /// A comparison's row: the summary's method, seed, state hash and metrics.
    fn from(s: &RunSummary) -> Self {
        RunRecord {
            method: s.method.clone(),
            seed: s.seed,
            state_hash: s.state_hash.clone(),
            metrics: s.metrics.clone(),
        }
    }
}

/// One run of a comparison: a method on a seed.
#[derive(Clone, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct Job {
    /// Method name (as [`RunRecord::method`]).
    pub method: String,
    /// Seed.
    pub seed: u64,
}

/// Every (method, seed) pair, method-major: the order of a comparison's
/// records.
pub fn jobs(methods: &[String], seeds: &[u64]) -> Vec<Job> {
    methods
        .iter()
        .flat_map(|m| {
            seeds.iter().map(move |&seed| Job {
                method: m.clone(),
                seed,
            })
        })
        .collect()
}

/// Runs `jobs` in parallel; `make(job)` supplies each scenario. `done` is
/// called once per finished run, from worker threads, as it finishes (to
/// record it, or for a progress bar). Once `stop` is set, jobs not yet
/// started are skipped (`None` in their place); runs under way finish.
/// Results are in the order of `jobs` whatever the thread count.
pub fn run_jobs<F, D>(
    jobs: &[Job],
    make: F,
    stop: &AtomicBool,
    done: D,
) -> Result<Vec<Option<RunRecord>>, ScenarioError>
where
    F: Fn(&Job) -> Scenario + Sync,
    D: Fn(&Job, &RunRecord) + Sync,
{
    run_jobs_with(jobs, |job| run_one(&make(job)), stop, done)
}

/// [`run_jobs`] with each job run by `run` (`None`: not run, e.g. a job
/// that is not the caller's).
pub fn run_jobs_with<R, D>(
    jobs: &[Job],
    run: R,
    stop: &AtomicBool,
    done: D,
) -> Result<Vec<Option<RunRecord>>, ScenarioError>
where
    R: Fn(&Job) -> Result<RunRecord, ScenarioError> + Sync,
    D: Fn(&Job, &RunRecord) + Sync,
{
    // A scenario that does not validate stops the others from starting.
    let failed = AtomicBool::new(false);
    let out: Vec<Option<Result<RunRecord, ScenarioError>>> = jobs
        .par_iter()
        .map(|job| {
            if stop.load(Ordering::Relaxed) || failed.load(Ordering::Relaxed) {
                return None;
            }
            let r = run(job);
            match &r {
                Ok(rec) => done(job, rec),
                Err(_) => failed.store(true, Ordering::Relaxed),
            }
            Some(r)
        })
        .collect();
    out.into_iter().map(Option::transpose).collect()
}

/// Runs every (method, seed) pair; `make(method, seed)` supplies each
/// scenario (so generated content can follow the seed), `done` is called
/// once per finished run (for a progress bar; from worker threads).
pub fn compare<F, D>(
    methods: &[String],
    seeds: &[u64],
    make: F,
    done: D,
) -> Result<Vec<RunRecord>, ScenarioError>
where
    F: Fn(&str, u64) -> Scenario + Sync,
    D: Fn() + Sync,
{
    let never = AtomicBool::new(false);
    run_jobs(
        &jobs(methods, seeds),
        |j| make(&j.method, j.seed),
        &never,
        |_, _| done(),
    )
    .map(|v| v.into_iter().flatten().collect())
}

/// The metrics the comparison table shows, in order, with their labels.
pub const TABLE_METRICS: &[(&str, &str)] = &[
    ("arrival_fraction", "arrival fraction"),
    ("time_to_goal_s", "time to goal, all agents (s)"),
    ("arrival_time_median_s", "arrival time, median agent (s)"),
    ("arrival_time_p90_s", "arrival time, p90 agent (s)"),
    ("agent_agent_collisions", "agent–agent collisions"),
    ("agent_obstacle_collisions", "agent–obstacle collisions"),
    ("min_separation_m", "min separation (m)"),
    ("min_clearance_m", "min clearance (m)"),
    ("lost", "lost (not arrived)"),
    ("lost_concave_pocket", "lost: concave pocket"),
    ("lost_behind_wall", "lost: behind wall"),
    ("lost_outside_boundary", "lost: outside boundary"),
    ("lost_stalled", "lost: stalled"),
    ("lost_moving", "lost: still moving"),
    ("entrapped_at_end", "entrapped at end (no progress)"),
    (
        "agent_steps_outside_boundary",
        "agent-steps outside boundary",
    ),
    ("max_outside_at_once", "max outside at once"),
    ("boundary_exits", "boundary exits, travelling"),
    ("exits_boundary_moved", "exits: boundary moved over agent"),
    ("exits_walked_out", "exits: agent walked out"),
    ("exits_between_samples", "CC exits between samples"),
    ("exits_force_gap", "CC exits in a force gap"),
    (
        "outside_travelling_agent_s",
        "agent-seconds outside, travelling",
    ),
    ("order_mean", "order parameter, travelling (mean)"),
    ("spacing_cv_mean", "spacing CV, travelling (mean)"),
    ("area_ratio_mean", "area ratio (mean)"),
    (
        "shape_error_mean_m",
        "shape error after rigid fit, travelling (mean, m)",
    ),
    (
        "shape_error_max_m",
        "shape error after rigid fit, travelling (max, m)",
    ),
    (
        "gyration_mean_m",
        "radius of gyration, travelling (mean, m)",
    ),
    ("gyration_ratio_mean", "radius of gyration / nominal (mean)"),
    ("components_mean", "components under r_c, travelling (mean)"),
    ("components_max", "components under r_c (max)"),
    ("split_fraction", "time split, fraction of travel"),
    (
        "stopped_fraction",
        "agent-steps stopped off goal (fraction)",
    ),
    ("accel_p99_mps2", "acceleration p99 (m/s²)"),
    (
        "angular_accel_p99_radps2",
        "angular acceleration p99 (rad/s²)",
    ),
    ("path_ratio_mean", "path length / route length (mean)"),
    (
        "waiting_fraction",
        "agent-steps waiting for another group (fraction)",
    ),
    (
        "interpenetration_agent_s",
        "agent-seconds inside the hull of another group",
    ),
    ("crossing_front_max_m", "LS crossing offset, front (max, m)"),
    ("crossing_rear_max_m", "LS crossing offset, rear (max, m)"),
    ("step_mean_ms", "compute per step (ms)"),
];

/// The metrics of the paired comparisons, in order (a subset of
/// [`TABLE_METRICS`]: outcome measures, not compute time or counts of a
/// cause).
pub const PAIRED_METRICS: &[&str] = &[
    "arrival_fraction",
    "time_to_goal_s",
    "arrival_time_median_s",
    "agent_agent_collisions",
    "agent_obstacle_collisions",
    "min_separation_m",
    "min_clearance_m",
    "lost",
    "boundary_exits",
    "outside_travelling_agent_s",
    "order_mean",
    "spacing_cv_mean",
    "shape_error_mean_m",
    "gyration_ratio_mean",
    "components_mean",
    "split_fraction",
    "stopped_fraction",
    "accel_p99_mps2",
    "path_ratio_mean",
];

/// Bootstrap resamples per table cell.
pub const BOOTSTRAP_RESAMPLES: usize = 2000;
/// Confidence level of the table's intervals.
pub const CI_LEVEL: Real = 0.95;
/// Seed of the bootstrap RNG. Each cell draws from its own stream, keyed by
/// a hash of (metric, method), so a cell's interval does not depend on
/// which other methods or metrics are in the table.
pub const BOOTSTRAP_SEED: u64 = 0x5EED_B007_57A7_0001;

/// Statistics of the defined values of one metric for one method.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Stat {
    /// Mean of the defined values (`None` when none is defined).
    pub mean: Option<Real>,
    /// Sample standard deviation (n − 1; 0 for a single value).
    pub std: Option<Real>,
    /// Runs where the metric was defined.
    pub n: usize,
    /// Runs in all.
    pub of: usize,
    /// Lower end of the 95 % percentile-bootstrap confidence interval of
    /// the mean ([`stats::bootstrap_mean_ci`], [`BOOTSTRAP_RESAMPLES`]).
    pub ci_lo: Option<Real>,
    /// Upper end of that interval.
    pub ci_hi: Option<Real>,
}

impl Stat {
    /// The table cell: `mean [lo, hi] (n)`, or `–` when undefined.
    pub fn markdown(&self) -> String {
        match (self.mean, self.ci_lo, self.ci_hi) {
            (Some(m), Some(lo), Some(hi)) => format!(
                "{} [{}, {}] ({})",
                fmt_num(m),
                fmt_num(lo),
                fmt_num(hi),
                self.n
            ),
            _ => "–".into(),
        }
    }
}

/// [`stat_in_stream`] with stream 0.
pub fn stat(values: &[Option<Real>]) -> Stat {
    stat_in_stream(values, 0)
}

/// Mean, sample standard deviation and bootstrap confidence interval over
/// the values that are defined (and finite), the bootstrap drawing from
/// `Rng::stream(BOOTSTRAP_SEED, stream)`.
pub fn stat_in_stream(values: &[Option<Real>], stream: u64) -> Stat {
    let xs: Vec<Real> = values
        .iter()
        .flatten()
        .copied()
        .filter(|x| x.is_finite())
        .collect();
    let ms = stats::mean_sd(&xs);
    let mut rng = Rng::stream(BOOTSTRAP_SEED, stream);
    let ci = stats::bootstrap_mean_ci(&xs, BOOTSTRAP_RESAMPLES, CI_LEVEL, &mut rng);
    Stat {
        mean: ms.map(|m| m.0),
        std: ms.map(|m| m.1),
        n: xs.len(),
        of: values.len(),
        ci_lo: ci.map(|c| c.0),
        ci_hi: ci.map(|c| c.1),
    }
}

/// The bootstrap stream of a table cell: FNV-1a of `metric`, a 0 byte and
/// `method`.
pub fn cell_stream(metric: &str, method: &str) -> u64 {
    let mut h = Fnv1a::default();
    h.write(metric.as_bytes());
    h.write(&[0]);
    h.write(method.as_bytes());
    h.0
}

/// One metric of one run as a number (`None` for null or non-numeric).
/// `g<i>.<key>` reads group i's [`GroupMetrics`](crate::metrics::GroupMetrics).
pub fn metric_value(m: &RunMetrics, key: &str) -> Option<Real> {
    if let Some((g, k)) = group_key(key) {
        let v = serde_json::to_value(m.groups.get(g)?).ok()?;
        return v.get(k)?.as_f64();
    }
    serde_json::to_value(m).ok()?.get(key)?.as_f64()
}

/// `(i, key)` of a per-group key `g<i>.<key>`.
fn group_key(key: &str) -> Option<(usize, &str)> {
    let (g, k) = key.strip_prefix('g')?.split_once('.')?;
    Some((g.parse().ok()?, k))
}

/// The per-group metrics the comparison table shows for scenarios with
/// more than one group, with their labels.
pub const GROUP_TABLE_METRICS: &[(&str, &str)] = &[
    ("arrival_fraction", "arrival fraction"),
    ("time_to_goal_s", "time to goal (s)"),
    ("agent_agent_collisions", "agent–agent collisions"),
    (
        "collisions_with_other_groups",
        "collisions with other groups",
    ),
    ("agent_obstacle_collisions", "agent–obstacle collisions"),
    ("order_mean", "order parameter, travelling (mean)"),
    (
        "outside_travelling_agent_s",
        "agent-seconds outside boundary, travelling",
    ),
    (
        "shape_error_mean_m",
        "shape error after rigid fit (mean, m)",
    ),
    ("gyration_mean_m", "radius of gyration (mean, m)"),
    ("components_mean", "components under r_c (mean)"),
    ("split_fraction", "time split, fraction of travel"),
    (
        "stopped_fraction",
        "agent-steps stopped off goal (fraction)",
    ),
    ("accel_p99_mps2", "acceleration p99 (m/s²)"),
    ("path_ratio_mean", "path length / route length (mean)"),
    (
        "waiting_s",
        "time lost waiting for another group (s per agent)",
    ),
    (
        "intruders_agent_s",
        "agent-seconds of other groups inside its hull",
    ),
    (
        "interpenetrated_s",
        "time with another group inside its hull (s)",
    ),
];

/// Aggregated table: for each metric of [`TABLE_METRICS`], one [`Stat`] per method.
#[derive(Clone, Debug, Serialize)]
pub struct Table {
    /// Method names, column order.
    pub methods: Vec<String>,
    /// (metric key, label, stats per method).
    pub rows: Vec<(String, String, Vec<Stat>)>,
}

/// Aggregates runs per method.
/// With more than one group, rows `g<i>: …` per group follow the run's.
pub fn aggregate(methods: &[String], runs: &[RunRecord]) -> Table {
    let groups = runs
        .iter()
        .map(|r| r.metrics.groups.len())
        .max()
        .unwrap_or(0);
    let mut metrics: Vec<(String, String)> = TABLE_METRICS
        .iter()
        .map(|&(k, l)| (k.to_string(), l.to_string()))
        .collect();
    if groups > 1 {
        for g in 0..groups {
            for &(k, l) in GROUP_TABLE_METRICS {
                metrics.push((format!("g{g}.{k}"), format!("group g{g}: {l}")));
            }
        }
    }
    let rows = metrics
        .iter()
        .map(|(key, label)| {
            let stats = methods
                .iter()
                .map(|m| {
                    let vals: Vec<Option<Real>> = runs
                        .iter()
                        .filter(|r| &r.method == m)
                        .map(|r| metric_value(&r.metrics, key))
                        .collect();
                    stat_in_stream(&vals, cell_stream(key, m))
                })
                .collect();
            (key.clone(), label.clone(), stats)
        })
        .collect();
    Table {
        methods: methods.to_vec(),
        rows,
    }
}

/// A run's metrics as (column, value) pairs in field order, each group's
/// as `g<i>.<key>`: the columns of `runs.csv`.
pub fn flat_metrics(m: &RunMetrics) -> Vec<(String, serde_json::Value)> {
    let mut out = Vec::new();
    let v = serde_json::to_value(m).unwrap_or_default();
    let mut groups = None;
    for (k, x) in v.as_object().into_iter().flatten() {
        if k == "groups" {
            groups = Some(x);
        } else {
            out.push((k.clone(), x.clone()));
        }
    }
    if let Some(serde_json::Value::Array(groups)) = groups {
        for (i, g) in groups.iter().enumerate() {
            for (k, x) in g.as_object().into_iter().flatten() {
                out.push((format!("g{i}.{k}"), x.clone()));
            }
        }
    }
    out
}

/// The keys of [`TABLE_METRICS`].
pub fn metric_keys() -> Vec<&'static str> {
    TABLE_METRICS.iter().map(|m| m.0).collect()
}

/// The label of metric `key` (`g<i>.<key>` as `group g<i>: label`), or
/// the key itself.
pub fn metric_label(key: &str) -> String {
    if let Some((g, k)) = group_key(key) {
        let l = GROUP_TABLE_METRICS
            .iter()
            .find(|m| m.0 == k)
            .map_or(k, |m| m.1);
        return format!("group g{g}: {l}");
    }
    TABLE_METRICS
        .iter()
        .find(|m| m.0 == key)
        .map_or_else(|| key.to_string(), |m| m.1.to_string())
}

/// A number as the tables print it (4 significant figures or so).
pub(crate) fn fmt_num(x: Real) -> String {
    let a = x.abs();
    if a == 0.0 {
        "0".into()
    } else if a >= 100.0 {
        format!("{x:.1}")
    } else if a >= 1.0 {
        format!("{x:.2}")
    } else {
        format!("{x:.3}")
    }
}

impl Table {
    /// Puts each group's name in its rows' labels: `group g1 (north): …`
    /// (a name that is just `gK` adds nothing and is left out).
    pub fn name_groups(&mut self, names: &[String]) {
        for (key, label, _) in &mut self.rows {
            let Some((g, _)) = group_key(key) else {
                continue;
            };
            let Some(name) = names.get(g).filter(|n| **n != format!("g{g}")) else {
                continue;
            };
            let prefix = format!("group g{g}:");
            if let Some(rest) = label.strip_prefix(&prefix) {
                *label = format!("group g{g} ({name}):{rest}");
            }
        }
    }

    /// The table as Markdown: one row per metric, one column per method,
    /// cells `mean [lo, hi] (n)`: the mean, its 95 % bootstrap confidence
    /// interval and the number of runs that define the metric.
    pub fn to_markdown(&self) -> String {
        let mut s = String::from("| metric |");
        for m in &self.methods {
            s.push_str(&format!(" {m} |"));
        }
        s.push_str("\n|---|");
        for _ in &self.methods {
            s.push_str("---|");
        }
        s.push('\n');
        for (_, label, stats) in &self.rows {
            if stats.iter().all(|st| st.n == 0) {
                continue;
            }
            s.push_str(&format!("| {label} |"));
            for st in stats {
                s.push_str(&format!(" {} |", st.markdown()));
            }
            s.push('\n');
        }
        s
    }

    /// The table as CSV: `metric,method,mean,std,n,of,ci_lo,ci_hi` (an
    /// undefined value is an empty cell).
    pub fn to_csv(&self) -> String {
        let mut s = String::from("metric,method,mean,std,n,of,ci_lo,ci_hi\n");
        for (key, _, stats) in &self.rows {
            for (m, st) in self.methods.iter().zip(stats) {
                s.push_str(&format!(
                    "{key},{m},{},{},{},{},{},{}\n",
                    cell(st.mean),
                    cell(st.std),
                    st.n,
                    st.of,
                    cell(st.ci_lo),
                    cell(st.ci_hi)
                ));
            }
        }
        s
    }
}

/// A number at [`SIGNIFICANT_DIGITS`](crate::output::numbers::SIGNIFICANT_DIGITS)
/// (means, deviations, intervals, p-values), or an empty cell.
fn cell(x: Option<Real>) -> String {
    x.map_or(String::new(), |v| {
        crate::output::numbers::round_significant(v).to_string()
    })
}

/// One paired comparison: `method` against `reference` on one metric, over
/// the seeds where both runs define it. Differences are method − reference.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Paired {
    /// Metric key.
    pub metric: String,
    /// Metric label.
    pub label: String,
    /// The method compared.
    pub method: String,
    /// The reference method (the first listed).
    pub reference: String,
    /// Seeds where both runs define the metric.
    pub pairs: usize,
    /// Median of the differences over those seeds (zeros included).
    pub median_diff: Option<Real>,
    /// Wilcoxon signed-rank test (`None`: no non-zero difference).
    pub wilcoxon: Option<stats::Wilcoxon>,
    /// Sign test (`None`: no non-zero difference).
    pub sign: Option<stats::SignTest>,
}

/// Paired comparisons of every method after the first against the first
/// (the reference), for each metric of [`PAIRED_METRICS`], runs matched by
/// seed. Metric-major, then method order.
pub fn paired(methods: &[String], runs: &[RunRecord]) -> Vec<Paired> {
    let mut seeds: Vec<u64> = runs.iter().map(|r| r.seed).collect();
    seeds.sort_unstable();
    seeds.dedup();
    let value = |m: &str, seed: u64, key: &str| {
        runs.iter()
            .find(|r| r.method == m && r.seed == seed)
            .and_then(|r| metric_value(&r.metrics, key))
    };
    paired_by(methods, &seeds, PAIRED_METRICS, value)
}

/// [`paired`] over given seeds and metrics, reading each value from
/// `value(method, seed, metric)` (`None` or non-finite: undefined).
pub fn paired_by(
    methods: &[String],
    seeds: &[u64],
    metrics: &[&str],
    value: impl Fn(&str, u64, &str) -> Option<Real>,
) -> Vec<Paired> {
    let Some(reference) = methods.first() else {
        return Vec::new();
    };
    let value = |m: &str, s: u64, k: &str| value(m, s, k).filter(|x| x.is_finite());
    let mut out = Vec::new();
    for &key in metrics {
        let label = TABLE_METRICS
            .iter()
            .find(|m| m.0 == key)
            .map_or(key, |m| m.1);
        for m in &methods[1..] {
            let diffs: Vec<Real> = seeds
                .iter()
                .filter_map(|&s| Some(value(m, s, key)? - value(reference, s, key)?))
                .collect();
            out.push(Paired {
                metric: key.into(),
                label: label.into(),
                method: m.clone(),
                reference: reference.clone(),
                pairs: diffs.len(),
                median_diff: stats::median(&diffs),
                wilcoxon: stats::wilcoxon_signed_rank(&diffs),
                sign: stats::sign_test(&diffs),
            });
        }
    }
    out
}

fn fmt_p(p: Real) -> String {
    if p < 1e-4 {
        format!("{p:.1e}")
    } else {
        format!("{p:.4}")
    }
}

/// Paired comparisons as Markdown: one row per metric and method, with the
/// pairs, the median difference, the Wilcoxon signed-rank p (marked
/// `exact` or `normal`) and the sign-test p, two-sided. A p-value of `–`
/// means every difference was zero.
pub fn paired_markdown(rows: &[Paired]) -> String {
    let mut s = String::from(
        "| metric | method − reference | pairs | median diff | Wilcoxon p | sign test p (+/−) |\n\
         |---|---|---|---|---|---|\n",
    );
    for r in rows {
        let med = r.median_diff.map_or("–".into(), fmt_num);
        let w = r.wilcoxon.map_or("–".into(), |w| {
            format!(
                "{} ({})",
                fmt_p(w.p),
                if w.exact { "exact" } else { "normal" }
            )
        });
        let sg = r.sign.map_or("–".into(), |t| {
            format!("{} ({}/{})", fmt_p(t.p), t.plus, t.minus)
        });
        s.push_str(&format!(
            "| {} | {} − {} | {} | {med} | {w} | {sg} |\n",
            r.label, r.method, r.reference, r.pairs
        ));
    }
    s
}

/// Paired comparisons as CSV: `metric,method,reference,pairs,median_diff,
/// nonzero,w_plus,wilcoxon_p,wilcoxon_exact,sign_plus,sign_minus,sign_p`
/// (empty cells when undefined).
pub fn paired_csv(rows: &[Paired]) -> String {
    let mut s = String::from(
        "metric,method,reference,pairs,median_diff,nonzero,w_plus,wilcoxon_p,wilcoxon_exact,\
         sign_plus,sign_minus,sign_p\n",
    );
    for r in rows {
        let w = r.wilcoxon;
        let t = r.sign;
        s.push_str(&format!(
            "{},{},{},{},{},{},{},{},{},{},{},{}\n",
            r.metric,
            r.method,
            r.reference,
            r.pairs,
            cell(r.median_diff),
            w.map_or(0, |w| w.n),
            cell(w.map(|w| w.w_plus)),
            cell(w.map(|w| w.p)),
            w.map_or(String::new(), |w| w.exact.to_string()),
            t.map_or(0, |t| t.plus),
            t.map_or(0, |t| t.minus),
            cell(t.map(|t| t.p)),
        ));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn group_rows_are_labelled_with_the_groups_names() {
        let stat = Stat {
            mean: None,
            std: None,
            n: 0,
            of: 0,
            ci_lo: None,
            ci_hi: None,
        };
        let mut t = Table {
            methods: vec!["frf".into()],
            rows: vec![
                (
                    "arrival_fraction".into(),
                    "arrival fraction".into(),
                    vec![stat],
                ),
                ("g0.order_mean".into(), "group g0: order".into(), vec![stat]),
                ("g1.order_mean".into(), "group g1: order".into(), vec![stat]),
            ],
        };
        t.name_groups(&["g0".into(), "north".into()]);
        let labels: Vec<&str> = t.rows.iter().map(|r| r.1.as_str()).collect();
        assert_eq!(
            labels,
            [
                "arrival fraction",
                "group g0: order",
                "group g1 (north): order"
            ]
        );
    }

    #[test]
    fn stat_is_sample_mean_and_std_over_defined_values() {
        let s = stat(&[Some(1.0), Some(3.0), None, Some(5.0)]);
        assert_eq!(s.mean, Some(3.0));
        assert_eq!(s.std, Some(2.0));
        assert_eq!((s.n, s.of), (3, 4));
        let one = stat(&[Some(7.0)]);
        assert_eq!((one.mean, one.std), (Some(7.0), Some(0.0)));
        assert_eq!(stat(&[None, None]).mean, None);
    }

    #[test]
    fn paired_tests_match_seeds_and_skip_undefined_pairs() {
        let methods: Vec<String> = vec!["ref".into(), "b".into()];
        let seeds: Vec<u64> = (1..=6).collect();
        // b beats ref by s on seed s, except seed 4 where b is undefined.
        let value = |m: &str, s: u64, _k: &str| match (m, s) {
            ("b", 4) => None,
            ("b", _) => Some(10.0 + s as Real),
            _ => Some(10.0),
        };
        let rows = paired_by(&methods, &seeds, &["x"], value);
        assert_eq!(rows.len(), 1);
        let r = &rows[0];
        assert_eq!(
            (r.pairs, r.method.as_str(), r.reference.as_str()),
            (5, "b", "ref")
        );
        // Differences 1, 2, 3, 5, 6: median 3; all positive, W⁺ = 15,
        // exact p = 2/32; sign test 5/0, p = 2/32.
        assert_eq!(r.median_diff, Some(3.0));
        let w = r.wilcoxon.unwrap();
        assert_eq!((w.n, w.w_plus, w.exact), (5, 15.0, true));
        assert_eq!(w.p, 0.0625);
        assert_eq!(r.sign.unwrap().p, 0.0625);
        let md = paired_markdown(&rows);
        assert!(
            md.contains("| x | b − ref | 5 | 3.00 | 0.0625 (exact) | 0.0625 (5/0) |"),
            "{md}"
        );
        let csv = paired_csv(&rows);
        assert!(
            csv.ends_with("x,b,ref,5,3,5,15,0.0625,true,5,0,0.0625\n"),
            "{csv}"
        );
        // Identical methods: no non-zero difference, no test.
        let same = paired_by(&methods, &seeds, &["x"], |_, _, _| Some(1.0));
        assert_eq!(
            (same[0].pairs, same[0].wilcoxon, same[0].sign),
            (6, None, None)
        );
        assert!(paired_markdown(&same).contains("| 0 | – | – |"));
    }

    #[test]
    fn table_intervals_are_reproducible_per_cell() {
        let vals: Vec<Option<Real>> = (0..8).map(|k| Some((k * k) as Real)).collect();
        let a = stat_in_stream(&vals, cell_stream("m", "x"));
        assert_eq!(a, stat_in_stream(&vals, cell_stream("m", "x")));
        let (lo, hi) = (a.ci_lo.unwrap(), a.ci_hi.unwrap());
        assert!(lo < a.mean.unwrap() && a.mean.unwrap() < hi);
        assert_ne!(cell_stream("m", "x"), cell_stream("mx", ""));
    }

    #[test]
    fn markdown_cells_show_partial_counts() {
        let t = Table {
            methods: vec!["a".into(), "b".into()],
            rows: vec![(
                "x".into(),
                "x (s)".into(),
                vec![stat(&[Some(1.0), Some(2.0)]), stat(&[Some(10.0), None])],
            )],
        };
        let md = t.to_markdown();
        let a = &t.rows[0].2[0];
        let (lo, hi) = (a.ci_lo.unwrap(), a.ci_hi.unwrap());
        // Resamples of {1, 2} have means 1, 1.5 or 2.
        assert!(lo == 1.0 && hi == 2.0, "{lo} {hi}");
        assert!(
            md.contains("| x (s) | 1.50 [1.00, 2.00] (2) | 10.00 [10.00, 10.00] (1) |"),
            "{md}"
        );
        assert!(
            t.to_csv().contains("x,b,10,0,1,2,10,10\n"),
            "{}",
            t.to_csv()
        );
    }
}

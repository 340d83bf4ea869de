//! Experiments: many runs of one scenario over methods × seeds, and their
//! aggregation into mean ± standard deviation per metric and method.
//!
//! This is the library side of `flockform compare`, and what a sweep driver
//! (Python, Slurm) calls: [`run_one`] is a pure function of a scenario, and
//! [`compare`] runs a grid of them in parallel with results in a fixed order
//! (method-major, then seed), whatever the thread count.

pub mod stats;

use crate::math::Real;
use crate::metrics::{MetricsCollector, RunMetrics};
use crate::scenario::Scenario;
use rayon::prelude::*;
use serde::Serialize;

/// One finished run.
#[derive(Clone, Debug, Serialize)]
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

/// Runs one (validated) scenario to its end and measures it. Steps run
/// serially: parallelism comes from running many scenarios at once.
pub fn run_one(sc: &Scenario) -> RunRecord {
    let mut sim = sc.build();
    sim.set_parallel_threshold(usize::MAX);
    let mut collector = MetricsCollector::default();
    sim.run(|s| collector.observe(s));
    RunRecord {
        method: sc.method.name.clone(),
        seed: sc.seed,
        state_hash: format!("{:016x}", sim.state_hash()),
        metrics: collector.finish(&sim),
    }
}

/// Runs every (method, seed) pair; `make(method, seed)` supplies each
/// scenario (so generated content can follow the seed), `done` is called
/// once per finished run (for a progress bar; from worker threads).
pub fn compare<F, D>(methods: &[String], seeds: &[u64], make: F, done: D) -> Vec<RunRecord>
where
    F: Fn(&str, u64) -> Scenario + Sync,
    D: Fn() + Sync,
{
    let jobs: Vec<(usize, u64)> = (0..methods.len())
        .flat_map(|m| seeds.iter().map(move |&s| (m, s)))
        .collect();
    jobs.par_iter()
        .map(|&(m, s)| {
            let r = run_one(&make(&methods[m], s));
            done();
            r
        })
        .collect()
}

/// The metrics the comparison table shows, in order, with their labels.
pub const TABLE_METRICS: &[(&str, &str)] = &[
    ("arrival_fraction", "arrival fraction"),
    ("time_to_goal_s", "time to goal (s)"),
    ("agent_agent_collisions", "agent–agent collisions"),
    ("agent_obstacle_collisions", "agent–obstacle collisions"),
    ("min_separation_m", "min separation (m)"),
    ("min_clearance_m", "min clearance (m)"),
    ("entrapped_at_end", "entrapped at end"),
    (
        "agent_steps_outside_boundary",
        "agent-steps outside boundary",
    ),
    ("max_outside_at_once", "max outside at once"),
    ("order_mean", "order parameter (mean)"),
    ("spacing_cv_mean", "spacing CV (mean)"),
    ("area_ratio_mean", "area ratio (mean)"),
    ("crossing_front_max_m", "LS crossing offset, front (max, m)"),
    ("crossing_rear_max_m", "LS crossing offset, rear (max, m)"),
    ("step_mean_ms", "compute per step (ms)"),
];

/// Mean, standard deviation and count of the defined values of one metric
/// for one method.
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
}

/// Mean ± sample standard deviation over the values that are defined.
pub fn stat(values: &[Option<Real>]) -> Stat {
    let xs: Vec<Real> = values
        .iter()
        .flatten()
        .copied()
        .filter(|x| x.is_finite())
        .collect();
    let n = xs.len();
    if n == 0 {
        return Stat {
            mean: None,
            std: None,
            n,
            of: values.len(),
        };
    }
    let mean = xs.iter().sum::<Real>() / n as Real;
    let var = if n > 1 {
        xs.iter().map(|x| (x - mean).powi(2)).sum::<Real>() / (n - 1) as Real
    } else {
        0.0
    };
    Stat {
        mean: Some(mean),
        std: Some(var.sqrt()),
        n,
        of: values.len(),
    }
}

/// One metric of one run as a number (`None` for null or non-numeric).
pub fn metric_value(m: &RunMetrics, key: &str) -> Option<Real> {
    serde_json::to_value(m).ok()?.get(key)?.as_f64()
}

/// Aggregated table: for each metric of [`TABLE_METRICS`], one [`Stat`] per method.
#[derive(Clone, Debug, Serialize)]
pub struct Table {
    /// Method names, column order.
    pub methods: Vec<String>,
    /// (metric key, label, stats per method).
    pub rows: Vec<(String, String, Vec<Stat>)>,
}

/// Aggregates runs per method.
pub fn aggregate(methods: &[String], runs: &[RunRecord]) -> Table {
    let rows = TABLE_METRICS
        .iter()
        .map(|&(key, label)| {
            let stats = methods
                .iter()
                .map(|m| {
                    let vals: Vec<Option<Real>> = runs
                        .iter()
                        .filter(|r| &r.method == m)
                        .map(|r| metric_value(&r.metrics, key))
                        .collect();
                    stat(&vals)
                })
                .collect();
            (key.to_string(), label.to_string(), stats)
        })
        .collect();
    Table {
        methods: methods.to_vec(),
        rows,
    }
}

fn fmt_num(x: Real) -> String {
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
    /// The table as Markdown: one row per metric, one column per method,
    /// cells `mean ± std` (with `(k/n)` when only k of n runs define it).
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
                let cell = match (st.mean, st.std) {
                    (Some(m), Some(d)) => {
                        let mut c = format!("{} ± {}", fmt_num(m), fmt_num(d));
                        if st.n < st.of {
                            c.push_str(&format!(" ({}/{})", st.n, st.of));
                        }
                        c
                    }
                    _ => "–".into(),
                };
                s.push_str(&format!(" {cell} |"));
            }
            s.push('\n');
        }
        s
    }

    /// The table as CSV: `metric,method,mean,std,n,of`.
    pub fn to_csv(&self) -> String {
        let mut s = String::from("metric,method,mean,std,n,of\n");
        for (key, _, stats) in &self.rows {
            for (m, st) in self.methods.iter().zip(stats) {
                let f = |x: Option<Real>| x.map_or(String::new(), |v| v.to_string());
                s.push_str(&format!(
                    "{key},{m},{},{},{},{}\n",
                    f(st.mean),
                    f(st.std),
                    st.n,
                    st.of
                ));
            }
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
        assert!(
            md.contains("| x (s) | 1.50 ± 0.707 | 10.00 ± 0 (1/2) |"),
            "{md}"
        );
        assert!(t.to_csv().contains("x,b,10,0,1,2"));
    }
}

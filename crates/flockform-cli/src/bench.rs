//! `flockform bench`: the fixed workloads (each configuration in a child
//! process of its own, so its peak memory is its own), or one scenario.

use crate::BadInput;
use anyhow::Context;
use flockform::bench::{self, Measurement, WORKLOADS};
use flockform::scenario::Scenario;

/// What `bench` was asked for.
pub struct Args {
    /// A scenario to benchmark instead of the fixed workloads.
    pub scenario: Option<Scenario>,
    /// What the scenario's check built (world and routes), reused by every
    /// thread count's build.
    pub plan: Option<flockform::scenario::Plan>,
    /// Fixed workloads to run (`None`: all).
    pub workloads: Option<Vec<String>>,
    /// Timed steps (`None`: each workload's own; 400 for a scenario).
    pub steps: Option<u64>,
    /// Thread counts.
    pub threads: Vec<usize>,
    /// Print JSON instead of the table.
    pub json: bool,
    /// Run exactly one workload at one thread count and print its JSON row
    /// (how the parent runs each configuration).
    pub child: bool,
}

fn pool(threads: usize) -> anyhow::Result<rayon::ThreadPool> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .context("starting worker threads")
}

/// Runs the benchmark.
pub fn run(a: Args) -> anyhow::Result<()> {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let mut rows: Vec<Measurement> = Vec::new();
    if let Some(sc) = &a.scenario {
        let steps = a.steps.unwrap_or(400);
        if !a.json {
            say!(
                "bench: {} with {}, {} agents, {} steps (machine: {} cores)",
                sc.name,
                sc.method_label(),
                sc.total_agents(),
                steps,
                cores
            );
        }
        for &t in &a.threads {
            let m = pool(t)?.install(|| -> anyhow::Result<_> {
                let built = match &a.plan {
                    Some(plan) => sc.build_planned(plan),
                    None => sc.build(),
                };
                let mut sim = built.map_err(|e| BadInput(e.to_string()))?;
                Ok(bench::measure(&sc.name, &mut sim, 0, steps, t))
            })?;
            rows.push(m);
        }
    } else {
        let names: Vec<String> = a
            .workloads
            .clone()
            .unwrap_or_else(|| WORKLOADS.iter().map(|s| s.to_string()).collect());
        for n in &names {
            if bench::workload(n, None).is_none() {
                return Err(BadInput(format!(
                    "--workload {n}: no such workload\n  hint: the workloads are {}",
                    WORKLOADS.join(", ")
                ))
                .into());
            }
        }
        if a.child {
            let (Some(name), [t]) = (names.first(), a.threads.as_slice()) else {
                anyhow::bail!("a child runs one workload at one thread count");
            };
            let w = bench::workload(name, a.steps).expect("checked above");
            let m = pool(*t)?.install(|| -> anyhow::Result<_> {
                let mut sim = w.scenario.build()?;
                Ok(bench::measure(w.name, &mut sim, w.warmup, w.steps, *t))
            })?;
            say!("{}", serde_json::to_string(&m)?);
            return Ok(());
        }
        if !a.json {
            say!(
                "bench: {} (machine: {} cores; each configuration in its own process)",
                names.join(", "),
                cores
            );
        }
        let exe = std::env::current_exe().context("finding the flockform executable")?;
        for n in &names {
            for &t in &a.threads {
                let mut cmd = std::process::Command::new(&exe);
                cmd.args(["bench", "--child", "--workload", n, "--threads"])
                    .arg(t.to_string());
                if let Some(s) = a.steps {
                    cmd.arg("--steps").arg(s.to_string());
                }
                let out = cmd.output().context("running a benchmark child")?;
                if !out.status.success() {
                    anyhow::bail!(
                        "benchmark {n} at {t} threads failed: {}",
                        String::from_utf8_lossy(&out.stderr)
                    );
                }
                let m: Measurement = serde_json::from_slice(&out.stdout)
                    .context("reading a benchmark child's result")?;
                if !a.json {
                    print_row(&m, rows.iter().find(|r| r.workload == m.workload))?;
                }
                rows.push(m);
            }
        }
    }
    if a.json {
        say!("{}", serde_json::to_string_pretty(&rows)?);
    } else if a.scenario.is_some() {
        for m in &rows {
            print_row(m, rows.first())?;
        }
    }
    for m in &rows {
        if let Some(b) = rows.iter().find(|r| r.workload == m.workload)
            && b.state_hash != m.state_hash
        {
            anyhow::bail!(
                "{}: thread count {} changed the result: determinism is broken",
                m.workload,
                m.threads
            );
        }
    }
    Ok(())
}

fn print_row(m: &Measurement, base: Option<&Measurement>) -> anyhow::Result<()> {
    let speedup = base.map_or(1.0, |b| b.seconds / m.seconds);
    let same = base.is_none_or(|b| b.state_hash == m.state_hash);
    say!(
        "  {:<11} {:>7} agents  threads {:>2}  {:>6} steps  {:8.3} ms/step  {:>11.0} agent-steps/s  {:8.1} ns/agent-step  x{:<8.1} real time  peak {:>7.1} MiB ({:>6.0} B/agent)  speed-up x{:.2}  poses {}",
        m.workload,
        m.agents,
        m.threads,
        m.steps,
        1e3 * m.seconds / m.steps as f64,
        m.agent_steps_per_s,
        m.ns_per_agent_step,
        m.real_time_factor,
        m.peak_rss_bytes.unwrap_or(0) as f64 / (1 << 20) as f64,
        m.peak_rss_per_agent.unwrap_or(0.0),
        speedup,
        if same { "identical" } else { "DIFFERENT" }
    );
    Ok(())
}

//! Benchmark workloads and their measurement: the library side of
//! `flockform bench` (docs/PERFORMANCE.md). Timing is instrumentation only:
//! nothing here feeds back into a simulation.

use crate::scenario::{self, Scenario};
use crate::sim::Simulation;
use serde::{Deserialize, Serialize};

/// One of the fixed workloads `flockform bench` runs.
#[derive(Clone, Debug)]
pub struct Workload {
    /// Short name (`tunnel`, `swarm-1k`, …).
    pub name: &'static str,
    /// What it is.
    pub description: String,
    /// Steps stepped (untimed) before the timed ones.
    pub warmup: u64,
    /// Steps timed.
    pub steps: u64,
    /// The scenario it runs.
    pub scenario: Scenario,
}

/// Names of the fixed workloads, in the order they run.
pub const WORKLOADS: &[&str] = &["tunnel", "swarm-1k", "swarm-10k", "swarm-100k"];

/// A fixed workload by name; `steps` overrides its timed step count (the
/// warm-up stays a quarter of it).
pub fn workload(name: &str, steps: Option<u64>) -> Option<Workload> {
    let (description, default_steps, scenario) = match name {
        "tunnel" => {
            let (sc, _) = scenario::load("tunnel").ok()?;
            (
                "the default scenario: 15 agents, mdrrf-ls, the paper's tunnel".to_string(),
                2000,
                sc,
            )
        }
        "swarm-1k" => swarm_workload(20, 50, 400),
        "swarm-10k" => swarm_workload(200, 50, 60),
        "swarm-100k" => swarm_workload(2000, 50, 12),
        _ => return None,
    };
    let steps = steps.unwrap_or(default_steps).max(1);
    Some(Workload {
        name: WORKLOADS.iter().copied().find(|w| *w == name)?,
        description,
        warmup: steps / 4,
        steps,
        scenario,
    })
}

fn swarm_workload(k: usize, m: usize, steps: u64) -> (String, u64, Scenario) {
    (
        format!(
            "swarm --param formations={k} per_formation={m}: {} mdrrf-ls agents, 32 rays each, lanes of opposing streams among posts",
            k * m
        ),
        steps,
        swarm_scenario(k, m),
    )
}

/// The built-in `swarm` generator with `k` formations of `m` agents (seed 1).
pub fn swarm_scenario(k: usize, m: usize) -> Scenario {
    let params = [
        ("formations".to_string(), k.to_string()),
        ("per_formation".to_string(), m.to_string()),
    ];
    scenario::generate("swarm", &params, 1).expect("the swarm generator takes these")
}

/// What one timed run of a workload measured.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Measurement {
    /// Workload (or scenario) name.
    pub workload: String,
    /// Worker threads.
    pub threads: usize,
    /// Agents.
    pub agents: usize,
    /// Steps timed.
    pub steps: u64,
    /// Wall-clock seconds of the timed steps.
    pub seconds: f64,
    /// Agent-steps per second.
    pub agent_steps_per_s: f64,
    /// Nanoseconds per agent-step.
    pub ns_per_agent_step: f64,
    /// Simulated time over wall time.
    pub real_time_factor: f64,
    /// Peak resident memory of the process, bytes (`None` where the
    /// system does not say).
    pub peak_rss_bytes: Option<u64>,
    /// Peak resident memory per agent, bytes.
    pub peak_rss_per_agent: Option<f64>,
    /// Hash of every pose's bits after the run (equal at every thread count).
    pub state_hash: String,
}

/// Steps `sim` `warmup` times untimed, then `steps` times timed; with more
/// than one thread the parallel path is forced. Runs on the current rayon
/// pool (install one to choose the thread count).
pub fn measure(
    name: &str,
    sim: &mut Simulation,
    warmup: u64,
    steps: u64,
    threads: usize,
) -> Measurement {
    sim.set_parallel_threshold(if threads > 1 { 0 } else { usize::MAX });
    for _ in 0..warmup {
        sim.step();
    }
    let clock = std::time::Instant::now();
    for _ in 0..steps {
        sim.step();
    }
    let seconds = clock.elapsed().as_secs_f64().max(1e-12);
    let agents = sim.poses().len();
    let agent_steps = (agents as u64 * steps) as f64;
    let peak = peak_rss_bytes();
    Measurement {
        workload: name.to_string(),
        threads,
        agents,
        steps,
        seconds,
        agent_steps_per_s: agent_steps / seconds,
        ns_per_agent_step: 1e9 * seconds / agent_steps.max(1.0),
        real_time_factor: steps as f64 * sim.dt() / seconds,
        peak_rss_bytes: peak,
        peak_rss_per_agent: peak.map(|b| b as f64 / agents.max(1) as f64),
        state_hash: format!("{:016x}", sim.state_hash()),
    }
}

/// Peak resident memory of this process so far (`VmHWM`), bytes; `None`
/// off Linux.
pub fn peak_rss_bytes() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

"""Stepping from Python against `flockform bench`, in one run.

    FLOCKFORM_BIN=target/release/flockform python python/bench/bench_step.py [--rounds R]

1. Step cost: the `swarm-1k` workload (20 formations of 50 MDRRF-LS
   agents, seed 1) on one thread. `flockform bench --workload swarm-1k
   --threads 1` times 400 steps after 100 of warm-up; here the same scene
   is built with `build(serial=True, measure=False)` (the bench's bare
   step: no metrics collector) and stepped with `sim.step(100)` 4 times
   after the same warm-up. Alternating rounds; the medians' ratio is
   printed, and the final state hashes are compared (the same steps must
   give the same bits).
2. `sim.state()` at 10,000 agents (`swarm`, 200 formations of 50): the
   median time of one call over 200 calls.

Prints one JSON object (the figures of docs/PERFORMANCE.md) to stdout.
"""

import argparse
import json
import os
import statistics
import subprocess
import time
from pathlib import Path

import flockform

ROOT = Path(__file__).resolve().parents[2]
BIN = Path(os.environ.get("FLOCKFORM_BIN", ROOT / "target" / "release" / "flockform"))


def cli_bench():
    r = subprocess.run(
        [str(BIN), "bench", "--workload", "swarm-1k", "--threads", "1", "--json"],
        capture_output=True,
        text=True,
        check=True,
    )
    rows = json.loads(r.stdout)
    row = rows[0] if isinstance(rows, list) else rows
    return row["ns_per_agent_step"], row["state_hash"], row["agents"], row["steps"]


def python_bench(steps=400, chunk=100):
    s = flockform.Scenario.builtin("swarm", params={"formations": 20, "per_formation": 50}, seed=1)
    sim = s.build(serial=True, measure=False)
    sim.step(steps // 4)
    t0 = time.perf_counter()
    for _ in range(steps // chunk):
        sim.step(chunk)
    dt = time.perf_counter() - t0
    return dt / (steps * sim.agents) * 1e9, sim.state_hash, sim.agents


def state_bench(calls=200):
    s = flockform.Scenario.builtin("swarm", params={"formations": 200, "per_formation": 50}, seed=1)
    sim = s.build(measure=False)
    sim.step(2)
    times = []
    for _ in range(calls):
        t0 = time.perf_counter()
        st = sim.state()
        times.append(time.perf_counter() - t0)
    assert st["x"].shape == (sim.agents,)
    return statistics.median(times) * 1e3, sim.agents


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--rounds", type=int, default=3, help="alternating rounds of each (default 3)")
    args = ap.parse_args()
    cli_ns, py_ns = [], []
    for _ in range(args.rounds):
        ns, cli_hash, agents, steps = cli_bench()
        cli_ns.append(ns)
        ns, py_hash, py_agents = python_bench(steps=steps)
        py_ns.append(ns)
        assert py_agents == agents, (py_agents, agents)
        assert py_hash == cli_hash, f"Python's steps gave {py_hash}, the bench's {cli_hash}"
    state_ms, state_agents = state_bench()
    out = {
        "workload": "swarm-1k, 1 thread",
        "agents": agents,
        "cli_ns_per_agent_step": cli_ns,
        "python_ns_per_agent_step": py_ns,
        "python_over_cli_median": statistics.median(py_ns) / statistics.median(cli_ns),
        "same_state_hash": True,
        "state_ms_median": state_ms,
        "state_agents": state_agents,
    }
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()

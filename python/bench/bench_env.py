"""Throughput of flockform.env.VectorEnv (and of VMAS where it installs).

    python python/bench/bench_env.py [--copies 64] [--steps 300] [--rounds 5]

- flockform: `VectorEnv("tunnel", copies, threads=1)` (15 MDRRF-LS robots
  per copy) stepped with uniformly random actions within the action box;
  each step returns every robot's observation (32 rays + 8 + 5·4
  neighbour values), reward and flags. Agent-steps per second =
  copies × 15 × steps / wall time, observation building and the NumPy
  round trip included. Median of `--rounds` rounds after one warm-up
  round.
- The same with the expert's own commands (`expert_actions()` each step).
- The bare step for scale: the same copies as plain `Simulation`s
  (`build(serial=True, measure=False)`, no observation, no reward)
  stepped with `sim.step(steps)`.
- VMAS (`vmas.make_env("flocking", num_envs=copies, n_agents=15,
  device="cpu")`), when `import vmas` works, stepped with random actions
  in the same run; otherwise reported as not installed.

Prints one JSON object (the figures of docs/PERFORMANCE.md) to stdout.
"""

import argparse
import json
import os
import statistics
import time

import numpy as np

import flockform
from flockform.env import VectorEnv


def flockform_round(venv, steps, rng, expert=False):
    lo, hi = venv.single_action_space.low, venv.single_action_space.high
    shape = (venv.num_envs,) + lo.shape
    clock = time.perf_counter()
    for _ in range(steps):
        a = venv.expert_actions() if expert else rng.uniform(lo, hi, size=shape)
        venv.step(a)
    return time.perf_counter() - clock


def vmas_rounds(copies, agents, steps, rounds):
    try:
        import torch
        import vmas
    except ImportError as e:
        return {"installed": False, "why": str(e)}
    torch.set_num_threads(1)
    env = vmas.make_env("flocking", num_envs=copies, n_agents=agents, device="cpu", continuous_actions=True)
    env.reset()
    times = []
    for r in range(rounds + 1):
        clock = time.perf_counter()
        for _ in range(steps):
            env.step([env.get_random_action(a) for a in env.agents])
        if r:
            times.append(time.perf_counter() - clock)
    med = statistics.median(times)
    return {"installed": True, "median_s": med, "agent_steps_per_s": copies * agents * steps / med}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--copies", type=int, default=64)
    ap.add_argument("--steps", type=int, default=300)
    ap.add_argument("--rounds", type=int, default=5)
    args = ap.parse_args()
    venv = VectorEnv("tunnel", args.copies, threads=1)
    venv.reset(seed=1)
    n = venv.native.agents
    rng = np.random.default_rng(0)
    out = {"copies": args.copies, "agents_per_copy": n, "steps": args.steps, "load_average": os.getloadavg()}
    for kind, expert in (("random", False), ("expert", True)):
        times = []
        for r in range(args.rounds + 1):
            venv.reset(seed=1 + r)
            t = flockform_round(venv, args.steps, rng, expert)
            if r:
                times.append(t)
        med = statistics.median(times)
        out[f"flockform_{kind}"] = {
            "median_s": med,
            "agent_steps_per_s": args.copies * n * args.steps / med,
            "rounds_s": times,
        }
    times = []
    for r in range(args.rounds + 1):
        sims = [
            flockform.Scenario.builtin("tunnel", seed=1 + r * args.copies + b).build(serial=True, measure=False)
            for b in range(args.copies)
        ]
        clock = time.perf_counter()
        for sim in sims:
            sim.step(args.steps)
        if r:
            times.append(time.perf_counter() - clock)
    med = statistics.median(times)
    out["bare_step"] = {"median_s": med, "agent_steps_per_s": args.copies * n * args.steps / med, "rounds_s": times}
    out["vmas"] = vmas_rounds(args.copies, n, args.steps, args.rounds)
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()

"""Behaviour cloning of MDRRF-LS with NumPy only, evaluated against MDRRF-LS
and ORCA on held-out tunnels.

1. Roll out the MDRRF-LS expert on randomised tunnels (generator parameters
   drawn from each seed) in a VectorEnv and record (observation, expert
   command) pairs for every robot still out.
2. Fit a ridge regression from a small feature map of each robot's
   observation (its readings, the reference point MDRRF places for it,
   the look-ahead point) to its (v, ω) command.
3. DAgger: drive the tunnels with the learned policy, label the states it
   visits with the expert's commands (`expert_actions()`), refit.
4. Evaluate the policy, MDRRF-LS and ORCA on held-out seeds with
   `flockform.env.evaluate` (the metrics `compare` reports) and print
   the table.

    python3 -m venv .venv && .venv/bin/pip install "./python[env]"
    .venv/bin/python examples/python/imitation.py [--quick]

It runs in under two minutes on one core of a laptop-class machine
(`--quick`: fewer episodes, for tests).
"""

import argparse
import time

import numpy as np

from flockform import Scenario
from flockform.env import SceneEnv, VectorEnv, evaluate


def features(obs: np.ndarray, rays: int) -> np.ndarray:
    """(agents, dim) observations → (agents, f) features: the raw values;
    the bearing e and distance d of the robot's reference point (what the
    MDRRF planner tracks) with e's sine and cosine, max(cos e, 0) and its
    products with d and with the reference's speed; the same bearing terms
    for the look-ahead point; the nearest reading in each of 8 ray
    sectors; and a constant."""
    r = obs[:, :rays].astype(np.float64)
    aim = obs[:, rays : rays + 2].astype(np.float64)
    ref = obs[:, rays + 4 : rays + 6].astype(np.float64)
    ref_speed = np.hypot(obs[:, rays + 6], obs[:, rays + 7])
    e = np.arctan2(ref[:, 1], ref[:, 0])
    d = np.hypot(ref[:, 0], ref[:, 1])
    ahead = np.maximum(np.cos(e), 0.0)
    ea = np.arctan2(aim[:, 1], aim[:, 0])
    sectors = r.reshape(len(obs), 8, rays // 8).min(axis=2)
    return np.column_stack(
        [
            obs,
            e,
            np.sin(e),
            np.cos(e),
            ahead,
            d,
            np.minimum(d, 0.2) * ahead,
            ref_speed * ahead,
            ea,
            np.sin(ea),
            sectors,
            sectors[:, [0, 7]].min(axis=1) * ahead,
            np.ones(len(obs)),
        ]
    )


class LinearPolicy:
    """(v, ω) = clip(W·features(obs)), W fitted by ridge regression."""

    def __init__(self, rays: int, limits: np.ndarray, ridge: float = 1e-3):
        # One robot type in the tunnel: one (v_max, ω_max) for every row.
        self.v_max, self.w_max = limits[:, 0].max(), limits[:, 1].max()
        self.rays, self.ridge, self.W = rays, ridge, None

    def fit(self, obs: np.ndarray, act: np.ndarray):
        x = features(obs, self.rays)
        a = x.T @ x + self.ridge * len(x) * np.eye(x.shape[1])
        self.W = np.linalg.solve(a, x.T @ act)
        return self

    def __call__(self, obs: np.ndarray, env=None) -> np.ndarray:
        a = features(obs, self.rays) @ self.W
        v = np.clip(a[:, 0], 0.0, self.v_max)
        w = np.clip(a[:, 1], -self.w_max, self.w_max)
        return np.column_stack([v, w])


def collect(venv: VectorEnv, steps: int, policy=None, beta: float = 1.0, rng=None):
    """Observations and expert labels over `steps` vector steps; the
    robots are driven by the expert (beta = 1) or, per copy and step, by
    `policy` with probability 1 − beta."""
    obs, _ = venv.reset(seed=int(rng.integers(1_000, 2**20)))
    xs, ys = [], []
    live = np.ones(obs.shape[:2], dtype=bool)
    for _ in range(steps):
        expert = venv.expert_actions()
        xs.append(obs[live])
        ys.append(expert[live])
        act = expert
        if policy is not None:
            own = np.stack([policy(o) for o in obs])
            pick = rng.random(len(obs)) >= beta
            act = np.where(pick[:, None, None], own, expert)
        obs, _, _, _, info = venv.step(act)
        live = ~info["agent_terminated"] | info["autoreset"][:, None]
    return np.concatenate(xs), np.concatenate(ys)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer episodes (a smoke test)")
    ap.add_argument("--copies", type=int, default=8, help="tunnels stepped together")
    args = ap.parse_args()
    clock = time.perf_counter()
    rng = np.random.default_rng(7)
    steps = 600 if args.quick else 1600
    scene = Scenario.builtin("tunnel")
    venv = VectorEnv(scene, args.copies, randomize=True)
    rays = venv.native.rays
    limits = venv.native.limits()

    x, y = collect(venv, steps, rng=rng)
    policy = LinearPolicy(rays, limits).fit(x, y)
    print(f"behaviour cloning: {len(x):,} samples, fit in {time.perf_counter() - clock:.1f} s")
    for k, beta in enumerate((0.5, 0.0)):
        dx, dy = collect(venv, steps // 2, policy=policy, beta=beta, rng=rng)
        x, y = np.concatenate([x, dx]), np.concatenate([y, dy])
        policy = LinearPolicy(rays, limits).fit(x, y)
        err = np.abs(policy(dx) - dy).mean(axis=0)
        print(f"DAgger round {k + 1} (beta {beta}): {len(x):,} samples, mean |error| v {err[0]:.4f} m/s, ω {err[1]:.3f} rad/s")

    print(f"training done at {time.perf_counter() - clock:.1f} s")
    held_out = [9001, 9002] if args.quick else [9001, 9002, 9003]
    table = []
    for name, pol in (("bc+dagger", policy), ("mdrrf-ls", "mdrrf-ls"), ("orca", "orca")):
        t0 = time.perf_counter()
        rows = evaluate(
            (lambda o, env, p=pol: p(o)) if callable(pol) else pol,
            "tunnel",
            held_out,
            randomize=True,
            name=name,
        )
        table.append(rows)
        print(f"evaluated {name} on {len(held_out)} held-out tunnels in {time.perf_counter() - t0:.1f} s")
    try:
        import pandas as pd

        df = pd.concat(table)
        cols = ["arrived", "time_to_goal_s", "p90_arrival_s", "collisions", "shape_error_m"]
        print(df.groupby("policy", sort=False)[cols].mean().round(3).to_string())
    except ImportError:
        for rows in table:
            for r in rows:
                print(r)
    print(f"total {time.perf_counter() - clock:.1f} s")


if __name__ == "__main__":
    main()

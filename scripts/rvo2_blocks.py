#!/usr/bin/env python3
"""RVO2's "Blocks" example generalised to N agents, timing do_step() alone.

Four square blocks of agents start at the corners of a field and cross to
the opposite corners around four square obstacles (RVO2's Blocks.cpp:
time step 0.25, neighbour distance 15, max neighbours 10, time horizons 5
and 5, radius 2, max speed 2; agents 10 apart). Preferred velocities are
set between steps (towards the goal, at most unit length, as Blocks.cpp)
and not timed: the figure is RVO2's bare do_step() rate, one core.

    pip install pyrvo==0.4.3
    python3 scripts/rvo2_blocks.py --agents 10000 --steps 20

Prints one JSON line: agents, steps, seconds, agent_steps_per_s,
ns_per_agent_step.
"""
import argparse
import json
import math
import time

import pyrvo


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--agents", type=int, default=10000)
    ap.add_argument("--steps", type=int, default=20)
    ap.add_argument("--warmup", type=int, default=5)
    a = ap.parse_args()
    side = max(1, round(math.sqrt(a.agents / 4)))
    sim = pyrvo.RVOSimulator(0.25, 15.0, 10, 5.0, 5.0, 2.0, 2.0)
    goals = []
    off = 55.0
    for i in range(side):
        for j in range(side):
            for sx, sy in ((1, 1), (-1, 1), (1, -1), (-1, -1)):
                p = (sx * (off + i * 10.0), sy * (off + j * 10.0))
                sim.add_agent(p)
                goals.append((-p[0], -p[1]))
    # Four square obstacles, counter-clockwise vertices (Blocks.cpp).
    for sx, sy in ((1, 1), (-1, 1), (1, -1), (-1, -1)):
        xs = sorted((sx * 10.0, sx * 40.0))
        ys = sorted((sy * 10.0, sy * 40.0))
        sim.add_obstacle([(xs[0], ys[0]), (xs[1], ys[0]), (xs[1], ys[1]), (xs[0], ys[1])])
    sim.process_obstacles()
    n = sim.get_num_agents()

    def prefer():
        for k in range(n):
            p = sim.get_agent_position(k)
            gx, gy = goals[k][0] - p.x, goals[k][1] - p.y
            d = math.hypot(gx, gy)
            if d > 1.0:
                gx, gy = gx / d, gy / d
            sim.set_agent_pref_velocity(k, (gx, gy))

    for _ in range(a.warmup):
        prefer()
        sim.do_step()
    spent = 0.0
    for _ in range(a.steps):
        prefer()
        t0 = time.perf_counter()
        sim.do_step()
        spent += time.perf_counter() - t0
    rate = n * a.steps / spent
    print(json.dumps({
        "agents": n,
        "steps": a.steps,
        "seconds": spent,
        "agent_steps_per_s": rate,
        "ns_per_agent_step": 1e9 / rate,
    }))


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""Records RVO2's trajectories on a small scene, as the fixture that
flockform's ORCA is checked against (crates/flockform/tests/orca.rs).

The scene, at the robots' scale: 12 agents on a ring of radius 1.2 m (at
uneven angles: a perfectly symmetric ring jams in the middle, in RVO2 as in
flockform) cross to the point opposite their start, past two polygon
obstacles, a square and an L whose inner corner is not convex. Parameters:
time step 0.05 s, neighbour distance 0.5 m, max neighbours 10, time
horizons 2 s (agents) and 1 s (obstacles), radius 0.04 m, max speed
0.117 m/s: the defaults of flockform's `[method.orca]` at the robots' top
speed.

Preferred velocity, set before every step as flockform's `orca` method sets
it: toward the goal at min(0.117, 1.0 * distance) m/s; zero once the agent
is within 0.02 m of its goal (parked), until it is pushed out of its 0.05 m
goal circle.

    pip install pyrvo==0.4.3     # RVO2's C++ core (it computes in float)
    python3 scripts/record_rvo2.py   # writes the fixture (about 16 KB)

The JSON holds the inputs (parameters, starts, goals, obstacles, all as
given to RVO2), every 10th step's positions rounded to 1e-6 m (frame k is
the state after step 10 k; frame 0 the start), and each agent's arrival
time (first step end within its goal circle, from every step).
"""
import argparse
import json
import math
import os

import pyrvo

DT = 0.05
NEIGHBOR_DIST = 0.5
MAX_NEIGHBORS = 10
TIME_HORIZON = 2.0
TIME_HORIZON_OBST = 1.0
RADIUS = 0.04
MAX_SPEED = 0.117
APPROACH_GAIN = 1.0
STOP_RADIUS = 0.02
GOAL_RADIUS = 0.05
STEPS = 700
EVERY = 10

# Counter-clockwise, as RVO2 wants them.
OBSTACLES = [
    [[0.15, 0.1], [0.45, 0.1], [0.45, 0.4], [0.15, 0.4]],
    [[-0.6, -0.5], [-0.5, -0.5], [-0.5, -0.2], [-0.2, -0.2], [-0.2, -0.1], [-0.6, -0.1]],
]


def scene():
    starts = []
    n = 12
    for k in range(n):
        a = 2.0 * math.pi * k / n + 0.05 * ((k * 7) % 5) / 5.0
        starts.append([round(1.2 * math.cos(a), 6), round(1.2 * math.sin(a), 6)])
    goals = [[-x, -y] for x, y in starts]
    return starts, goals


def main():
    ap = argparse.ArgumentParser()
    here = os.path.dirname(os.path.abspath(__file__))
    ap.add_argument(
        "--out",
        default=os.path.join(here, "..", "crates", "flockform", "tests", "fixtures", "rvo2_crossing.json"),
    )
    a = ap.parse_args()
    starts, goals = scene()
    sim = pyrvo.RVOSimulator(DT, NEIGHBOR_DIST, MAX_NEIGHBORS, TIME_HORIZON, TIME_HORIZON_OBST, RADIUS, MAX_SPEED)
    for p in starts:
        sim.add_agent(tuple(p))
    for o in OBSTACLES:
        sim.add_obstacle([tuple(v) for v in o])
    sim.process_obstacles()
    n = len(starts)
    parked = [False] * n
    arrival = [None] * n
    frames = []

    def frame():
        out = []
        for k in range(n):
            p = sim.get_agent_position(k)
            out += [round(p.x, 6), round(p.y, 6)]
        return out

    frames.append(frame())
    for step in range(1, STEPS + 1):
        for k in range(n):
            p = sim.get_agent_position(k)
            gx, gy = goals[k][0] - p.x, goals[k][1] - p.y
            d = math.hypot(gx, gy)
            if d <= STOP_RADIUS:
                parked[k] = True
            elif d > max(GOAL_RADIUS, STOP_RADIUS):
                parked[k] = False
            if parked[k] or d == 0.0:
                sim.set_agent_pref_velocity(k, (0.0, 0.0))
            else:
                s = min(MAX_SPEED, APPROACH_GAIN * d)
                sim.set_agent_pref_velocity(k, (gx / d * s, gy / d * s))
        sim.do_step()
        for k in range(n):
            p = sim.get_agent_position(k)
            if arrival[k] is None and math.hypot(goals[k][0] - p.x, goals[k][1] - p.y) <= GOAL_RADIUS:
                arrival[k] = round(step * DT, 6)
        if step % EVERY == 0:
            frames.append(frame())
    doc = {
        "source": "RVO2 via pyrvo 0.4.3 (float arithmetic); scripts/record_rvo2.py",
        "dt": DT,
        "neighbor_dist": NEIGHBOR_DIST,
        "max_neighbors": MAX_NEIGHBORS,
        "time_horizon": TIME_HORIZON,
        "time_horizon_obst": TIME_HORIZON_OBST,
        "radius": RADIUS,
        "max_speed": MAX_SPEED,
        "approach_gain": APPROACH_GAIN,
        "stop_radius": STOP_RADIUS,
        "goal_radius": GOAL_RADIUS,
        "steps": STEPS,
        "every": EVERY,
        "obstacles": OBSTACLES,
        "starts": starts,
        "goals": goals,
        "arrival_s": arrival,
        "frames": frames,
    }
    os.makedirs(os.path.dirname(a.out), exist_ok=True)
    with open(a.out, "w") as f:
        json.dump(doc, f, separators=(",", ":"))
        f.write("\n")
    print(f"{a.out}: {len(frames)} frames, arrivals {arrival}")


if __name__ == "__main__":
    main()

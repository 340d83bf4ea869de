#!/usr/bin/env python3
"""Plots ns per agent-step against agents (docs/images/perf-scaling.png)
from the figures in docs/PERFORMANCE.md (measured by `flockform bench`)."""
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt

# swarm, per_formation = 50, one thread (docs/PERFORMANCE.md, "Scaling").
after = {1000: 1977.8, 3000: 1693.1, 10000: 2184.7, 30000: 1859.7, 100000: 1810.9}
before = {1000: 16619.0, 10000: 15114.0, 100000: 17551.3}
rvo2 = {10000: 2543.1}
fig, ax = plt.subplots(figsize=(6.4, 4.0))
ax.plot(list(before), list(before.values()), "s--", color="#999999", label="before (main at af3ec89)")
ax.plot(list(after), list(after.values()), "o-", color="#1f77b4", label="after (this branch)")
ax.plot(list(rvo2), list(rvo2.values()), "^", color="#d62728", label="RVO2 do_step (Blocks, 10k)")
ax.set_xscale("log")
ax.set_yscale("log")
ax.set_xlabel("agents")
ax.set_ylabel("ns per agent-step (one thread)")
ax.set_title("flockform swarm: cost per agent-step against agents")
ax.grid(True, which="both", alpha=0.3)
ax.legend()
fig.tight_layout()
fig.savefig("docs/images/perf-scaling.png", dpi=100)

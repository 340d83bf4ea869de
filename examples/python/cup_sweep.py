# %% [markdown]
# # Arrival against the U-gap's cup width, on a process pool
#
# A cup-width sweep of the built-in `u-gap` generator, MDRRF-LS against
# ORCA on the same scenes and routes, run on a `ProcessPoolExecutor` (each
# worker runs whole jobs; this process writes `runs.jsonl`/`runs.csv` as
# `flockform sweep` would), then read back and plotted with matplotlib.
#
#     pip install ./python -r examples/python/requirements.txt
#     python examples/python/cup_sweep.py [--seeds N] [--out DIR] [--workers K]
#
# Writes DIR/arrival-vs-cup-width.png (DIR defaults to out/py-cup-sweep).

# %%
import argparse
import concurrent.futures
import statistics
from pathlib import Path

import flockform

CUPS = [0.4, 0.55, 0.7, 0.85, 1.0]
METHODS = ["orca", "mdrrf-ls"]


def write_plan(path: Path, seeds: int) -> Path:
    """The sweep plan (docs/SWEEPS.md): cup width × method × seed."""
    path.write_text(
        f"""scenario = "u-gap"
methods = {METHODS}
seeds = {seeds}
guidance = "route"
[grid]
"param.cup_width" = {CUPS}
[report]
metrics = ["arrival_fraction", "time_to_goal_s"]
""".replace("'", '"')
    )
    return path


def main():
    parser = argparse.ArgumentParser(description="U-gap cup-width sweep on a process pool")
    parser.add_argument("--seeds", type=int, default=6, help="seeds per cell (default 6)")
    parser.add_argument("--out", default="out/py-cup-sweep", help="sweep folder")
    parser.add_argument("--workers", type=int, default=2, help="worker processes")
    args = parser.parse_args()
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    plan = write_plan(out.parent / f"{out.name}.plan.toml", args.seeds)

    # %% Run it on a process pool (a finished folder resumes with nothing to run).
    with concurrent.futures.ProcessPoolExecutor(max_workers=args.workers) as pool:
        result = flockform.sweep(plan, out, executor=pool)
    print(f"{len(result.runs)} runs in {out}")

    # %% Read it back (pandas DataFrames when pandas is installed).
    sweep = flockform.load_sweep(out)
    rows = sweep.runs.to_dict("records") if hasattr(sweep.runs, "to_dict") else sweep.runs
    by = {}
    for r in rows:
        if r["status"] == "ok":
            key = (r["method"], float(r["param.cup_width"]))
            by.setdefault(key, []).append(r)

    # %% Plot arrival and time to goal against cup width, one line per method.
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10, 4), dpi=120)
    panels = [
        ("metrics.arrival_fraction", "fraction of agents home", (0, 1.05)),
        ("metrics.time_to_goal_s", "time to goal (s)", None),
    ]
    for ax, (metric, label, ylim) in zip(axes, panels):
        for method in METHODS:
            xs = [c for c in CUPS if (method, c) in by]
            vals = [[r[metric] for r in by[(method, c)] if r[metric] is not None] for c in xs]
            xs, vals = zip(*[(x, v) for x, v in zip(xs, vals) if v]) if any(vals) else ((), ())
            ax.plot(xs, [statistics.fmean(v) for v in vals], marker="o", label=method)
            ax.fill_between(xs, [min(v) for v in vals], [max(v) for v in vals], alpha=0.2)
        ax.set_xlabel("cup width (m)")
        ax.set_ylabel(label)
        if ylim:
            ax.set_ylim(*ylim)
        ax.grid(alpha=0.3)
        ax.legend(loc="best")
    fig.suptitle(f"U-gap, route guidance: mean over {args.seeds} seeds; band: min to max")
    fig.tight_layout()
    png = out / "arrival-vs-cup-width.png"
    fig.savefig(png)
    print(f"wrote {png}")
    for method in METHODS:
        cells = [(c, by[(method, c)]) for c in CUPS if (method, c) in by]
        print(method, "arrival:", " ".join(f"{c}: {statistics.fmean(r['metrics.arrival_fraction'] for r in rs):.3f}" for c, rs in cells))


if __name__ == "__main__":
    main()

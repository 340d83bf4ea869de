"""flockform from Python: scenarios, step-wise simulation as NumPy arrays,
runs and sweeps, and readers for what runs and sweeps write.

Units are SI throughout: metres, seconds, radians, m/s, rad/s.

    >>> import flockform
    >>> s = flockform.Scenario.builtin("u-gap", params={"cup_width": 1.0}, seed=3)
    >>> sim = s.build()
    >>> sim.step(100)
    100
    >>> sim.state()["x"].shape
    (15,)

The simulation is the library's own (Rust): a run stepped from Python is
bit-identical to `flockform run` of the same scenario and seed (its
``state_hash`` equals ``summary.json``'s).
"""

from __future__ import annotations

import concurrent.futures
import csv
import json
import os
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Dict, Iterator, List, Optional, Sequence, Union

import numpy as np

from . import _native
from ._native import (
    Checkpoint,
    RunError,
    Scenario,
    ScenarioError,
    Simulation,
    SweepError,
)

__version__ = _native.version()

__all__ = [
    "Checkpoint",
    "Frame",
    "LoadedRun",
    "LoadedSweep",
    "RunError",
    "RunResult",
    "Scenario",
    "ScenarioError",
    "Simulation",
    "SweepError",
    "SweepResult",
    "load_run",
    "load_sweep",
    "read_recording",
    "run",
    "sweep",
]

PathLike = Union[str, "os.PathLike[str]"]


@dataclass
class RunResult:
    """A finished run folder.

    ``summary`` is ``summary.json`` as a dict; ``out`` the folder; ``files``
    maps each file the run wrote (name relative to ``out``) to its path.
    """

    out: Path
    summary: Dict[str, Any]
    files: Dict[str, Path] = field(default_factory=dict)

    @property
    def state_hash(self) -> str:
        """Hash of every agent's final pose bits (16 hex digits)."""
        return self.summary["state_hash"]


def run(
    scenario: Scenario,
    out: PathLike,
    outputs: Optional[Sequence[str]] = None,
    record_every: Optional[int] = None,
) -> RunResult:
    """Run ``scenario`` to its end into the folder ``out``, as ``flockform run``.

    ``outputs`` names the files to write (a list, or a comma-separated
    string), as the CLI's ``--outputs``:
    ``trajectory``, ``timeseries``, ``events``, ``recording``, ``mcap``
    (feature builds only), ``sheet``, ``snapshot``, ``gif``, ``replay``,
    ``plots``, ``summary`` or ``all`` (``None``, the default: every one but
    mcap; an empty list: the summary alone).
    ``summary.json`` and ``scenario.toml`` are always written.
    ``record_every``: steps between recorded frames (default: 1 s of
    simulated time). An earlier run in ``out`` stays until this one
    succeeded. Raises ``ScenarioError`` (bad scene), ``RunError`` (a file
    could not be written, the folder is in use) or ``ValueError`` (an
    unknown output name).
    """
    out = Path(out)
    if isinstance(outputs, str):
        outputs = outputs.split(",")
    if record_every is not None and record_every < 1:
        raise ValueError(f"record_every must be a whole number of steps >= 1, not {record_every}")
    names = None if outputs is None else (list(outputs) or ["summary"])
    text = _native._run(scenario, str(out), names, record_every)
    summary = json.loads(text)
    files = {name: out / name for name in summary.get("files", [])}
    return RunResult(out=out, summary=summary, files=files)


@dataclass
class SweepResult:
    """A finished sweep folder: ``runs`` is ``runs.jsonl``'s rows (dicts,
    plan order), ``out`` the folder."""

    out: Path
    runs: List[Dict[str, Any]]


def _sweep_job(plan: str, run_id: str) -> str:
    # What a worker runs: module level, so every executor can pickle it.
    return _native._sweep_job(plan, run_id)


def sweep(
    plan: PathLike,
    out: PathLike,
    executor: Optional[concurrent.futures.Executor] = None,
    shard: Optional[str] = None,
    pictures: bool = False,
) -> SweepResult:
    """Run the sweep plan at ``plan`` (docs/SWEEPS.md) into ``out``, as
    ``flockform sweep``.

    Without ``executor`` the runs go in parallel on the library's thread
    pool in this process. With an executor (a
    ``concurrent.futures.ProcessPoolExecutor``, dask's
    ``Client.get_executor()``, Ray's ``RayExecutor``, …) each worker runs
    whole jobs (``flockform`` must be importable there and the plan file
    readable at the same path) and this process, the driver, writes every
    row to ``runs.jsonl`` and ``runs.csv`` as it comes back, then the
    aggregates: the folder equals ``flockform sweep``'s. A folder holding
    some runs of the same plan is resumed; another plan's is refused
    (``SweepError``). ``shard``: ``"K/N"`` for one part of the runs.
    ``pictures``: sheets of the failed runs, as ``--pictures failed``.
    """
    plan = str(Path(plan).resolve())
    out = Path(out)
    command = [sys.argv[0] if sys.argv and sys.argv[0] else "python", "flockform.sweep", plan]
    if executor is None:
        _native._sweep_local(plan, str(out), shard, pictures, command)
    else:
        driver = _native.SweepDriver(plan, str(out), shard)
        pending = [executor.submit(_sweep_job, plan, rid) for rid in driver.todo()]
        try:
            for fut in concurrent.futures.as_completed(pending):
                driver.record(fut.result())
        except BaseException:
            for fut in pending:
                fut.cancel()
            raise
        driver.finish(pictures, command)
    return SweepResult(out=out, runs=_read_jsonl_rows(out / "runs.jsonl"))


def _read_jsonl_rows(path: Path) -> List[Dict[str, Any]]:
    rows = []
    with open(path, encoding="utf-8") as f:
        for i, line in enumerate(f):
            line = line.strip()
            if not line:
                continue
            obj = json.loads(line)
            if i == 0 and "key" in obj and "run_id" not in obj:
                continue  # the journal's header line
            rows.append(obj)
    return rows


def _frame(rows: List[Dict[str, Any]]):
    """A pandas DataFrame of ``rows`` when pandas is installed, else the list."""
    try:
        import pandas as pd  # noqa: PLC0415
    except ImportError:
        return rows
    return pd.DataFrame(rows)


def _read_csv(path: Path) -> List[Dict[str, Any]]:
    def num(v: str):
        if v == "":
            return None
        try:
            return int(v)
        except ValueError:
            try:
                return float(v)
            except ValueError:
                return v

    with open(path, newline="", encoding="utf-8") as f:
        return [{k: num(v) for k, v in row.items()} for row in csv.DictReader(f)]


def _flatten(d: Dict[str, Any], prefix: str = "") -> Dict[str, Any]:
    out: Dict[str, Any] = {}
    for k, v in d.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict):
            out.update(_flatten(v, key + "."))
        else:
            out[key] = v
    return out


@dataclass
class LoadedRun:
    """A run folder read back (``load_run``).

    ``summary``: ``summary.json`` as a dict. ``groups``: one flat row per
    group (its metrics), ``timeseries``: ``timeseries.csv``, ``trajectory``:
    ``trajectory.csv``, ``events``: ``events.json`` — each a pandas
    DataFrame when pandas is installed, a list of dicts otherwise, ``None``
    when the run did not write that file.
    """

    out: Path
    summary: Dict[str, Any]
    groups: Any
    timeseries: Any
    trajectory: Any
    events: Any


def load_run(out: PathLike) -> LoadedRun:
    """Read the run folder ``out`` (written by ``flockform run`` or ``run``)."""
    out = Path(out)
    path = out / "summary.json"
    if not path.is_file():
        raise FileNotFoundError(
            f"{out}: no summary.json: not a finished run folder (hint: run `flockform run --out {out}` first)"
        )
    summary = json.loads(path.read_text(encoding="utf-8"))
    # Each group's entry holds its metrics (flat, some nested in tables).
    groups = [_flatten(g) for g in summary.get("groups", [])]

    def maybe_csv(name: str):
        p = out / name
        return _frame(_read_csv(p)) if p.is_file() else None

    events = None
    if (out / "events.json").is_file():
        ev = json.loads((out / "events.json").read_text(encoding="utf-8"))
        events = _frame(ev.get("events", ev) if isinstance(ev, dict) else ev)
    return LoadedRun(
        out=out,
        summary=summary,
        groups=_frame(groups),
        timeseries=maybe_csv("timeseries.csv"),
        trajectory=maybe_csv("trajectory.csv"),
        events=events,
    )


@dataclass
class LoadedSweep:
    """A sweep folder read back (``load_sweep``).

    ``runs``: one flat row per run (``run_id``, every axis by its name
    (``param.cup_width``), method, seed, status, every metric as
    ``metrics.NAME``, timings as ``timings.NAME``, and the generator
    parameters drawn for the seed as ``drawn.NAME``);
    ``summary``: ``summary.csv`` (mean, sd, n and 95 % CI per cell, method
    and metric); ``plan``: ``plan.toml``'s text; ``meta``: ``meta.json``.
    Tables are pandas DataFrames when pandas is installed.
    """

    out: Path
    runs: Any
    summary: Any
    plan: str
    meta: Dict[str, Any]


def load_sweep(out: PathLike) -> LoadedSweep:
    """Read the sweep folder ``out`` (written by ``flockform sweep`` or ``sweep``)."""
    out = Path(out)
    rows_path = out / "runs.jsonl"
    if not rows_path.is_file():
        raise FileNotFoundError(f"{out}: no runs.jsonl: not a sweep folder")
    rows = []
    for r in _read_jsonl_rows(rows_path):
        flat = {"run_id": r["run_id"]}
        flat.update({f"axis.{k}" if k in ("method", "seed", "status") else k: v for k, v in r.get("axes", {}).items()})
        flat.update({"method": r["method"], "seed": r["seed"], "status": r["status"]})
        if r.get("reason"):
            flat["reason"] = r["reason"]
        flat["state_hash"] = r.get("state_hash")
        flat.update(_flatten(r.get("metrics") or {}, "metrics."))
        flat.update(_flatten(r.get("timings") or {}, "timings."))
        for k, v in (r.get("params") or {}).items():
            flat[f"drawn.{k}"] = v
        rows.append(flat)
    summary = _read_csv(out / "summary.csv") if (out / "summary.csv").is_file() else []
    meta = json.loads((out / "meta.json").read_text(encoding="utf-8")) if (out / "meta.json").is_file() else {}
    plan = (out / "plan.toml").read_text(encoding="utf-8") if (out / "plan.toml").is_file() else ""
    return LoadedSweep(out=out, runs=_frame(rows), summary=_frame(summary), plan=plan, meta=meta)


@dataclass
class Frame:
    """One recorded instant of a run (``read_recording``).

    ``t`` s, ``step``; per agent by id: ``x``, ``y`` (m), ``theta`` (rad),
    ``v`` (m/s), ``omega`` (rad/s) as float64 arrays, ``arrived`` and
    ``outside`` as bool arrays; ``groups``: per group a dict with
    ``center`` (2,), ``heading`` (rad), ``nodes``, ``boundary``, ``refs``
    and ``sensor_ends`` as (k, 2) arrays (m), ``sensor_blocked`` (bool),
    ``boundary_kind`` and ``area_ratio``.
    """

    t: float
    step: int
    x: np.ndarray
    y: np.ndarray
    theta: np.ndarray
    v: np.ndarray
    omega: np.ndarray
    arrived: np.ndarray
    outside: np.ndarray
    groups: List[Dict[str, Any]]


def _pts(flat) -> np.ndarray:
    a = np.asarray([np.nan if v is None else v for v in (flat or [])], dtype=np.float64)
    return a.reshape(-1, 2)


def read_recording(path: PathLike) -> Iterator[Frame]:
    """Iterate the frames of ``recording.jsonl`` (a run folder or the file).

    The whole file is checked first by the library's reader (raising
    ``ValueError`` with the file, line and fix for a malformed or cut
    recording); then frames are read one at a time, so memory stays at one
    frame.
    """
    path = Path(path)
    if path.is_dir():
        path = path / "recording.jsonl"
    _native._check_recording(str(path))
    return _frames(path)


def _frames(path: Path) -> Iterator[Frame]:
    with open(path, encoding="utf-8") as f:
        header = json.loads(f.readline())
        fields = header.get("agent_fields", ["x", "y", "theta", "v", "omega", "flags"])
        width = len(fields)
        for line in f:
            obj = json.loads(line)
            if "a" not in obj:
                continue  # a route or the closing line
            a = np.asarray([np.nan if v is None else v for v in obj["a"]], dtype=np.float64)
            a = a.reshape(-1, width)
            col = {name: a[:, i] for i, name in enumerate(fields)}
            flags = col["flags"].astype(np.int64)
            groups = []
            for g in obj.get("g", []):
                groups.append(
                    {
                        "center": np.asarray(g.get("c", [np.nan, np.nan]), dtype=np.float64),
                        "heading": g.get("h"),
                        "nodes": _pts(g.get("n")),
                        "sensor_ends": _pts(g.get("se")),
                        "sensor_blocked": np.asarray(g.get("sb", []), dtype=bool),
                        "boundary_kind": g.get("k"),
                        "boundary": _pts(g.get("b")),
                        "refs": _pts(g.get("r")),
                        "area_ratio": g.get("ar"),
                    }
                )
            yield Frame(
                t=obj["t"],
                step=obj["s"],
                x=col["x"].copy(),
                y=col["y"].copy(),
                theta=col["theta"].copy(),
                v=col["v"].copy(),
                omega=col["omega"].copy(),
                arrived=(flags & 1) != 0,
                outside=(flags & 2) != 0,
                groups=groups,
            )

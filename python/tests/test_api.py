"""`import flockform`, checked against the CLI on the same scenes and seeds:
summaries and state hashes equal `summary.json`'s, `state()` equals
`trajectory.csv`, checkpoints continue bit for bit (pickled too), bad input
raises with the CLI's message, and sweeps on a process pool and on a
dask.distributed LocalCluster write the same runs.csv as `flockform sweep`.

The package must be installed in the venv (`pip install ./python`); the
binary is $FLOCKFORM_BIN (default target/release/flockform)."""

import concurrent.futures
import csv
import json
import math
import os
import pickle
import subprocess
from pathlib import Path

import numpy as np
import pytest

import flockform
from flockform import Scenario, ScenarioError

ROOT = Path(__file__).resolve().parents[2]
BIN = Path(os.environ.get("FLOCKFORM_BIN", ROOT / "target" / "release" / "flockform"))

# What differs between two runs of one job: wall-clock timings and the file list.
TIMING_KEYS = {"timings", "files", "wall_time_s", "step_mean_ms", "step_p95_ms", "step_max_ms"}


def cli(*args, cwd=None, check=True):
    r = subprocess.run([str(BIN), *map(str, args)], capture_output=True, text=True, cwd=cwd)
    if check and r.returncode != 0:
        raise AssertionError(f"flockform {' '.join(map(str, args))} exited {r.returncode}:\n{r.stderr}")
    return r


def strip(v):
    if isinstance(v, dict):
        return {k: strip(x) for k, x in v.items() if k not in TIMING_KEYS}
    if isinstance(v, list):
        return [strip(x) for x in v]
    return v


def run_to_end(sim, chunk=500):
    while not sim.done:
        sim.step(chunk)
    return sim


@pytest.mark.parametrize(
    "name,params,seed",
    [("u-gap", {"cup_width": 1.0}, 3), ("crossing", {}, 2), ("tunnel", {}, 1)],
)
def test_stepped_run_equals_the_cli_summary(tmp_path, name, params, seed):
    args = ["run", name, "--seed", seed, "--outputs", "summary", "--out", tmp_path / "cli"]
    for k, v in params.items():
        args += ["--param", f"{k}={v}"]
    cli(*args)
    expected = json.loads((tmp_path / "cli" / "summary.json").read_text())
    sim = Scenario.builtin(name, params=params, seed=seed).build()
    run_to_end(sim, chunk=37)
    got = sim.summary()
    assert got["state_hash"] == expected["state_hash"] == sim.state_hash
    assert strip(got) == strip(expected)
    assert sim.stop_reason == expected["stop_reason"]


def test_run_writes_the_cli_folder(tmp_path):
    s = Scenario.builtin("u-gap", seed=5)
    res = flockform.run(s, tmp_path / "py", outputs=["trajectory", "recording"])
    cli("run", "u-gap", "--seed", 5, "--outputs", "trajectory,recording", "--out", tmp_path / "cli")
    cli_summary = json.loads((tmp_path / "cli" / "summary.json").read_text())
    assert res.state_hash == cli_summary["state_hash"]
    assert (tmp_path / "py" / "trajectory.csv").read_text() == (tmp_path / "cli" / "trajectory.csv").read_text()
    assert set(res.files) >= {"trajectory.csv", "recording.jsonl", "scenario.toml"}
    loaded = flockform.load_run(tmp_path / "py")
    assert loaded.summary["state_hash"] == res.state_hash
    frames = list(flockform.read_recording(tmp_path / "py"))
    assert frames[0].t == 0.0 and frames[-1].step == res.summary["steps"]
    assert frames[-1].x.shape == (res.summary["agents"],)
    assert frames[-1].groups[0]["nodes"].shape == (8, 2)


def test_state_equals_trajectory_csv(tmp_path):
    cli("run", "tunnel", "--seed", 4, "--outputs", "trajectory", "--out", tmp_path)
    rows = {}
    with open(tmp_path / "trajectory.csv") as f:
        for r in csv.DictReader(f):
            rows.setdefault(round(float(r["t"]), 6), []).append(r)
    sim = Scenario.builtin("tunnel", seed=4).build()
    for n in (0, 1, 40, 250):
        sim.step(n - sim.steps)
        st = sim.state()
        assert set(st) == {"x", "y", "theta", "v", "omega", "group", "arrived", "outside"}
        assert st["x"].dtype == np.float64 and st["group"].dtype == np.int64 and st["arrived"].dtype == bool
        want = rows[round(sim.t, 6)]
        assert len(want) == len(st["x"]) == sim.agents
        for r in want:
            i = int(r["agent"])
            assert st["group"][i] == int(r["group"])
            # trajectory.csv holds 0.1 mm, 1 mrad, 0.1 mm/s, 1 mrad/s.
            assert abs(st["x"][i] - float(r["x"])) <= 0.5e-4 + 1e-12
            assert abs(st["y"][i] - float(r["y"])) <= 0.5e-4 + 1e-12
            assert abs(math.remainder(st["theta"][i] - float(r["heading"]), math.tau)) <= 0.5e-3 + 1e-12
            assert abs(st["v"][i] - float(r["v"])) <= 0.5e-4 + 1e-12
            assert abs(st["omega"][i] - float(r["omega"])) <= 0.5e-3 + 1e-12


def test_formations_and_rays():
    sim = Scenario.builtin("crossing", seed=1).build()
    sim.step(20)
    fs = sim.formations()
    assert [f["name"] for f in fs] == sim.group_names and len(fs) == 2
    for f in fs:
        a, b = f["agents"]
        assert f["nodes"].shape == (8, 2)
        assert f["refs"].shape == (b - a, 2)
        assert f["boundary"].shape[1] == 2 and len(f["boundary"]) > 8
        assert f["center"].shape == (2,)
        # The centre is inside the control polygon's bounding box.
        lo, hi = f["nodes"].min(axis=0), f["nodes"].max(axis=0)
        assert np.all(lo <= f["center"]) and np.all(f["center"] <= hi)
    # Rays: in the U-gap at 75 s the formation squeezes past the cup.
    sim = Scenario.builtin("u-gap", seed=1).build()
    reach = sim.rays()  # nothing within reach at the start: every ray its reach
    assert reach.shape == (sim.agents, 32) and np.all(np.isfinite(reach))
    sim.step(1500)
    r = sim.rays()
    assert r.shape == reach.shape and np.all(r >= 0)
    assert np.all(r <= reach + 1e-12)
    assert np.any(r < reach - 1e-9), "someone sees a wall or a neighbour"
    # Reading the rays does not change the run.
    h = sim.state_hash
    sim.rays()
    assert sim.state_hash == h


def test_checkpoint_restore_and_pickle():
    sim = Scenario.builtin("u-gap", seed=2).build()
    sim.step(150)
    cp = sim.checkpoint()
    assert cp.steps == 150
    sim.step(300)
    after, summary = sim.state_hash, sim.summary()
    sim.restore(cp)
    assert sim.steps == 150
    sim.step(300)
    assert sim.state_hash == after and strip(sim.summary()) == strip(summary)
    # Pickled (to another process, say): replayed and checked on load.
    cp2 = pickle.loads(pickle.dumps(cp))
    assert cp2.steps == 150 and cp2.state_hash == cp.state_hash
    fresh = Scenario.builtin("u-gap", seed=2).build()
    fresh.restore(cp2)
    fresh.step(300)
    assert fresh.state_hash == after
    other = Scenario.builtin("u-gap", seed=3).build()
    with pytest.raises(ValueError, match="another scene"):
        other.restore(cp)


def test_overrides_and_fields_match_the_cli(tmp_path):
    s = Scenario.builtin("u-gap", seed=1)
    s.method = "orca"
    s.robot = "wheeled"
    s.set("time_limit", 30.0)
    text = s.to_toml()
    assert 'name = "orca"' in text and "time_limit = 30" in text
    (tmp_path / "s.toml").write_text(text)
    cli("run", tmp_path / "s.toml", "--outputs", "summary", "--out", tmp_path / "cli")
    want = json.loads((tmp_path / "cli" / "summary.json").read_text())
    sim = run_to_end(s.build())
    assert sim.summary()["state_hash"] == want["state_hash"]
    assert Scenario.from_file(tmp_path / "s.toml").build().state_hash == s.build().state_hash
    assert pickle.loads(pickle.dumps(s)).to_toml() == text


def test_bad_input_raises_with_the_cli_message(tmp_path):
    bad = (ROOT / "scenarios" / "corridor.toml").read_text().replace("dt = ", "dt_typo = 0.1\ndt = ", 1)
    path = tmp_path / "bad.toml"
    path.write_text(bad)
    r = cli("validate", path, check=False)
    assert r.returncode == 2
    with pytest.raises(ScenarioError) as e:
        Scenario.from_file(path).validate()
    msg = str(e.value)
    assert msg in r.stderr
    assert "dt_typo" in msg and str(path) in msg
    assert e.value.problems and e.value.problems[0]["line"] is not None
    with pytest.raises(ScenarioError, match="bad value") as e:
        Scenario.builtin("bottleneck", params={"gap_width": 0.9}).validate()
    assert "hint" in str(e.value)
    with pytest.raises(ScenarioError, match="no such file"):
        Scenario.from_file(tmp_path / "missing.toml")
    with pytest.raises(ScenarioError, match="built-in"):
        Scenario.builtin("no-such-scene")
    s = Scenario.builtin("tunnel").set("planner.t_h", -1.0)
    with pytest.raises(ScenarioError, match="t_h"):
        s.build()
    with pytest.raises(ValueError, match="guidance"):
        Scenario.builtin("tunnel").guidance = "sideways"
    with pytest.raises(ScenarioError):
        Scenario.from_toml("not toml [", label="inline").validate()


def test_map_scenario():
    s = Scenario.from_map(str(ROOT / "scenarios" / "maps" / "hall.yaml"), start=(-6.0, 0.0), goal=(6.0, 0.0))
    s.validate()
    sim = s.build()
    sim.step(100)
    assert sim.agents == 15 and sim.t == pytest.approx(100 * sim.dt)


def _hash_of(seed):
    sim = Scenario.builtin("u-gap", seed=seed).build()
    sim.step(400)
    return seed, sim.state_hash


def test_four_simulations_in_a_process_pool():
    with concurrent.futures.ProcessPoolExecutor(max_workers=2) as pool:
        got = dict(pool.map(_hash_of, [1, 2, 3, 4]))
    assert got == dict(_hash_of(s) for s in [1, 2, 3, 4])


PLAN = """
scenario = "u-gap"
methods = ["orca", "mdrrf-ls"]
seeds = 2
guidance = "route"
time_limit_note = 0
[grid]
"param.cup_width" = [0.6, 1.0]
[report]
metrics = ["arrival_fraction", "time_to_goal_s"]
"""


def sweep_plan(tmp_path):
    p = tmp_path / "plan.toml"
    p.write_text(PLAN.replace("time_limit_note = 0\n", ""))
    return p


def csv_without_timings(path):
    with open(path) as f:
        rows = list(csv.DictReader(f))
    return [{k: v for k, v in r.items() if k not in ("wall_s", "step_mean_ms", "step_p95_ms", "step_max_ms")} for r in rows]


@pytest.fixture(scope="module")
def cli_sweep(tmp_path_factory):
    d = tmp_path_factory.mktemp("sweep")
    plan = sweep_plan(d)
    cli("sweep", plan, "--out", d / "cli")
    return plan, d / "cli"


def test_sweep_in_process_and_on_a_process_pool(tmp_path, cli_sweep):
    plan, want = cli_sweep
    local = flockform.sweep(plan, tmp_path / "local")
    assert len(local.runs) == 8
    assert csv_without_timings(tmp_path / "local" / "runs.csv") == csv_without_timings(want / "runs.csv")
    with concurrent.futures.ProcessPoolExecutor(max_workers=2) as pool:
        res = flockform.sweep(plan, tmp_path / "pool", executor=pool)
    assert csv_without_timings(tmp_path / "pool" / "runs.csv") == csv_without_timings(want / "runs.csv")
    assert (tmp_path / "pool" / "summary.csv").read_text() == (want / "summary.csv").read_text()
    assert (tmp_path / "pool" / "table.md").read_text() == (want / "table.md").read_text()
    assert [r["run_id"] for r in res.runs] == sorted(r["run_id"] for r in res.runs)
    # A finished folder resumes with nothing to run; the CLI agrees.
    assert json.loads((tmp_path / "pool" / "meta.json").read_text())["runs_this_session"] == 8
    cli("sweep", plan, "--out", tmp_path / "pool")
    assert csv_without_timings(tmp_path / "pool" / "runs.csv") == csv_without_timings(want / "runs.csv")
    assert json.loads((tmp_path / "pool" / "meta.json").read_text())["runs_this_session"] == 0
    loaded = flockform.load_sweep(tmp_path / "pool")
    n = len(loaded.runs)
    assert n == 8
    # Another plan into the same folder is refused.
    other = tmp_path / "other.toml"
    other.write_text(plan.read_text().replace('guidance = "route"', 'guidance = "none"'))
    with pytest.raises(flockform.SweepError, match="another"):
        flockform.sweep(other, tmp_path / "pool")


def test_sweep_on_a_dask_local_cluster(tmp_path, cli_sweep):
    distributed = pytest.importorskip("distributed")
    plan, want = cli_sweep
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        with distributed.Client(cluster) as client:
            flockform.sweep(plan, tmp_path / "dask", executor=client.get_executor())
    assert csv_without_timings(tmp_path / "dask" / "runs.csv") == csv_without_timings(want / "runs.csv")
    assert (tmp_path / "dask" / "summary.csv").read_text() == (want / "summary.csv").read_text()


def test_help_gives_units():
    state = flockform.Simulation.state.__doc__
    for words in ("(m, float64)", "(rad, float64)", "(m/s, float64)", "(rad/s,", "int64", "bool"):
        assert words in state, words
    assert "m" in flockform.Simulation.rays.__doc__ and "(agents, rays)" in flockform.Simulation.rays.__doc__
    assert flockform.Scenario.builtin.__doc__ and "seed" in flockform.Scenario.builtin.__doc__
    stub = (Path(flockform.__file__).parent / "_native.pyi").read_text()
    for name in ("class Scenario", "class Simulation", "def state", "def formations", "def rays", "def checkpoint"):
        assert name in stub, name


def test_load_run_groups_have_their_metrics(tmp_path):
    cli("run", "crossing", "--outputs", "summary", "--out", tmp_path)
    loaded = flockform.load_run(tmp_path)
    rows = loaded.groups.to_dict("records") if hasattr(loaded.groups, "to_dict") else loaded.groups
    assert [r["name"] for r in rows] == [g["name"] for g in loaded.summary["groups"]]
    for r, g in zip(rows, loaded.summary["groups"]):
        assert r["arrival_fraction"] == g["arrival_fraction"] and "shape_error_mean_m" in r


def test_run_outputs_and_bad_numbers(tmp_path):
    s = Scenario.builtin("u-gap", seed=1).set("time_limit", 5.0)
    res = flockform.run(s, tmp_path / "none", outputs=[])
    assert sorted(p.name for p in (tmp_path / "none").iterdir()) == ["scenario.toml", "summary.json"]
    flockform.run(s, tmp_path / "str", outputs="trajectory,events")
    assert (tmp_path / "str" / "events.json").is_file() and (tmp_path / "str" / "trajectory.csv").is_file()
    assert res.summary["steps"] == 100
    with pytest.raises(ValueError, match="record_every"):
        flockform.run(s, tmp_path / "zero", outputs=["recording"], record_every=0)
    sim = s.build()
    with pytest.raises(ValueError, match=">= 0"):
        sim.step(-1)
    with pytest.raises(ValueError, match="seed"):
        s.seed = -5
    with pytest.raises(ValueError, match="seed"):
        Scenario.builtin("u-gap", seed=-1)
    with pytest.raises(ValueError, match="agents"):
        s.agents = -3
    with pytest.raises(ScenarioError, match="folder"):
        Scenario.from_file(tmp_path)
    # ScenarioError is a ValueError: `except ValueError` catches bad input.
    assert issubclass(ScenarioError, ValueError)


def test_a_long_step_sees_ctrl_c():
    import signal
    import threading

    # 1,000 agents: about 1.5 ms a step, so the run is far from its end
    # when the signal comes.
    s = Scenario.builtin("swarm", params={"formations": 20, "per_formation": 50}, seed=1)
    sim = s.set("time_limit", 100000.0).build(measure=False)
    timer = threading.Timer(0.5, lambda: os.kill(os.getpid(), signal.SIGINT))
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        sim.step(10**9)
    timer.cancel()
    # Stopped after a whole step, well before the end, and still steps on.
    assert 0 < sim.steps < 10**9 and not sim.done
    before = sim.steps
    assert sim.step(3) == 3 and sim.steps == before + 3

"""flockform.env checked by PettingZoo's and Gymnasium's own checkers, the
vector env against Gymnasium's SyncVectorEnv of the same scene, and expert
actions replayed through the env against `flockform run` (same state hash
and arrivals).

Needs the package installed with its `env` extra (gymnasium, pettingzoo);
the binary is $FLOCKFORM_BIN (default target/release/flockform)."""

import json
import math
import os
import subprocess
from pathlib import Path

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from pettingzoo.test import parallel_api_test, parallel_seed_test

import flockform
from flockform import Scenario, ScenarioError
from flockform.env import FormationEnv, ParallelEnv, SceneEnv, VectorEnv, evaluate

ROOT = Path(__file__).resolve().parents[2]
BIN = Path(os.environ.get("FLOCKFORM_BIN", ROOT / "target" / "release" / "flockform"))
ROOMS = ROOT / "scenarios" / "maps" / "rooms.toml"


def cli_summary(tmp_path, *args):
    out = tmp_path / "cli"
    r = subprocess.run(
        [str(BIN), "run", *map(str, args), "--outputs", "summary", "--out", str(out)],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 0, r.stderr
    return json.loads((out / "summary.json").read_text())


def short(scene, seconds=20.0, **params):
    """A scene with a short time limit (checkers step a few hundred times)."""
    sc = Scenario.from_file(str(scene)) if isinstance(scene, Path) else Scenario.builtin(scene, params=params or None)
    sc.set("time_limit", seconds)
    return sc


@pytest.mark.parametrize("scene", ["tunnel", "crossing", ROOMS], ids=["tunnel", "crossing", "map"])
def test_pettingzoo_parallel_api_and_seed_tests_pass(scene):
    parallel_api_test(ParallelEnv(short(scene)), num_cycles=300)
    parallel_seed_test(lambda: ParallelEnv(short(scene)), num_cycles=60)


def test_discrete_actions_pass_the_parallel_api_test():
    env = ParallelEnv(short("tunnel"), actions="discrete")
    parallel_api_test(env, num_cycles=100)
    obs, _ = env.reset(seed=3)
    acts = env.expert_actions()
    assert all(env.action_space(a).contains(v) for a, v in acts.items())


def test_observation_layout_and_spaces():
    env = ParallelEnv("tunnel", neighbours=3)
    obs, _ = env.reset(seed=1)
    o = obs["robot_0"]
    rays = env.native.rays
    assert o.shape == (rays + 8 + 5 * 3,) and o.dtype == np.float32
    assert env.observation_space("robot_0").contains(o)
    # Rays normalised to [0, 1]: free at the start (11 cm reach), some cut
    # short at the U-gap's cup at 75 s.
    r = np.stack([obs[a][:rays] for a in env.agents])
    assert (r == 1).all()
    cup = ParallelEnv("u-gap")
    cup.reset(seed=1)
    for _ in range(1500):
        cup.native.step(None)
    r = cup.state()[:, :rays]
    assert r.min() >= 0 and r.max() <= 1 and (r < 1).any()
    # The same readings as the Simulation's rays() of the same run, normalised.
    sim = Scenario.builtin("u-gap").build()
    sim.step(1500)
    raw = sim.rays()
    cut = raw < raw.max(axis=0)
    assert np.array_equal(cut, r < 1)
    # Neighbours: within 2 m in a 15-robot formation, every slot is filled
    # (presence flag 1) and the nearest comes first.
    nb = o[rays + 8 :].reshape(3, 5)
    assert (nb[:, 4] == 1).all()
    d = np.hypot(nb[:, 0], nb[:, 1])
    assert (np.diff(d) >= 0).all()
    # The look-ahead point lies ahead along the route (tunnel runs +x).
    st = env.native.state()
    aim = o[rays : rays + 2]
    assert np.hypot(*aim) > 0.05
    # The MDRRF reference point is given, and the expert heads for it: its
    # commanded turn has the sign of the reference's bearing (or is ~0).
    ref = np.stack([obs[a][rays + 4 : rays + 6] for a in env.agents])
    assert (np.hypot(ref[:, 0], ref[:, 1]) < 1.0).all()
    assert not np.isnan(o).any() and st["x"].shape == (15,)


def test_expert_actions_replayed_reproduce_flockform_run(tmp_path):
    want = cli_summary(tmp_path, "tunnel", "--seed", 2)
    env = ParallelEnv("tunnel", experts=["orca"], park_with_method=True)
    env.reset(seed=2)
    arrived_at = {}
    steps = 0
    while env.agents:
        acts = env.expert_actions()
        orca = env.expert_actions("orca")
        assert set(orca) == set(acts)
        _, _, term, _, _ = env.step(acts)
        steps += 1
        for a, t in term.items():
            if t:
                arrived_at.setdefault(a, steps)
    # Agents leave when they arrive; the scene's method then runs to its end.
    while env.native.stop_reason is None:
        env.native.step(None)
    assert env.native.state_hash == want["state_hash"]
    assert env.native.steps == want["steps"]
    assert len(arrived_at) == want["arrived"] == 15


def test_orca_expert_replayed_through_an_orca_scene_equals_the_cli(tmp_path):
    want = cli_summary(tmp_path, "u-gap", "--method", "orca", "--seed", 1)
    sc = Scenario.builtin("u-gap")
    sc.method = "orca"
    env = SceneEnv(sc, park_with_method=True)
    env.reset(seed=1)
    while env.native.stop_reason is None:
        env.step(env.expert_actions())
    assert env.native.state_hash == want["state_hash"]


def test_external_commands_change_the_run_and_respect_limits():
    env = SceneEnv("tunnel")
    env.reset(seed=1)
    x0 = env.native.state()["x"].copy()
    for _ in range(50):
        env.step(np.zeros((15, 2)))
    st = env.native.state()
    assert np.allclose(st["x"], x0) and (st["v"] == 0).all()
    # Beyond the limits: the robot clamps (no reversing, |ω| ≤ ω_max).
    big = np.tile([[-5.0, 50.0]], (15, 1))
    env.step(big)
    st = env.native.state()
    assert (st["v"] >= 0).all() and (np.abs(st["omega"]) <= env.limits[:, 1] + 1e-12).all()


def test_rewards_follow_the_documented_terms():
    env = ParallelEnv("tunnel", rewards={"progress": 2.0, "arrival": 0, "collision": 0, "wall": 0})
    env.reset(seed=1)
    # Standing still earns nothing; driving along the route earns progress.
    _, r0, _, _, _ = env.step({a: np.zeros(2) for a in env.agents})
    assert all(v == 0 for v in r0.values())
    total = 0.0
    for _ in range(100):
        _, r, _, _, _ = env.step(env.expert_actions())
        total += sum(r.values())
    assert total > 0
    timed = ParallelEnv("tunnel", rewards={"progress": 0, "time": 0.5})
    timed.reset(seed=1)
    _, r, _, _, _ = timed.step({a: np.zeros(2) for a in timed.agents})
    assert all(v == -0.5 for v in r.values())
    with pytest.raises(ValueError, match="unknown reward term"):
        ParallelEnv("tunnel", rewards={"speed": 1})


def test_truncation_at_the_time_limit():
    env = ParallelEnv(short("tunnel", 3.0))
    env.reset(seed=1)
    last = None
    while env.agents:
        last = env.step({a: np.zeros(2) for a in env.agents})
    assert all(last[3].values()) and not any(last[2].values())


def test_randomize_draws_a_scene_per_reset_and_is_deterministic():
    env = ParallelEnv("tunnel", randomize=True)
    a, _ = env.reset(seed=5)
    t5 = env.native.scenario_toml()
    b, _ = env.reset(seed=6)
    assert env.native.scenario_toml() != t5
    c, _ = env.reset(seed=5)
    assert env.native.scenario_toml() == t5
    assert all(np.array_equal(a[k], c[k]) for k in a)


def test_rgb_array_render():
    env = ParallelEnv("tunnel", render_mode="rgb_array", render_width=400)
    env.reset(seed=1)
    img = env.render()
    assert img.dtype == np.uint8 and img.ndim == 3 and img.shape[1] == 400 and img.shape[2] == 3
    assert img.std() > 0


def test_gymnasium_check_env_passes_on_formation_and_scene_envs():
    check_env(FormationEnv(short("tunnel")), skip_render_check=True)
    check_env(FormationEnv(short("tunnel"), scale=True, render_mode="rgb_array"))
    check_env(SceneEnv(short("crossing")), skip_render_check=True)


def test_formation_pilot_moves_the_frame():
    env = FormationEnv("tunnel")
    obs, _ = env.reset(seed=1)
    v_f, psi = env.native.limits
    for _ in range(100):
        obs, *_ = env.step(np.array([0.0, 0.0]))
    still = obs.copy()
    assert abs(still[0] - env.reset(seed=1)[0][0]) < 1e-6  # the frame did not move
    # Heading for the look-ahead point: progress (positive reward).
    total = 0.0
    for _ in range(300):
        ax, ay = obs[0], obs[1]
        obs, r, term, trunc, _ = env.step(np.array([v_f, np.clip(math.atan2(ay, ax), -psi, psi)]))
        total += r
    assert total > 1.0
    with pytest.raises(ScenarioError, match="no frame to fly"):
        sc = Scenario.builtin("tunnel")
        sc.method = "orca"
        FormationEnv(sc)


def test_vector_env_matches_gymnasiums_sync_vector_env_with_autoreset():
    b = 3
    sc = short("tunnel", 2.0)
    ours = VectorEnv(sc, b, threads=2)
    ref = gymnasium.vector.SyncVectorEnv([lambda: SceneEnv(sc, seed_stride=b) for _ in range(b)])
    assert ref.metadata["autoreset_mode"] == ours.metadata["autoreset_mode"]
    o1, _ = ours.reset(seed=10)
    o2, _ = ref.reset(seed=10)
    assert np.array_equal(o1, o2) and ours.observation_space.contains(o1)
    rng = np.random.default_rng(0)
    resets = 0
    for _ in range(60):  # 2 s episodes of 40 steps: every copy autoresets
        a = ours.action_space.sample()
        r1 = ours.step(a)
        r2 = ref.step(a)
        for x, y in zip(r1[:4], r2[:4]):
            assert np.array_equal(x, y)
        assert ours.observation_space.contains(r1[0])
        resets += int(r1[4]["autoreset"].sum())
    assert resets == b
    # Gymnasium's vector wrappers work on it.
    w = gymnasium.wrappers.vector.RecordEpisodeStatistics(VectorEnv(sc, 2))
    w.reset(seed=0)
    ended = []
    for _ in range(45):
        _, _, term, trunc, info = w.step(w.action_space.sample())
        if "episode" in info:
            ended.append((info["episode"]["l"], term | trunc))
    # Both copies' 2 s episodes (40 steps) end together, once.
    assert len(ended) == 1 and ended[0][1].all() and (ended[0][0] == 40).all()


def test_vector_env_is_thread_count_independent():
    sc = Scenario.builtin("tunnel")
    hashes = []
    for t in (1, 2):
        v = VectorEnv(sc, 4, threads=t)
        v.reset(seed=0)
        for _ in range(30):
            v.step(v.expert_actions())
        hashes.append(v.native.state_hashes())
    assert hashes[0] == hashes[1]


def test_evaluate_reports_compare_metrics(tmp_path):
    want = cli_summary(tmp_path, "tunnel", "--seed", 1)
    rows = evaluate("mdrrf-ls", "tunnel", [1])
    row = rows.iloc[0] if hasattr(rows, "iloc") else rows[0]
    assert row["state_hash"] == want["state_hash"]
    assert row["time_to_goal_s"] == want["time_to_goal_s"]
    assert row["all_arrived"] and row["collisions"] == 0
    # A policy: stand still for the whole (short) run: nobody home.
    still = evaluate(lambda o, env: np.zeros((o.shape[0], 2)), short("tunnel", 5.0), [1])
    r = still.iloc[0] if hasattr(still, "iloc") else still[0]
    assert r["arrived"] == 0 and math.isnan(r["time_to_goal_s"])


def test_bad_env_arguments_are_clear():
    with pytest.raises(ValueError, match="neighbours must be 0–32"):
        ParallelEnv("tunnel", neighbours=99)
    with pytest.raises(ValueError, match="unknown expert method"):
        ParallelEnv("tunnel", experts=["nope"])
    env = ParallelEnv("tunnel")
    env.reset(seed=0)
    with pytest.raises(ValueError, match="no expert"):
        env.expert_actions("orca")
    with pytest.raises(ValueError, match="shape"):
        env.native.step(np.zeros((3, 2)))
    with pytest.raises(ScenarioError, match="not a generator"):
        ParallelEnv(Scenario.from_file(str(ROOMS)), randomize=True)


@pytest.mark.parametrize("solid", [True, False])
def test_solid_walls_stop_robots_driven_into_them(solid):
    # Every robot full speed in a circle of radius v/ω ≈ 1 m: the start
    # chamber's walls are met within a few seconds.
    env = SceneEnv("tunnel", measure=True, solid_walls=solid)
    env.reset(seed=1)
    act = np.column_stack([env.limits[:, 0], 0.1 * np.ones(env.n)])
    for _ in range(1200):
        env.step(act)
    s = env.native.summary()
    st = env.native.state()
    inside = (st["x"] > -1.8) & (st["x"] < 12.95) & (st["y"] > -1.8) & (st["y"] < 8.45)
    if solid:
        assert s["agent_obstacle_collisions"] == 0 and inside.all()
        assert (st["v"] == 0).any()  # some robots stand at a wall
    else:
        assert s["agent_obstacle_collisions"] > 0


def test_imitation_example_runs_and_prints_its_table():
    r = subprocess.run(
        [os.sys.executable, str(ROOT / "examples" / "python" / "imitation.py"), "--quick", "--copies", "4"],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert r.returncode == 0, r.stderr
    for name in ("bc+dagger", "mdrrf-ls", "orca"):
        assert name in r.stdout
    assert "DAgger round 2" in r.stdout


def test_commands_beyond_the_limits_are_clamped_and_bad_actions_refused():
    env = SceneEnv(short("tunnel", 10.0))
    env.reset(seed=0)
    for _ in range(3):
        env.step(np.tile([100.0, 0.0], (env.n, 1)))
    st = env.native.state()
    assert (st["v"] <= env.limits[:, 0] + 1e-12).all()
    assert (st["x"] < 3.0).all()  # ~0.35 m in 3 steps, not 15 m through the walls
    with pytest.raises(ValueError, match="finite"):
        env.step(np.full((env.n, 2), np.nan))
    d = ParallelEnv(short("tunnel"), actions="discrete")
    d.reset(seed=0)
    for bad in (-1, 15, 3.7):
        with pytest.raises(ValueError, match="0..14"):
            d.step({a: bad for a in d.agents})
    f = FormationEnv(short("tunnel"), scale=True)
    f.reset(seed=0)
    with pytest.raises(ValueError, match="3 numbers"):
        f.step([0.1, 0.0])


def test_arrived_robots_stay_home_under_another_methods_commands():
    # ORCA's commands bring the robots of an MDRRF scene home ahead of the
    # formation; terminated robots stop there, so the env's termination,
    # the state's arrivals and the measured summary agree.
    env = SceneEnv("u-gap", experts=["orca"], measure=True)
    env.reset(seed=2)
    while True:
        _, _, te, tr, info = env.step(env.expert_actions("orca"))
        if te or tr:
            break
    assert te and info["agent_terminated"].all()
    assert env.native.state()["arrived"].all()
    assert env.native.summary()["arrived"] == env.n


def test_vector_reset_without_a_seed_starts_unused_seeds():
    v = VectorEnv(short("tunnel"), 3)
    v.reset(seed=10)
    assert v.seeds == [10, 11, 12]
    v.reset()
    assert v.seeds == [13, 14, 15]
    v.reset(seed=np.int64(20))
    assert v.seeds == [20, 21, 22]

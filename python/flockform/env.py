"""Learning environments on flockform's worlds (docs/LEARNING.md).

- :class:`ParallelEnv` — PettingZoo's Parallel API: every robot of a scene
  is an agent commanding its own (v, ω).
- :class:`SceneEnv` — Gymnasium: one policy commands every robot at once
  (joint observation and action; the team reward).
- :class:`VectorEnv` — Gymnasium's vector API: B copies of a scene stepped
  in one Rust call, in parallel, with next-step autoreset.
- :class:`FormationEnv` — Gymnasium: one policy flies an MDRRF formation's
  frame; the agents inside run their planners.
- :func:`evaluate` — a policy's runs measured as ``compare`` measures a
  method's (arrival, time, collisions, shape error).

Every env takes a scenario (a :class:`flockform.Scenario`, a built-in or
generator name, or a scenario file path); with ``randomize=True`` a
generator's parameters are drawn from each episode's seed. The scene's
own method keeps deciding every step, so ``expert_actions()`` is what
it (or another method named in ``experts=``) would command now.

Needs ``gymnasium`` and ``pettingzoo`` (``pip install "./python[env]"``);
no deep-learning framework.
"""

from __future__ import annotations

import functools
import math
import operator
import os
from typing import Any, Callable, Iterable, Sequence

import numpy as np

try:
    import gymnasium
    from gymnasium import spaces
    from gymnasium.vector import AutoresetMode
    from gymnasium.vector.utils import batch_space
except ImportError as e:  # pragma: no cover - exercised without the extra
    raise ImportError(
        "flockform.env needs gymnasium (and pettingzoo for ParallelEnv): "
        'pip install "flockform[env]" (from a clone: pip install "./python[env]")'
    ) from e

from . import _native
from ._native import Scenario

try:
    from pettingzoo import ParallelEnv as _PZParallel
except ImportError:  # pragma: no cover
    _PZParallel = object  # ParallelEnv then raises on use

__all__ = [
    "ParallelEnv",
    "SceneEnv",
    "VectorEnv",
    "FormationEnv",
    "evaluate",
    "DISCRETE_V",
    "DISCRETE_OMEGA",
]

#: The discrete action set (``actions="discrete"``): speed fractions of
#: v_max × turn-rate fractions of ω_max; action k is
#: (DISCRETE_V[k // 5], DISCRETE_OMEGA[k % 5]).
DISCRETE_V = (0.0, 0.5, 1.0)
DISCRETE_OMEGA = (-1.0, -0.5, 0.0, 0.5, 1.0)


def _scenario(scenario: Any, params: dict | None = None) -> Scenario:
    """A Scenario from a Scenario, a built-in/generator name or a file path."""
    if isinstance(scenario, Scenario):
        if params:
            raise ValueError("params= applies to a built-in name, not to a Scenario")
        return scenario.copy()
    if isinstance(scenario, os.PathLike) or (
        isinstance(scenario, str) and (scenario.endswith(".toml") or os.path.sep in scenario)
    ):
        if params:
            raise ValueError("params= applies to a built-in name, not to a scenario file")
        return Scenario.from_file(os.fspath(scenario))
    if isinstance(scenario, str):
        return Scenario.builtin(scenario, params=params)
    raise TypeError(
        f"scenario must be a flockform.Scenario, a built-in name or a file path, not {type(scenario).__name__}"
    )


def _obs_space(dim: int, rays: int) -> spaces.Box:
    low = np.full(dim, -np.inf, dtype=np.float32)
    high = np.full(dim, np.inf, dtype=np.float32)
    low[:rays], high[:rays] = 0.0, 1.0
    return spaces.Box(low, high, dtype=np.float32)


def _discrete_commands(limits: np.ndarray) -> np.ndarray:
    """(agents, 15, 2): each agent's discrete action table."""
    v = np.array(DISCRETE_V)[:, None].repeat(5, 1).ravel()
    w = np.array(DISCRETE_OMEGA)[None, :].repeat(3, 0).ravel()
    return np.stack([limits[:, :1] * v, limits[:, 1:] * w], axis=-1)


class _Seeds:
    """Episode seeds: given ones, or drawn from a generator seeded once."""

    def __init__(self, stride: int = 1):
        self.stride = stride
        self.last: int | None = None
        self.rng = np.random.default_rng(0)

    def next(self, seed: int | None) -> int:
        if seed is not None:
            seed = operator.index(seed)
            if seed < 0:
                raise ValueError(f"seed must be >= 0, not {seed}")
            self.rng = np.random.default_rng(seed)
            self.last = int(seed)
        elif self.last is None:
            self.last = int(self.rng.integers(0, 2**31))
        else:
            self.last += self.stride
        return self.last


class _AgentsCore:
    """What ParallelEnv and SceneEnv share: the native env and its spaces."""

    def _setup(
        self,
        scenario,
        params,
        randomize,
        neighbours,
        neighbour_radius,
        rewards,
        experts,
        measure,
        actions,
        render_mode,
        render_width,
        solid_walls,
        park_with_method,
    ):
        if actions not in ("box", "discrete"):
            raise ValueError(f'actions must be "box" or "discrete", not {actions!r}')
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f'render_mode must be None or "rgb_array", not {render_mode!r}')
        self.scenario = _scenario(scenario, params)
        self.render_mode = render_mode
        self.render_width = render_width
        self.actions_kind = actions
        self._native = _native.AgentEnv(
            self.scenario,
            seed=0,
            randomize=randomize,
            neighbours=neighbours,
            neighbour_radius=neighbour_radius,
            rewards=rewards,
            experts=list(experts),
            measure=measure,
            solid_walls=solid_walls,
            park_with_method=park_with_method,
        )
        self.n = self._native.agents
        self.limits = self._native.limits()
        self._single_obs = _obs_space(self._native.dim, self._native.rays)
        self._table = _discrete_commands(self.limits)

    def _commands(self, a: np.ndarray) -> np.ndarray:
        """(agents, 2) float64 commands from box or discrete actions."""
        if self.actions_kind == "discrete":
            idx = np.asarray(a).reshape(self.n)
            return self._table[np.arange(self.n), [self._discrete(k) for k in idx]]
        a = np.asarray(a, dtype=np.float64)
        if a.shape != (self.n, 2):
            raise ValueError(f"actions must have shape ({self.n}, 2), not {a.shape}")
        return a

    def _discrete(self, k) -> int:
        """A discrete action index, checked."""
        try:
            i = operator.index(k)
        except TypeError:
            raise ValueError(f"a discrete action is an integer in 0..14, not {k!r}") from None
        if not 0 <= i < 15:
            raise ValueError(f"a discrete action is an integer in 0..14, not {i}")
        return i

    def _check_agents(self):
        if self._native.agents != self.n:
            raise RuntimeError(
                f"this episode's scene has {self._native.agents} robots, the env {self.n}: "
                "fix the agent count (e.g. Scenario.agents, or the generator parameters that change it) "
                "so every draw has the same robots"
            )

    def expert_commands(self, method: str | None = None) -> np.ndarray:
        """(agents, 2) float64: what `method` (default: the scene's own)
        commands every robot now."""
        return self._native.expert(method or self._native.method)

    def _to_action(self, c: np.ndarray) -> np.ndarray:
        """Commands as this env's actions (discrete: the nearest entry)."""
        if self.actions_kind == "box":
            return c
        scale = np.maximum(self.limits, 1e-9)
        d = ((self._table - c[:, None, :]) / scale[:, None, :]) ** 2
        return d.sum(-1).argmin(1)

    def render(self):
        if self.render_mode == "rgb_array":
            return self._native.render(self.render_width)
        return None


class ParallelEnv(_AgentsCore, _PZParallel):
    """PettingZoo's Parallel API over a flockform scene.

    Agents ``robot_0`` … ``robot_{N-1}`` (by id). Action: ``Box([0, -ω_max],
    [v_max, ω_max])`` float64 (v m/s, ω rad/s), or ``Discrete(15)`` with
    ``actions="discrete"``. Observation: float32 of
    ``rays + 8 + 5·neighbours`` values (docs/LEARNING.md). Reward terms and
    weights: ``rewards={"progress": 1, "arrival": 10, "collision": 1,
    "wall": 1, "formation": 0, "time": 0}``. An agent terminates when it
    arrives; its robot then stops there (``park_with_method=True``: it
    follows the scene's method, which parks it in the goal layout as in the
    method's own runs — what an exact expert replay needs); every agent truncates at
    the scene's time limit or when no robot progresses for its stall time.
    Walls are solid (``solid_walls=True``): a robot commanded into an
    obstacle or out of the world stays where it was, stopped; with
    ``False`` it passes through, as in `flockform run`, and only the
    overlap is counted (and penalised).
    """

    metadata = {"render_modes": ["rgb_array"], "name": "flockform_parallel_v0", "is_parallelizable": True}

    def __init__(
        self,
        scenario: Any = "tunnel",
        *,
        params: dict | None = None,
        randomize: bool = False,
        neighbours: int = 4,
        neighbour_radius: float = 2.0,
        rewards: dict | None = None,
        experts: Sequence[str] = (),
        measure: bool = False,
        actions: str = "box",
        render_mode: str | None = None,
        render_width: int = 800,
        solid_walls: bool = True,
        park_with_method: bool = False,
    ):
        if _PZParallel is object:
            raise ImportError('ParallelEnv needs pettingzoo: pip install "./python[env]"')
        self._setup(
            scenario, params, randomize, neighbours, neighbour_radius, rewards,
            experts, measure, actions, render_mode, render_width, solid_walls,
            park_with_method,
        )
        self.possible_agents = [f"robot_{i}" for i in range(self.n)]
        self.agents = list(self.possible_agents)
        self._index = {a: i for i, a in enumerate(self.possible_agents)}
        self._act = [
            spaces.Discrete(15)
            if actions == "discrete"
            else spaces.Box(
                np.array([0.0, -w]), np.array([v, w]), dtype=np.float64
            )
            for v, w in self.limits
        ]
        self._seeds = _Seeds()

    @functools.lru_cache(maxsize=None)
    def observation_space(self, agent: str) -> spaces.Box:
        return self._single_obs

    @functools.lru_cache(maxsize=None)
    def action_space(self, agent: str) -> spaces.Space:
        return self._act[self._index[agent]]

    def _obs(self) -> dict:
        o = self._native.observe()
        return {a: o[self._index[a]] for a in self.agents}

    def _info(self) -> dict:
        return {a: {} for a in self.agents}

    def reset(self, seed: int | None = None, options: dict | None = None):
        self._native.reset(self._seeds.next(seed))
        self._check_agents()
        self.agents = list(self.possible_agents)
        return self._obs(), self._info()

    def step(self, actions: dict):
        cmds = self.expert_commands()
        for a, act in actions.items():
            i = self._index[a]
            if self.actions_kind == "discrete":
                cmds[i] = self._table[i, self._discrete(act)]
            else:
                cmds[i] = np.asarray(act, dtype=np.float64).reshape(2)
        rew, term, trunc = self._native.step(cmds)
        live = self.agents
        obs = self._native.observe()
        observations = {a: obs[self._index[a]] for a in live}
        rewards = {a: float(rew[self._index[a]]) for a in live}
        terminations = {a: bool(term[self._index[a]]) for a in live}
        truncations = {a: bool(trunc) and not terminations[a] for a in live}
        infos = {a: {} for a in live}
        self.agents = [a for a in live if not (terminations[a] or truncations[a])]
        return observations, rewards, terminations, truncations, infos

    def expert_actions(self, method: str | None = None) -> dict:
        """What `method` (``"mdrrf-ls"``, ``"orca"``, ``"frf"``, …; default:
        the scene's own; others must be named in ``experts=``) would
        command every live agent now, as this env's actions."""
        acts = self._to_action(self.expert_commands(method))
        return {a: acts[self._index[a]] for a in self.agents}

    def state(self) -> np.ndarray:
        """Every agent's observation, stacked (agents, dim)."""
        return self._native.observe()

    @property
    def native(self):
        return self._native

    def close(self):
        pass


class SceneEnv(_AgentsCore, gymnasium.Env):
    """Gymnasium env: one policy commands every robot of a scene.

    Observation ``(agents, dim)`` float32, action ``(agents, 2)`` float64
    (v, ω) within each robot's limits. Reward: the sum of the agents'
    rewards (``info["agent_rewards"]`` has each); terminated once every
    agent has arrived; truncated at the time limit or a stall.
    ``reset()`` without a seed starts the next episode at the last seed
    plus ``seed_stride``.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(
        self,
        scenario: Any = "tunnel",
        *,
        params: dict | None = None,
        randomize: bool = False,
        neighbours: int = 4,
        neighbour_radius: float = 2.0,
        rewards: dict | None = None,
        experts: Sequence[str] = (),
        measure: bool = False,
        render_mode: str | None = None,
        render_width: int = 800,
        seed_stride: int = 1,
        solid_walls: bool = True,
        park_with_method: bool = False,
    ):
        self._setup(
            scenario, params, randomize, neighbours, neighbour_radius, rewards,
            experts, measure, "box", render_mode, render_width, solid_walls,
            park_with_method,
        )
        self.observation_space = spaces.Box(
            np.broadcast_to(self._single_obs.low, (self.n, self._native.dim)).copy(),
            np.broadcast_to(self._single_obs.high, (self.n, self._native.dim)).copy(),
            dtype=np.float32,
        )
        lo = np.stack([np.zeros(self.n), -self.limits[:, 1]], axis=1)
        self.action_space = spaces.Box(lo, self.limits.copy(), dtype=np.float64)
        self._seeds = _Seeds(seed_stride)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        self._native.reset(self._seeds.next(seed))
        self._check_agents()
        return self._native.observe(), {}

    def step(self, action):
        rew, term, trunc = self._native.step(self._commands(action))
        done = bool(term.all())
        info = {"agent_rewards": rew, "agent_terminated": term}
        return self._native.observe(), float(rew.sum()), done, bool(trunc) and not done, info

    def expert_actions(self, method: str | None = None) -> np.ndarray:
        """(agents, 2): what `method` (default: the scene's own) commands now."""
        return self.expert_commands(method)

    @property
    def native(self):
        return self._native


class VectorEnv(gymnasium.vector.VectorEnv):
    """B copies of a scene (copy b at seed ``seed + b``; each later episode
    at ``seed + b + B·k``) stepped in one Rust call, in parallel (``threads``
    worker threads; default: all cores), following Gymnasium's vector API
    with next-step autoreset. Each copy is a :class:`SceneEnv`: observation
    ``(agents, dim)``, action ``(agents, 2)``, the team reward, and
    ``info["agent_rewards"]`` / ``info["agent_terminated"]`` (B, agents).
    """

    metadata = {"render_modes": ["rgb_array"], "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(
        self,
        scenario: Any = "tunnel",
        num_envs: int = 8,
        *,
        params: dict | None = None,
        randomize: bool = False,
        neighbours: int = 4,
        neighbour_radius: float = 2.0,
        rewards: dict | None = None,
        threads: int | None = None,
        render_mode: str | None = None,
        render_width: int = 800,
        solid_walls: bool = True,
    ):
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f'render_mode must be None or "rgb_array", not {render_mode!r}')
        self.scenario = _scenario(scenario, params)
        self._native = _native.VecEnv(
            self.scenario,
            num_envs,
            seed=0,
            randomize=randomize,
            neighbours=neighbours,
            neighbour_radius=neighbour_radius,
            rewards=rewards,
            threads=threads,
            solid_walls=solid_walls,
        )
        self.num_envs = num_envs
        self.render_mode = render_mode
        self.render_width = render_width
        n, dim, rays = self._native.agents, self._native.dim, self._native.rays
        one = _obs_space(dim, rays)
        self.single_observation_space = spaces.Box(
            np.broadcast_to(one.low, (n, dim)).copy(),
            np.broadcast_to(one.high, (n, dim)).copy(),
            dtype=np.float32,
        )
        limits = self._native.limits()
        lo = np.stack([np.zeros(n), -limits[:, 1]], axis=1)
        self.single_action_space = spaces.Box(lo, limits.copy(), dtype=np.float64)
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)
        self._seed = 0

    def reset(self, *, seed: int | Sequence[int] | None = None, options: dict | None = None):
        if seed is None:
            # The next seed no copy has run yet.
            seed = max(self._native.seeds) + 1
        elif isinstance(seed, (list, tuple, np.ndarray)):
            seeds = list(seed)
            if seeds != list(range(seeds[0], seeds[0] + self.num_envs)):
                raise ValueError("VectorEnv seeds copies consecutively: give one int seed")
            seed = seeds[0]
        seed = operator.index(seed)
        if seed < 0:
            raise ValueError(f"seed must be >= 0, not {seed}")
        self._seed = int(seed)
        self._np_random, self._np_random_seed = gymnasium.utils.seeding.np_random(self._seed)
        return self._native.reset(self._seed), {}

    def step(self, actions):
        acts = np.ascontiguousarray(actions, dtype=np.float64)
        obs, rew, term, trunc, reset = self._native.step(acts)
        done = term.all(axis=1)
        info = {"agent_rewards": rew, "agent_terminated": term, "autoreset": reset}
        return obs, rew.sum(axis=1), done, trunc & ~done, info

    def expert_actions(self) -> np.ndarray:
        """(B, agents, 2): what each copy's own method commands now."""
        return self._native.expert()

    @property
    def seeds(self) -> list[int]:
        """Each copy's current episode seed."""
        return self._native.seeds

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        return tuple(self._native.render(b, self.render_width) for b in range(self.num_envs))

    @property
    def native(self):
        return self._native


class FormationEnv(gymnasium.Env):
    """Gymnasium env: a policy flies one MDRRF formation (group ``group``).

    Action: ``[v, ω]`` (frame speed m/s within [0, v_f], turn rate rad/s
    within ±ψ̇_max), plus the nominal size scale in [0.5, 1.5] with
    ``scale=True``. The nodes morph, the boundary is fitted and the agents
    follow their planners as usual; within ``align_radius`` of the goal the
    method's own final approach takes over. Observation (24,) float32:
    look-ahead point and goal in the frame's body frame (m), the 8
    formation sensors' free distances (m) and blocked flags, area ratio,
    share arrived, mean distance of the agents to their reference points
    (m), mean speed over v_f. Reward: ``progress·Δφ + arrival·(share
    arriving) − collision·contacts − wall·(agents on walls) −
    formation·(mean reference distance) − time``. Terminated when every
    agent of the formation has arrived.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(
        self,
        scenario: Any = "tunnel",
        *,
        params: dict | None = None,
        group: int = 0,
        randomize: bool = False,
        scale: bool = False,
        rewards: dict | None = None,
        measure: bool = False,
        render_mode: str | None = None,
        render_width: int = 800,
        frame_skip: int = 1,
        solid_walls: bool = True,
    ):
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f'render_mode must be None or "rgb_array", not {render_mode!r}')
        if not isinstance(frame_skip, int) or frame_skip < 1:
            raise ValueError(f"frame_skip must be an integer >= 1, not {frame_skip!r}")
        self.scenario = _scenario(scenario, params)
        self._native = _native.FormationEnv(
            self.scenario,
            group=group,
            seed=0,
            randomize=randomize,
            rewards=rewards,
            measure=measure,
            solid_walls=solid_walls,
        )
        self.render_mode = render_mode
        self.render_width = render_width
        self.frame_skip = frame_skip
        self.scale = scale
        v_f, psi = self._native.limits
        lo, hi = [0.0, -psi], [v_f, psi]
        if scale:
            lo, hi = lo + [0.5], hi + [1.5]
        self.action_space = spaces.Box(np.array(lo), np.array(hi), dtype=np.float64)
        self.observation_space = spaces.Box(-np.inf, np.inf, (24,), dtype=np.float32)
        self._seeds = _Seeds()

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        self._native.reset(self._seeds.next(seed))
        return self._native.observe(), {}

    def step(self, action):
        a = np.asarray(action, dtype=np.float64).ravel()
        want = 3 if self.scale else 2
        if a.shape != (want,):
            raise ValueError(f"a FormationEnv action is {want} numbers ([v, ω{', scale' if self.scale else ''}]), not {a.shape}")
        if not np.isfinite(a).all():
            raise ValueError(f"every action value must be a finite number, not {a}")
        s = float(a[2]) if self.scale else 1.0
        total, term, trunc = 0.0, False, False
        for _ in range(self.frame_skip):
            r, term, trunc = self._native.step(float(a[0]), float(a[1]), s)
            total += r
            if term or trunc:
                break
        return self._native.observe(), total, bool(term), bool(trunc), {}

    def render(self):
        if self.render_mode == "rgb_array":
            return self._native.render(self.render_width)
        return None

    @property
    def native(self):
        return self._native


def evaluate(
    policy: Callable[[np.ndarray, "SceneEnv"], np.ndarray] | str,
    scenario: Any,
    seeds: Iterable[int],
    *,
    params: dict | None = None,
    randomize: bool = False,
    neighbours: int = 4,
    name: str | None = None,
    solid_walls: bool = True,
):
    """Runs `policy` on `scenario` for each seed and measures each run as
    ``flockform compare`` does.

    `policy(obs, env)` maps the (agents, dim) observation to (agents, 2)
    commands (v m/s, ω rad/s); a method name (``"mdrrf-ls"``, ``"orca"``,
    …) runs that method itself (the scene with that method, its own
    commands). Every row runs with the same physics (``solid_walls``;
    a method that never meets a wall gives `flockform run`'s numbers
    either way). Returns one row per seed (a pandas DataFrame when pandas is
    installed, else a list of dicts) with the summary's metrics:
    ``arrived`` (share of agents home at the end), ``all_arrived``,
    ``time_to_goal_s`` (every agent home, s; NaN if not),
    ``median_arrival_s`` and ``p90_arrival_s``, ``collisions``
    (agent–agent + agent–obstacle contact onsets), ``shape_error_m`` (the
    mean shape error, m), ``stop_reason`` and ``state_hash``.
    """
    rows = []
    for seed in seeds:
        sc = _scenario(scenario, params)
        label = name
        if isinstance(policy, str):
            sc.method = policy
            label = label or policy
        env = SceneEnv(sc, randomize=randomize, neighbours=neighbours, measure=True, solid_walls=solid_walls)
        obs, _ = env.reset(seed=int(seed))
        while env.native.stop_reason is None:
            if isinstance(policy, str):
                env.native.step(None)
            else:
                env.step(policy(obs, env))
            obs = env.native.observe()
        rows.append(_row(env.native.summary(), label or "policy", int(seed), env.native.state_hash))
    try:
        import pandas as pd

        return pd.DataFrame(rows)
    except ImportError:
        return rows


def _row(s: dict, name: str, seed: int, state_hash: str) -> dict:
    """One evaluation row from a run summary (summary.json's fields)."""
    m = s.get("metrics", {})

    def num(v):
        return math.nan if v is None else v

    n, arrived = s["agents"], s["arrived"]
    return {
        "policy": name,
        "seed": seed,
        "arrived": arrived / n if n else math.nan,
        "all_arrived": arrived == n,
        "time_to_goal_s": num(s.get("time_to_goal_s")),
        "median_arrival_s": num(m.get("arrival_time_median_s")),
        "p90_arrival_s": num(m.get("arrival_time_p90_s")),
        "collisions": s["agent_agent_collisions"] + s["agent_obstacle_collisions"],
        "shape_error_m": num(m.get("shape_error_mean_m")),
        "stop_reason": s.get("stop_reason"),
        "state_hash": state_hash,
    }

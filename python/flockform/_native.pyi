"""Type stubs of flockform's Rust module (crates/flockform-py). Units: SI."""

from os import PathLike
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

_Path = Union[str, PathLike[str]]
_Value = Union[bool, int, float, str, Sequence[Any], Mapping[str, Any]]

class ScenarioError(Exception):
    """A scenario that cannot run.

    ``str(e)`` is the CLI's message (file, place, hint); ``e.problems`` holds
    every problem as a dict with ``file``, ``path`` (dotted key), ``line`` and
    ``column`` (1-based, or None), ``message`` and ``hint``.
    """

    message: str
    problems: List[Dict[str, Any]]

class RunError(Exception):
    """A run that failed after its scene was accepted (a file could not be
    written, the output folder is in use by another command)."""

class SweepError(Exception):
    """A sweep plan that cannot run, or a folder that refuses it."""

class Scenario:
    """A scene to run: its source and what to change in it.

    Checked (every problem at once) and planned (routes) when first needed,
    then kept until a setter changes it. Setters apply to every group.
    """

    @staticmethod
    def builtin(
        name: str,
        params: Optional[Mapping[str, Union[bool, int, float, str]]] = None,
        seed: Optional[int] = None,
        perturb: Optional[float] = None,
    ) -> Scenario:
        """A built-in scenario or generator (``flockform scenarios``) with its
        generator parameters (the CLI's ``--param``), seed (default 1) and a
        perturbation of its walls in metres (0 to 0.5)."""
    @staticmethod
    def from_file(path: _Path, seed: Optional[int] = None) -> Scenario:
        """A scenario TOML file; a relative ``[world] map`` is read from its folder."""
    @staticmethod
    def from_toml(
        text: str, label: str = "<string>", base: Optional[_Path] = None, seed: Optional[int] = None
    ) -> Scenario:
        """Scenario TOML text, named ``label`` in messages; a relative map path
        is read from ``base`` (default: the working folder)."""
    @staticmethod
    def from_map(
        map: _Path,
        start: Tuple[float, float],
        goal: Tuple[float, float],
        start_heading: Optional[float] = None,
        goal_heading: Optional[float] = None,
        seed: Optional[int] = None,
    ) -> Scenario:
        """A ROS map (map_server YAML); start and goal (x, y) in metres in the
        map's frame, headings in degrees (default: the bearing start → goal)."""
    method: str
    """Method of every group: mdrrf-ls, mdrrf-cc, frf, boids, olfati-saber, orca."""
    seed: int
    """Seed of the noise and the generators' draws."""
    agents: int
    """Agents per group when set; reads the total."""
    guidance: Optional[str]
    """Route guidance, "route" or "none" (write-only)."""
    robot: Optional[str]
    """Robot preset, "ideal", "wheeled" or "noisy" (write-only)."""
    perturb: Optional[float]
    """Wall perturbation, m, 0 to 0.5 (write-only)."""
    @property
    def label(self) -> str:
        """The source's name in messages (a path, builtin:NAME, --map M)."""
    @property
    def name(self) -> str:
        """The scene's name."""
    @property
    def dt(self) -> float:
        """Step length, s."""
    @property
    def time_limit(self) -> float:
        """Time limit, s."""
    def set(self, path: str, value: _Value) -> Scenario:
        """Sets a scenario field by dotted path (``planner.t_h``,
        ``world.obstacles[2].radius``); checked when next prepared; chains."""
    def to_toml(self) -> str:
        """The scene as a scenario file (what a run writes to scenario.toml)."""
    def validate(self) -> List[str]:
        """Checks and plans the scene, raising ScenarioError; returns warnings."""
    def copy(self) -> Scenario: ...
    def build(self, serial: bool = False, measure: bool = True) -> Simulation:
        """The ready-to-run simulation. ``serial``: one thread whatever the
        agent count (bit-identical either way). ``measure=False``: no
        summary, steps at the bare cost ``flockform bench`` times."""

class Simulation:
    """A running simulation, stepped from Python; bit-identical to the CLI's
    run of the same scenario and seed."""

    @property
    def t(self) -> float:
        """Simulated time, s."""
    @property
    def steps(self) -> int:
        """Steps taken."""
    @property
    def dt(self) -> float:
        """Step length, s."""
    @property
    def agents(self) -> int:
        """Number of agents."""
    @property
    def done(self) -> bool:
        """Whether the run is over (no further step is taken)."""
    @property
    def stop_reason(self) -> Optional[str]:
        """"settled", "time-limit" or "trapped"; None while the run goes on."""
    @property
    def group_names(self) -> List[str]:
        """Group names by group id."""
    @property
    def state_hash(self) -> str:
        """Hash of every pose's bits (summary.json's state_hash), 16 hex digits."""
    def step(self, n: int = 1) -> int:
        """Takes up to n steps (GIL released), fewer when the run ends; returns
        the steps taken."""
    def state(self) -> Dict[str, npt.NDArray[Any]]:
        """Per agent by id: x, y (m), theta (rad), v (m/s), omega (rad/s) as
        float64; group (int64); arrived, outside (bool)."""
    def formations(self) -> List[Dict[str, Any]]:
        """Per group: name, method, agents (first, end), center (2,) m,
        heading rad, nodes (k, 2) m, sensor_ends (k, 2) m, sensor_blocked
        (k,) bool, boundary_kind, boundary (m, 2) m, refs (n, 2) m,
        area_ratio."""
    def rays(self) -> npt.NDArray[np.float64]:
        """(agents, rays) range readings, m, as each planner would read them
        now (noise included); a free ray reads its reach; NaN past a
        robot's own ray count."""
    def summary(self) -> Dict[str, Any]:
        """The run's summary so far: summary.json as a dict ("step-budget"
        as the stop reason while it goes on)."""
    def checkpoint(self) -> Checkpoint:
        """A copy of the state and measurements now (picklable)."""
    def restore(self, cp: Checkpoint) -> None:
        """Puts a checkpoint of the same scene back; the run continues bit for bit."""
    def scenario_toml(self) -> str:
        """The scene that runs, as a scenario file."""

class Checkpoint:
    """A simulation's state at one step. Pickled, it stores the scene and the
    step; unpickled, it replays to that step and checks the state hash."""

    @property
    def steps(self) -> int: ...
    @property
    def state_hash(self) -> str: ...

class SweepDriver:
    """A sweep folder open for a driver whose workers run the jobs."""

    def __init__(self, plan: _Path, out: _Path, shard: Optional[str] = None) -> None: ...
    @property
    def plan(self) -> str: ...
    def todo(self) -> List[str]: ...
    def kept(self) -> int: ...
    def record(self, row: str) -> None: ...
    def finish(self, pictures: bool = False, command: Sequence[str] = ...) -> int: ...

def version() -> str: ...
def _run(scenario: Scenario, out: str, outputs: Optional[List[str]], record_every: Optional[int]) -> str: ...
def _check_recording(path: str) -> None: ...
def _sweep_job(plan: str, run_id: str) -> str: ...
def _sweep_local(plan: str, out: str, shard: Optional[str], pictures: bool, command: List[str]) -> int: ...
def _replay_checkpoint(toml: str, label: str, base: Optional[str], steps: int, hash: str) -> Checkpoint: ...

"""Gymnasium environments on the paper's plant: heavy links, friction, a large disturbance and a
payload change mid-run (``pip install 'rafsmc_rs[gym]'``).

Ids, registered on import of this module (or of ``rafsmc_rs`` once gymnasium is imported); without
any import, ``gymnasium.make("rafsmc_rs.gym:rafsmc/ArmTracking-v0")`` loads it on demand:

- ``rafsmc/ArmTracking-v0``: the paper's tracking reference, full uncertainty, onset at 2 s, 4 s.
- ``rafsmc/ArmPickPlace-v0``: the paper's pick-and-place reference, onset at 4 s, 12 s.
- ``rafsmc/ArmReach-v0``: a constant target drawn per episode, ``U(-1.5, 1.5)`` rad per joint,
  from a start drawn the same way at rest; full uncertainty with onset at 1 s; 2 s.

``action_mode="torque"``: the action ``a`` in ``[-1, 1]^3`` (clipped) is the torque ``a * tau_max``
[N·m]. ``action_mode="residual"``: ``a * tau_max`` adds to the torque of the scenario's controller
(default ``rafsmc-k-lambda``); a zero action reproduces the controller's own run bit for bit.
The torque is held for ``action_period`` seconds (default 1 ms = 50 control periods of 20 µs).

Observation (float32 by default, 22 values, finite bounds): ``sin q, cos q, qd, e, ed, q_ref,
qd_ref`` (3 each, ``e = q - q_ref``) and the time left [s]. Reward after each step (Reacher-style):
``-(w_e |e|^2 + w_ed |ed|^2 + w_a |a|^2)`` with defaults ``w_e = 1 /rad^2, w_ed = 0.01 s^2/rad^2,
w_a = 1e-3``. ``terminated`` when ``|q| > q_limit`` (2π rad), ``|qd| > qd_limit`` (50 rad/s) or the
state turns non-finite; ``truncated`` at the end of the scenario's duration. ``info`` holds ``t``
[s] and ``tracking_error`` (``|e|``, rad).

The keyword arguments Gymnasium forwards work through both entry points:
``gymnasium.make(id, max_episode_steps=k)`` wraps ``ArmEnv`` in ``TimeLimit``;
``gymnasium.make_vec(id, num_envs, vectorization_mode="vector_entry_point", max_episode_steps=k)``
gives ``ArmVectorEnv(max_episode_steps=k)``, which truncates each lane at ``k`` env steps since its
reset with ``TimeLimit``'s semantics (``truncated`` is set at step ``k`` even when the lane also
terminated then; the autoreset step does not count). ``disable_env_checker`` is accepted and
ignored by ``ArmVectorEnv`` (Gymnasium checks single environments only); ``render_mode`` must be
``None`` (log a run to MCAP for Foxglove).

``ArmVectorEnv`` steps the whole batch in Rust on a persistent thread pool with the GIL released,
with next-step autoreset; lane ``i`` is seeded with ``seed + i``; ``options={"reset_mask": mask}``
resets only those lanes. Results do not depend on the thread count.
"""
from __future__ import annotations

import copy
from typing import Any, Optional

import numpy as np

try:
    import gymnasium
    from gymnasium import spaces
except ImportError as exc:  # pragma: no cover - exercised without the extra
    raise ImportError("rafsmc_rs.gym needs gymnasium: pip install 'rafsmc_rs[gym]'") from exc

from ._rafsmc_rs import EnvCore, _check_nesting, paper_scenario

__all__ = ["ArmEnv", "ArmVectorEnv", "ENV_IDS", "register_envs", "task_scenario", "SB3VecEnv"]

ENV_IDS = ("rafsmc/ArmTracking-v0", "rafsmc/ArmPickPlace-v0", "rafsmc/ArmReach-v0")
TASKS = {"ArmTracking-v0": "tracking", "ArmPickPlace-v0": "pick-and-place", "ArmReach-v0": "reach"}

#: Torque per unit action [N·m]: above the largest torque the paper's laws apply in either experiment.
DEFAULT_TAU_MAX = (8000.0, 6000.0, 6000.0)
DEFAULT_WEIGHTS = {"e": 1.0, "ed": 0.01, "action": 1e-3}
REACH_BOUNDS = ((-1.5, 1.5),) * 3


def task_scenario(task: str, controller: str = "rafsmc-k-lambda") -> dict:
    """The scenario dict of a task: ``"tracking"``, ``"pick-and-place"`` or ``"reach"``."""
    if task == "reach":
        s = paper_scenario("tracking", controller)
        s["sim"]["duration"] = 2.0
        s["uncertainty"]["onset"]["time"] = 1.0
        s["reference"] = {"kind": "constant", "q": [0.0, 0.0, 0.0]}
        s["initial"] = {"kind": "zero"}
        return s
    return paper_scenario(task, controller)


def _set_path(d: dict, path: str, value: Any) -> None:
    keys = path.split(".")
    cur = d
    for k in keys[:-1]:
        if not isinstance(cur, dict) or k not in cur:
            raise ValueError(f"options: unknown scenario field {path!r}")
        cur = cur[k]
    if not isinstance(cur, dict) or keys[-1] not in cur:
        raise ValueError(f"options: unknown scenario field {path!r}")
    cur[keys[-1]] = value


def _merge(base: dict, over: dict, where: str = "scenario") -> None:
    for k, v in over.items():
        if k not in base:
            raise ValueError(f"options: unknown scenario field {where}.{k}")
        if isinstance(v, dict) and isinstance(base[k], dict) and "kind" not in v:
            _merge(base[k], v, f"{where}.{k}")
        else:
            base[k] = copy.deepcopy(v)


def _apply_options(base: dict, options: Optional[dict]) -> Optional[dict]:
    """A copy of ``base`` with ``options`` applied: ``{"scenario": {...nested...}}`` and/or
    ``{"sim.duration": 1.0, ...}`` field paths. None when nothing changes."""
    if not options:
        return None
    if not isinstance(options, dict):
        raise TypeError(f"options must be a dict, got {type(options).__name__}")
    _check_nesting(options, "options")  # before the recursive merge and copies
    s = copy.deepcopy(base)
    changed = False
    for k, v in options.items():
        if k == "reset_mask":
            continue
        if k == "scenario":
            if not isinstance(v, dict):
                raise TypeError("options['scenario'] must be a dict")
            _merge(s, v)
        elif "." in k:
            _set_path(s, k, v)
        else:
            raise ValueError(f"options: unknown key {k!r} (expected 'scenario', 'reset_mask' or a field path such as 'sim.duration')")
        changed = True
    return s if changed else None


class _Config:
    """What ArmEnv and ArmVectorEnv share: the task's scenario and the core's settings."""

    def __init__(self, task, action_mode, action_period, controller, tau_max, weights, q_limit, qd_limit,
                 dtype, scenario):
        if task not in ("tracking", "pick-and-place", "reach"):
            raise ValueError(f"task must be 'tracking', 'pick-and-place' or 'reach', got {task!r}")
        self.task = task
        if scenario is not None:
            _check_nesting(scenario, "scenario")
        self.scenario = copy.deepcopy(scenario) if scenario is not None else task_scenario(task, controller)
        dt = float(self.scenario["sim"]["dt"])
        if not (isinstance(action_period, (int, float)) and np.isfinite(action_period) and action_period > 0):
            raise ValueError(f"action_period must be a positive time [s], got {action_period!r}")
        self.period = max(1, int(round(action_period / dt)))
        self.action_mode = action_mode
        w = dict(DEFAULT_WEIGHTS, **(weights or {}))
        if set(w) != set(DEFAULT_WEIGHTS):
            raise ValueError(f"weights keys must be {sorted(DEFAULT_WEIGHTS)}, got {sorted(w)}")
        self.core_args = dict(
            mode=action_mode, action_period=self.period, tau_max=tuple(float(x) for x in tau_max),
            weights=(float(w["e"]), float(w["ed"]), float(w["action"])), q_limit=float(q_limit),
            qd_limit=float(qd_limit),
            reach={"target": [list(b) for b in REACH_BOUNDS], "initial": [list(b) for b in REACH_BOUNDS]}
            if task == "reach" else None,
            dtype=np.dtype(dtype).name,
        )

    def core(self, n: int, threads: int, max_episode_steps: Optional[int] = None) -> EnvCore:
        return EnvCore([self.scenario] * n, threads=threads, max_episode_steps=max_episode_steps, **self.core_args)


def _spaces(core: EnvCore, dtype):
    low, high = core.bounds()
    obs = spaces.Box(low.astype(dtype), high.astype(dtype), dtype=dtype)
    act = spaces.Box(-1.0, 1.0, shape=(3,), dtype=np.float32)
    return obs, act


def _seed_of(rng: np.random.Generator) -> int:
    return int(rng.integers(0, 2**63 - 1))


class ArmEnv(gymnasium.Env):
    """One arm (see the module docstring). ``step`` costs one native call."""

    metadata = {"render_modes": []}

    def __init__(self, task: str = "tracking", *, action_mode: str = "torque", action_period: float = 1e-3,
                 controller: str = "rafsmc-k-lambda", tau_max=DEFAULT_TAU_MAX, weights: Optional[dict] = None,
                 q_limit: float = 2 * np.pi, qd_limit: float = 50.0, dtype=np.float32,
                 scenario: Optional[dict] = None, render_mode: Optional[str] = None):
        if render_mode is not None:
            raise ValueError(f"render_mode {render_mode!r} is not supported (log a run to MCAP for Foxglove)")
        self._cfg = _Config(task, action_mode, action_period, controller, tau_max, weights, q_limit, qd_limit,
                            dtype, scenario)
        self._core = self._cfg.core(1, threads=1)
        self.observation_space, self.action_space = _spaces(self._core, np.dtype(dtype))
        self._done = False

    @property
    def scenario(self) -> dict:
        """The base scenario dict of the episodes."""
        return copy.deepcopy(self._cfg.scenario)

    def reset(self, *, seed: Optional[int] = None, options: Optional[dict] = None):
        super().reset(seed=seed)
        if options and "reset_mask" in options:
            raise ValueError("options: 'reset_mask' is for ArmVectorEnv")
        rust_seed = seed if seed is not None else _seed_of(self.np_random)
        over = _apply_options(self._cfg.scenario, options)
        obs = self._core.reset(seeds=[rust_seed], scenarios=[over] if over is not None else None)
        self._done = False
        o = obs[0]
        return o, {"t": 0.0, "tracking_error": float(np.sqrt(np.dot(o[9:12], o[9:12])))}

    def step(self, action):
        if self._done:
            raise RuntimeError("the episode has ended: call reset()")
        obs, reward, terminated, truncated, t, err = self._core.step_one(action)
        self._done = terminated or truncated
        return obs, reward, terminated, truncated, {"t": t, "tracking_error": err}


class ArmVectorEnv(gymnasium.vector.VectorEnv):
    """``num_envs`` arms stepped together in Rust (see the module docstring)."""

    metadata = {"render_modes": [], "autoreset_mode": gymnasium.vector.AutoresetMode.NEXT_STEP}

    def __init__(self, num_envs: int = 1, task: str = "tracking", *, action_mode: str = "torque",
                 action_period: float = 1e-3, controller: str = "rafsmc-k-lambda", tau_max=DEFAULT_TAU_MAX,
                 weights: Optional[dict] = None, q_limit: float = 2 * np.pi, qd_limit: float = 50.0,
                 dtype=np.float32, threads: Optional[int] = None, scenario: Optional[dict] = None,
                 render_mode: Optional[str] = None, max_episode_steps: Optional[int] = None,
                 disable_env_checker: Optional[bool] = None):
        if isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)):
            raise TypeError(f"num_envs must be an int, got {type(num_envs).__name__}")
        if num_envs <= 0:
            raise ValueError(f"num_envs must be at least 1, got {num_envs}")
        if threads is not None and (not isinstance(threads, (int, np.integer)) or threads < 1):
            raise ValueError(f"threads must be a positive int or None, got {threads!r}")
        if render_mode is not None:
            raise ValueError(f"render_mode {render_mode!r} is not supported")
        if max_episode_steps is not None:
            if isinstance(max_episode_steps, bool) or not isinstance(max_episode_steps, (int, np.integer)):
                raise TypeError(f"max_episode_steps must be an int or None, got {type(max_episode_steps).__name__}")
            if max_episode_steps < 1:
                raise ValueError(f"max_episode_steps must be at least 1 or None, got {max_episode_steps}")
        if disable_env_checker is not None and not isinstance(disable_env_checker, bool):
            raise TypeError(f"disable_env_checker must be a bool or None, got {type(disable_env_checker).__name__}")
        self._cfg = _Config(task, action_mode, action_period, controller, tau_max, weights, q_limit, qd_limit,
                            dtype, scenario)
        self.num_envs = int(num_envs)
        self.max_episode_steps = None if max_episode_steps is None else int(max_episode_steps)
        self._core = self._cfg.core(self.num_envs, threads=int(threads or 0), max_episode_steps=self.max_episode_steps)
        self.single_observation_space, self.single_action_space = _spaces(self._core, np.dtype(dtype))
        self.observation_space = gymnasium.vector.utils.batch_space(self.single_observation_space, self.num_envs)
        self.action_space = gymnasium.vector.utils.batch_space(self.single_action_space, self.num_envs)
        self.render_mode = None

    def reset(self, *, seed=None, options: Optional[dict] = None):
        if seed is not None and not isinstance(seed, (int, np.integer, list, tuple)):
            raise TypeError(f"seed must be an int, a list of ints or None, got {type(seed).__name__}")
        base = seed if isinstance(seed, (int, np.integer)) else None
        super().reset(seed=base)
        n = self.num_envs
        if isinstance(seed, (list, tuple)):
            if len(seed) != n:
                raise ValueError(f"seed must have {n} entries, got {len(seed)}")
            seeds = [None if s is None else int(s) for s in seed]
        elif seed is not None:
            seeds = [int(seed) + i for i in range(n)]
        else:
            seeds = [_seed_of(self.np_random) for _ in range(n)]
        mask = None
        if options and "reset_mask" in options:
            m = np.asarray(options["reset_mask"])
            if m.dtype != np.bool_ or m.shape != (n,):
                raise ValueError(f"options['reset_mask'] must be a bool array of shape ({n},), got {m.dtype} {m.shape}")
            mask = m.tolist()
        over = _apply_options(self._cfg.scenario, options)
        scenarios = [over] * n if over is not None else None
        obs = self._core.reset(seeds=seeds, mask=mask, scenarios=scenarios)
        return obs, {"t": np.asarray(self._core.times())}

    def step(self, actions):
        obs, reward, terminated, truncated, t = self._core.step(actions)
        return obs, reward, terminated, truncated, {"t": t}

    def close_extras(self, **kwargs):
        self._core = None


def _make(task):
    def entry(**kwargs):
        return ArmEnv(task, **kwargs)
    return entry


def _make_vec(task):
    def entry(num_envs=1, **kwargs):
        return ArmVectorEnv(num_envs, task, **kwargs)
    return entry


def register_envs() -> None:
    """Registers the three ids (idempotent; done on import of this module)."""
    for env_id in ENV_IDS:
        if env_id in gymnasium.registry:
            continue
        task = TASKS[env_id.split("/")[1]]
        gymnasium.register(
            id=env_id,
            entry_point="rafsmc_rs.gym:ArmEnv",
            vector_entry_point="rafsmc_rs.gym:ArmVectorEnv",
            kwargs={"task": task},
            disable_env_checker=False,
        )


class SB3VecEnv:
    """Stable-Baselines3's ``VecEnv`` interface over an ``ArmVectorEnv`` (no SB3 import needed):
    ``reset() -> obs``, ``step_async(actions)``, ``step_wait() -> (obs, rewards, dones, infos)``
    (``options``: the reset options of every episode, e.g. ``{"sim.duration": 1.0}``)
    with SB3's conventions: a done lane is reset at once and its last observation goes to
    ``infos[i]["terminal_observation"]``; ``infos[i]["TimeLimit.truncated"]`` marks truncation.
    """

    def __init__(self, venv: ArmVectorEnv, options: Optional[dict] = None):
        self.venv = venv
        self.options = dict(options or {})
        self.num_envs = venv.num_envs
        self.observation_space = venv.single_observation_space
        self.action_space = venv.single_action_space
        self._actions = None
        self._seed = None
        self.render_mode = None

    def reset(self):
        obs, _ = self.venv.reset(seed=self._seed, options=self.options or None)
        self._seed = None
        return obs

    def seed(self, seed: Optional[int] = None):
        self._seed = seed
        return [None if seed is None else seed + i for i in range(self.num_envs)]

    def step_async(self, actions):
        self._actions = np.asarray(actions)

    def step_wait(self):
        obs, rew, term, trunc, _ = self.venv.step(self._actions)
        done = term | trunc
        infos = [{} for _ in range(self.num_envs)]
        if done.any():
            # SB3 resets done lanes immediately: do it now rather than on the next step.
            reset_obs, _ = self.venv.reset(options={**self.options, "reset_mask": done})
            for i in np.flatnonzero(done):
                infos[i]["terminal_observation"] = obs[i]
                infos[i]["TimeLimit.truncated"] = bool(trunc[i] and not term[i])
            obs = np.where(done[:, None], reset_obs, obs)
        return obs, rew.astype(np.float32), done, infos

    def step(self, actions):
        self.step_async(actions)
        return self.step_wait()

    def close(self):
        self.venv.close()

    def get_attr(self, attr_name, indices=None):
        return [getattr(self.venv, attr_name)] * len(self._indices(indices))

    def set_attr(self, attr_name, value, indices=None):
        raise AttributeError("ArmVectorEnv lanes share their settings; build a new env instead")

    def env_method(self, method_name, *args, indices=None, **kwargs):
        raise AttributeError("ArmVectorEnv lanes have no per-lane methods")

    def env_is_wrapped(self, wrapper_class, indices=None):
        return [False] * len(self._indices(indices))

    def _indices(self, indices):
        if indices is None:
            return range(self.num_envs)
        if isinstance(indices, int):
            return [indices]
        return indices


register_envs()

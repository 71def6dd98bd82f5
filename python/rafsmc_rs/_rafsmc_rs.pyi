"""Type stubs of the compiled module rafsmc_rs._rafsmc_rs."""
import os
from typing import Any, Literal, Optional, Sequence, Union, final

import numpy as np
import numpy.typing as npt

_ArrayLike = Union[npt.ArrayLike, Sequence[float]]
_F64 = npt.NDArray[np.float64]

__all__ = [
    "__version__", "CONTROLLERS", "paper_scenario", "paper_arm", "load_scenario", "rollouts", "read_log",
    "recover_log", "_check_nesting", "Arm", "FuzzySystem", "Simulation", "Run", "EnvCore",
]

__version__: str
CONTROLLERS: tuple[str, str, str, str, str, str]

def paper_scenario(experiment: str, controller: str) -> dict[str, Any]:
    """The paper's run `experiment` ("tracking" | "pick-and-place") x `controller` as a dict."""

def load_scenario(path: Union[str, os.PathLike[str]]) -> dict[str, Any]:
    """The scenario in a TOML or JSON file as a dict (defaults filled in, every field checked)."""

def paper_arm(link3_changed: bool = False) -> dict[str, Any]:
    """Arm parameters: link_length, com_distance, link_mass, link_inertia, rotor_mass,
    rotor_inertia, gear_ratio (3 each) and gravity."""

def rollouts(scenarios: list[dict[str, Any]], threads: Optional[int] = None) -> dict[str, Any]:
    """Runs all scenarios in parallel on `threads` threads, the caller's included (None: one per
    CPU); stacked arrays (B, T, 3), `t` (B, T), `n_samples`, `diverged`, `metrics` (dict of (B, 3)).
    Bit-identical whatever `threads` is."""

def read_log(path: str) -> "Run":
    """Reads an MCAP log written by this library (`Simulation.run(log=...)`, `rafsmc run --log`).

    A log cut short by a crash is read up to its last whole chunk, with a RuntimeWarning."""

def recover_log(input: str, output: str) -> dict[str, Any]:
    """Writes a valid MCAP file from a truncated log; returns messages, samples, t_last, problem."""

def _check_nesting(obj: object, what: str) -> None:
    """ValueError naming the field when `obj` nests containers deeper than 128 levels."""

@final
class Arm:
    """A rigid arm: the paper's 3-DOF planar arm (`Arm()`), or any serial arm of 1 to 8 joints read
    from a URDF (`Arm.from_urdf`). Vectors are (dof,), matrices (dof, dof)."""
    def __new__(cls, params: Optional[dict[str, Any]] = None) -> "Arm": ...
    @staticmethod
    def from_urdf(
        path: Union[str, "os.PathLike[str]"],
        *,
        tip: Optional[str] = None,
        armature: Optional[Sequence[float]] = None,
        gravity: Optional[_ArrayLike] = None,
    ) -> "Arm": ...
    @staticmethod
    def from_urdf_str(
        text: str,
        *,
        tip: Optional[str] = None,
        armature: Optional[Sequence[float]] = None,
        gravity: Optional[_ArrayLike] = None,
    ) -> "Arm": ...
    @property
    def dof(self) -> int: ...
    @property
    def root(self) -> str: ...
    @property
    def tip(self) -> str: ...
    @property
    def joint_names(self) -> list[str]: ...
    @property
    def link_names(self) -> list[str]: ...
    def params(self) -> Optional[dict[str, Any]]: ...
    def limits(self) -> dict[str, _F64]: ...
    def friction(self) -> dict[str, _F64]: ...
    def mass_matrix(self, q: _ArrayLike) -> _F64: ...
    def coriolis_matrix(self, q: _ArrayLike, qd: _ArrayLike) -> _F64: ...
    def gravity(self, q: _ArrayLike) -> _F64: ...
    def bias(self, q: _ArrayLike, qd: _ArrayLike) -> _F64: ...
    def inverse_dynamics(self, q: _ArrayLike, qd: _ArrayLike, qdd: _ArrayLike) -> _F64: ...
    def forward_dynamics(self, q: _ArrayLike, qd: _ArrayLike, tau: _ArrayLike) -> _F64: ...
    def forward_kinematics(self, q: _ArrayLike) -> dict[str, _F64]: ...
    def jacobian(self, q: _ArrayLike) -> _F64: ...

@final
class FuzzySystem:
    """A fuzzy system: the paper's (7x7, center average) or any Mamdani / Takagi-Sugeno system
    read from a .fll (fuzzylite) or .fis (MATLAB) file."""
    @staticmethod
    def fsmc() -> "FuzzySystem": ...
    @staticmethod
    def gain_tuner(kmin: float, kmax: float) -> "FuzzySystem": ...
    @staticmethod
    def slope_tuner(lmin: float, lmax: float, rule: Literal["shrink", "grow"] = "shrink") -> "FuzzySystem": ...
    @staticmethod
    def from_file(
        path: Union[str, "os.PathLike[str]"],
        *,
        profile: Literal["fuzzylite", "matlab"] = "fuzzylite",
        resolution: Optional[int] = None,
    ) -> "FuzzySystem": ...
    @staticmethod
    def from_fis(
        text: str, *, profile: Literal["fuzzylite", "matlab"] = "fuzzylite", resolution: Optional[int] = None
    ) -> "FuzzySystem": ...
    @staticmethod
    def from_fll(
        text: str, *, profile: Literal["fuzzylite", "matlab"] = "fuzzylite", resolution: Optional[int] = None
    ) -> "FuzzySystem": ...
    def to_fll(self) -> str: ...
    def to_fis(self) -> str: ...
    @property
    def profile(self) -> Literal["fuzzylite", "matlab", "paper"]: ...
    @property
    def inputs(self) -> list[str]: ...
    @property
    def outputs(self) -> list[str]: ...
    @staticmethod
    def from_dict(d: dict[str, Any]) -> "FuzzySystem": ...
    def to_dict(self) -> dict[str, Any]: ...
    def evaluate(self, *x: float) -> Any: ...
    def evaluate_many(self, x1: _ArrayLike, x2: Optional[_ArrayLike] = None, *, threads: int = 0) -> _F64: ...
    def surface(
        self,
        n1: int = 41,
        n2: int = 41,
        *,
        inputs: Optional[tuple[Union[int, str], Union[int, str]]] = None,
        output: Optional[Union[int, str]] = None,
        fixed: Optional[dict[str, float]] = None,
    ) -> tuple[_F64, _F64, _F64]: ...
    def ranges(self) -> list[tuple[float, float]]: ...

@final
class Run:
    t: _F64
    q: _F64
    qd: _F64
    q_ref: _F64
    qd_ref: _F64
    e: _F64
    s: _F64
    u: _F64
    k: _F64
    lam: _F64
    d_est: _F64
    metrics: dict[str, list[float]]
    outcome: dict[str, Any]
    scenario: dict[str, Any]
    def __len__(self) -> int: ...

@final
class Simulation:
    t: float
    done: bool
    n_steps: int
    def __new__(cls, scenario: dict[str, Any]) -> "Simulation": ...
    def scenario(self) -> dict[str, Any]: ...
    def reset(self) -> dict[str, Any]: ...
    def step(self, tau: Optional[_ArrayLike] = None) -> dict[str, Any]: ...
    def step_array(self, tau: Optional[_ArrayLike] = None, out: Optional[_F64] = None) -> _F64:
        """One control period; rows q, qd, q_ref, qd_ref, qdd_ref, e, u, s, k, lam, d_est of an (11, 3) array."""
    def run(
        self,
        log: Optional[str] = None,
        *,
        live: Optional[str] = None,
        rate: Optional[float] = None,
        chunk_seconds: float = 1.0,
    ) -> Run: ...
    def metrics(self) -> dict[str, list[float]]: ...

@final
class EnvCore:
    """The native batch behind rafsmc_rs.gym (use ArmEnv / ArmVectorEnv)."""
    num_envs: int
    def __new__(
        cls,
        scenarios: list[dict[str, Any]],
        mode: str,
        action_period: int,
        tau_max: tuple[float, float, float],
        weights: tuple[float, float, float],
        q_limit: float,
        qd_limit: float,
        reach: Optional[dict[str, Any]] = None,
        threads: int = 0,
        dtype: str = "float32",
        max_episode_steps: Optional[int] = None,
    ) -> "EnvCore": ...
    def bounds(self) -> tuple[_F64, _F64]: ...
    def reset(
        self,
        seeds: Optional[list[Optional[int]]] = None,
        mask: Optional[list[bool]] = None,
        scenarios: Optional[list[Optional[dict[str, Any]]]] = None,
    ) -> npt.NDArray[Any]: ...
    def step(
        self, actions: _ArrayLike
    ) -> tuple[npt.NDArray[Any], _F64, npt.NDArray[np.bool_], npt.NDArray[np.bool_], _F64]: ...
    def step_one(self, action: _ArrayLike) -> tuple[npt.NDArray[Any], float, bool, bool, float, float]: ...
    def times(self) -> list[float]: ...
    def _chunk_sizes(self) -> list[int]: ...
    def _shift(self, boundary: int, lanes: int) -> None: ...

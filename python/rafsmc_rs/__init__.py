"""rafsmc_rs: robust adaptive fuzzy sliding-mode control of a 3-DOF planar arm.

The Rust core (dynamics, fuzzy inference, the six control laws of Amer, Sallam and Elawady 2011,
RK4 + zero-order-hold simulation) behind a numpy API. Units are SI: rad, rad/s, N·m, s.

>>> import rafsmc_rs
>>> sim = rafsmc_rs.Simulation(rafsmc_rs.paper_scenario("tracking", "rafsmc-k-lambda"))
>>> run = sim.run()
>>> run.q.shape
(4001, 3)
"""
from ._rafsmc_rs import (
    CONTROLLERS,
    Arm,
    FuzzySystem,
    Run,
    Simulation,
    __version__,
    load_scenario,
    paper_arm,
    paper_scenario,
    read_log,
    recover_log,
    rollouts,
)
from . import study  # Monte-Carlo and sweeps (numpy only)

__all__ = [
    "CONTROLLERS",
    "Arm",
    "FuzzySystem",
    "Run",
    "Simulation",
    "__version__",
    "load_scenario",
    "paper_arm",
    "paper_scenario",
    "read_log",
    "recover_log",
    "rollouts",
    "study",
]

# Gymnasium (≥ 1.0) has no plugin hook: the rafsmc/… ids are registered by `import rafsmc_rs.gym`,
# here when gymnasium is already imported (no cost otherwise), or on demand with
# gymnasium.make("rafsmc_rs.gym:rafsmc/ArmTracking-v0").
import sys as _sys

if "gymnasium" in _sys.modules:
    from . import gym as _gym  # noqa: F401

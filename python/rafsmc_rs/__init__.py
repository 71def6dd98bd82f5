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
    paper_arm,
    paper_scenario,
    read_log,
    recover_log,
    rollouts,
)

__all__ = [
    "CONTROLLERS",
    "Arm",
    "FuzzySystem",
    "Run",
    "Simulation",
    "__version__",
    "paper_arm",
    "paper_scenario",
    "read_log",
    "recover_log",
    "rollouts",
]

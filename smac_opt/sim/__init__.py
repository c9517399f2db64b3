"""Simulation (paper §IV-§V): the smart-block network, inchworm behaviour trees, the executor with its
block ledger, metrics, and the independent replay of a run's event log."""

from .executor import BEHAVIOURS, PAPER_STEP_S, SimConfig, Simulation, simulate
from .ledger import BlockLedger, LedgerError
from .faults import PAPER_CARRY_STEP_FAILURE, Faults
from .bounds import LowerBound, MoveSet, lower_bound
from .metrics import SimResult, lower_bound_s
from .network import BlockNetwork, Delivery, Led, NetworkConfig
from .replay import ReplayReport, replay, replay_file
from .study import StudyResult, fit_makespan, scalability

__all__ = ["BEHAVIOURS", "PAPER_STEP_S", "SimConfig", "Simulation", "simulate", "PAPER_CARRY_STEP_FAILURE",
           "Faults", "SimResult", "lower_bound_s", "LowerBound", "MoveSet", "lower_bound", "BlockNetwork", "Delivery",
           "Led", "NetworkConfig",
           "StudyResult", "fit_makespan", "scalability", "BlockLedger", "LedgerError", "ReplayReport", "replay",
           "replay_file"]

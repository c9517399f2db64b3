"""smac_opt: Symbiotic Multi-Agent Construction - smart blocks and inchworm builders.

The small public API; the stages live in `smac_opt.design`, `smac_opt.kinematics`,
`smac_opt.navigation`, `smac_opt.planning` and `smac_opt.sim` (imported on use: each
pulls in its solvers).
"""

from . import structures
from .errors import (
    InfeasibleDesignError,
    InfeasiblePlanError,
    InvalidInputError,
    InvalidStructureError,
    NoPathError,
    SmacError,
    SolverError,
    UnachievableStructureError,
    UnitError,
    UnknownNameError,
)
from .formats import load_structure, read_structure, save_structure
from .lattice import DIRECTIONS, Direction, Face, Structure
from .planning.achievability import is_achievable, require_achievable, unsupported_cells
from .solvers import SolverInfo

__version__ = "0.1.0"

# The stages' main names, imported on first use (each stage loads its solvers: CasADi, Pinocchio,
# FCL, OMPL, HiGHS), so `import smac_opt` and the CLI stay quick.
_LAZY = {
    "InchwormGeometry": "design", "MassBudget": "design", "size_motor": "design",
    "solve_convex_corner": "design", "optimize_links": "design",
    "Navigator": "navigation", "FaceStar": "navigation", "FaceGraph": "navigation",
    "plan_construction": "planning", "ConstructionPlan": "planning",
    "Site": "site", "simulate": "sim", "SimConfig": "sim", "Faults": "sim", "SimResult": "sim",
    "replay": "sim", "ReplayReport": "sim",
}


def __getattr__(name: str):
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)
    raise AttributeError(f"module 'smac_opt' has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(_LAZY))

__all__ = [
    "DIRECTIONS", "Direction", "Face", "Structure", "structures", "load_structure", "read_structure", "save_structure",
    "is_achievable", "require_achievable", "unsupported_cells", "SolverInfo",
    *_LAZY,
    "SmacError", "InvalidInputError", "InvalidStructureError", "UnitError", "UnknownNameError",
    "UnachievableStructureError", "InfeasibleDesignError", "InfeasiblePlanError", "NoPathError", "SolverError",
]

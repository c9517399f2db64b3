"""The error hierarchy: every failure smac_opt raises on purpose is a `SmacError`.

Each class carries the CLI exit code it maps to: 2 for bad input (the user
must change what they typed), 1 for valid input with no solution (the
structure, design or path does not exist).
"""

from __future__ import annotations

from collections.abc import Sequence


class SmacError(Exception):
    """Root of every error smac_opt raises deliberately."""

    exit_code = 1


class InvalidInputError(SmacError, ValueError):
    """Input that cannot be used as given (malformed, out of range, wrong units)."""

    exit_code = 2


class InvalidStructureError(InvalidInputError):
    """A structure, blueprint file or cell list that is malformed."""


class UnitError(InvalidInputError):
    """A quantity with missing, unknown or wrong-dimension units."""


class UnknownNameError(InvalidInputError, LookupError):
    """A name (built-in structure, motor, planner ...) that does not exist."""


class UnachievableStructureError(SmacError):
    """A structure the bottom-up builder cannot make (paper §IV-A).

    `cells` lists every unsupported cell (x, y, z), bottom layer first.
    """

    def __init__(self, cells: Sequence[tuple[int, int, int]], name: str = "structure"):
        self.cells = tuple(cells)
        shown = ", ".join(str(list(c)) for c in self.cells[:5])
        more = f" and {len(self.cells) - 5} more" if len(self.cells) > 5 else ""
        super().__init__(
            f"{name} is not achievable: {len(self.cells)} unsupported cell(s) "
            f"(upside-down L overhangs): {shown}{more}"
        )


class InfeasibleDesignError(SmacError):
    """A design specification that no parameter choice satisfies."""


class NoPathError(SmacError):
    """No traversable path or motion exists between two stances."""


class SolverError(SmacError):
    """A numerical solver failed or did not converge; its values are not used."""


class InfeasiblePlanError(SmacError):
    """A plan step the real robot cannot carry out (no stance grips the block, no walk reaches it).

    Raised at plan time, before anything is simulated; ``cells`` names the blocks concerned.
    """

    def __init__(self, message: str, cells: Sequence[tuple[int, int, int]] = ()):
        self.cells = tuple(cells)
        super().__init__(message)

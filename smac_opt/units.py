"""Units at the edges: parse user quantities into SI floats and format SI back.

Inside smac_opt everything is SI (m, kg, s, rad, N, N*m). Users type
``3in``, ``76.2mm``, ``30deg/s`` or ``17.5kg-cm``; servo catalogues quote
torque in kg-cm (kilogram-force centimetre, 1 kg-cm = 0.0980665 N*m).
Parsing is done by pint; this module only adds the hobby-servo spellings.
"""

from __future__ import annotations

import math
import re
from functools import lru_cache

from .errors import UnitError

KGCM_IN_NM = 0.0980665
"""One kilogram-force centimetre in newton metres (standard gravity 9.80665 m/s^2)."""

INCH_IN_M = 0.0254

_DIMENSIONS = {
    "length": ("m", "[length]"),
    "angle": ("rad", "[]"),
    "angular_speed": ("rad/s", "1/[time]"),
    "angular_acceleration": ("rad/s**2", "1/[time]**2"),
    "torque": ("N*m", "[mass]*[length]**2/[time]**2"),
    "force": ("N", "[mass]*[length]/[time]**2"),
    "mass": ("kg", "[mass]"),
    "time": ("s", "[time]"),
}

# "kg-cm", "kgcm", "kg.cm", "kgf-cm" all mean kilogram-force centimetre.
_KGCM = re.compile(r"kgf?[-.*·]?cm", re.IGNORECASE)

MAX_QUANTITY_CHARS = 100
"""Longest quantity text read; pint evaluates what it is given, so the input is kept small."""
# pint evaluates powers exactly: "10**10**10" would compute a 10-billion-digit integer.
_POWER = re.compile(r"\*\*|\^")
_EXPONENT = re.compile(r"\s*(\(\s*[-+]?\d{1,2}(\.\d{1,3})?\s*\)|[-+]?\d{1,2}(\.\d{1,3})?)(?!\s*(\*\*|\^|[\d.]))")


def _powers_are_small(text: str) -> bool:
    """Every power raises a unit name, or a bracket with no numbers in it, to a literal of at most two digits."""
    for m in _POWER.finditer(text):
        if not _EXPONENT.match(text, m.end()):
            return False
        base = text[: m.start()].rstrip()
        if base.endswith(")"):
            depth, i = 0, len(base) - 1
            while i >= 0:
                depth += {")": 1, "(": -1}.get(base[i], 0)
                if depth == 0:
                    break
                i -= 1
            if any(ch.isdigit() for ch in base[i:]):
                return False
        elif not base or not (base[-1].isalpha() or base[-1] == "_"):
            return False
    return True


@lru_cache(maxsize=1)
def _registry():
    import pint

    return pint.UnitRegistry()


def parse_quantity(text: str | float, dimension: str, *, default_unit: str | None = None) -> float:
    """Parse ``text`` as a quantity of ``dimension`` and return its SI value.

    ``dimension`` is one of: length, angle, angular_speed, angular_acceleration,
    torque, force, mass, time. A bare number takes ``default_unit``; without
    one it is refused, so a length is never silently read in the wrong unit.
    Raises `UnitError` naming the problem.
    """
    if dimension not in _DIMENSIONS:
        raise UnitError(f"unknown dimension {dimension!r}; expected one of {', '.join(_DIMENSIONS)}")
    si_unit, _ = _DIMENSIONS[dimension]
    raw = str(text).strip()
    if not raw:
        raise UnitError(f"empty {dimension.replace('_', ' ')}")
    if len(raw) > MAX_QUANTITY_CHARS or not raw.isprintable():
        raise UnitError(f"{raw[:40]!r}... is not a quantity (at most {MAX_QUANTITY_CHARS} printable characters); "
                        f"give {_label(dimension)} such as {_EXAMPLES[dimension]}")
    if not _powers_are_small(raw):
        raise UnitError(f"cannot read {raw!r} as {_label(dimension)}: powers apply to units only, with a "
                        f"small whole exponent (e.g. deg/s**2)")
    ureg = _registry()
    spelled = _KGCM.sub("(kilogram_force*centimeter)", raw)
    try:
        number = float(spelled)
    except ValueError:
        number = None
    if number is not None:
        if default_unit is None:
            raise UnitError(f"{raw!r} has no unit; give {_label(dimension)} such as {_EXAMPLES[dimension]}")
        spelled = f"{number} * ({default_unit})"
    try:
        quantity = ureg.Quantity(spelled)
    except Exception as exc:  # pint raises several unrelated types for bad text
        raise UnitError(f"cannot read {raw!r} as a {dimension.replace('_', ' ')}: {exc}") from None
    if not isinstance(quantity, ureg.Quantity):  # pint returns a plain number for "3"
        quantity = ureg.Quantity(quantity, "dimensionless")
    try:
        value = float(quantity.to(si_unit).magnitude)
    except Exception:
        raise UnitError(f"{raw!r} is not a {dimension.replace('_', ' ')} "
                        f"(expected e.g. {_EXAMPLES[dimension]})") from None
    if not math.isfinite(value):
        raise UnitError(f"{raw!r} is not a finite {dimension.replace('_', ' ')}")
    return value


_EXAMPLES = {
    "length": "3in, 76.2mm, 7.62cm or 0.0762m",
    "angle": "90deg or 1.57rad",
    "angular_speed": "30deg/s or 0.52rad/s",
    "angular_acceleration": "60deg/s**2",
    "torque": "17.5kg-cm or 1.7N*m",
    "force": "67.6N",
    "mass": "60g or 0.06kg",
    "time": "20s",
}


def _label(dimension: str) -> str:
    words = dimension.replace("_", " ")
    return ("an " if words[0] in "aeiou" else "a ") + words


def to_kgcm(torque_nm: float) -> float:
    """Convert a torque in N*m to kg-cm (kilogram-force centimetre)."""
    return torque_nm / KGCM_IN_NM


def from_kgcm(torque_kgcm: float) -> float:
    """Convert a torque in kg-cm (kilogram-force centimetre) to N*m."""
    return torque_kgcm * KGCM_IN_NM

"""`MassBudget`: the masses the torque model and the Pinocchio model use.

The paper gives no masses (README, Assumptions). Every value can be overridden; each
default says where it comes from:

- ``servo`` 0.059 kg: the JX PDI-HV5932MG the paper chose, catalog entry in
  ``smac_opt/data/motors.json`` (source: madhephaestus/Hardware-Dimensions,
  ``hobbyServo.json``, "hv5932mg": massKg 0.059). `motors.size_motor`
  replaces it with the selected motor's mass (fixed point).
- ``link_per_m`` 0.30 kg/m: estimate for a 3D-printed PLA shell link of a
  40 x 20 mm section with 2 mm walls (240 mm^2 x 1.24 g/cm^3 = 0.30 g/mm).
- ``foot`` 0.12 kg: estimate for one gripper: dowel-pin plate with four
  1/2 in pins, the actuated 4-40 screw drive and Allen key, NFC antenna.
- ``block`` 0.15 kg: estimate for a 3 in smart block: hollow printed shell
  (six 76.2 mm faces x 2 mm x 1.24 g/cm^3 = 86 g), 600 mAh LiPo (~15 g,
  paper §III-C), boards, NFC and LEDs (~20 g), screw mechanism (~25 g).
- ``electronics`` 0.05 kg: estimate for the controller boards (Teensy 3.6,
  Raspberry Pi Zero), encoders and wiring, lumped at the middle joint.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

from ..errors import InvalidInputError


@dataclass(frozen=True)
class MassBudget:
    """Point masses in kg (link mass per metre in kg/m).

    ``servo``: one joint servo, lumped at its joint (5 joints).
    ``link_per_m``: link structure per metre, lumped at each link's midpoint.
    ``foot``: one foot/gripper (dowel plate, screw drive, Allen key, NFC), at the foot.
    ``block``: a carried smart block, at the carrying foot's face offset by L/2.
    ``electronics``: controller boards (Teensy 3.6, Raspberry Pi Zero), at the middle joint.
    """

    servo: float = 0.059
    link_per_m: float = 0.30
    foot: float = 0.12
    block: float = 0.15
    electronics: float = 0.05

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            if not (math.isfinite(v) and v >= 0):
                raise InvalidInputError(f"MassBudget.{f.name} must be a non-negative mass, got {v!r}")

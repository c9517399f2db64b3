"""Kinematics of the SMAC inchworm (paper §III-B): docks on faces, FK, analytic IK, Pinocchio and FCL models,
and the one-step reachability map Face* uses.

Conventions are in `smac_opt.kinematics.model` (joint zero pose, signs) and
`smac_opt.kinematics.docking` (sole frames on lattice faces). SI units.
"""

from .collision import (CONTACT_TOL, DEFAULT_MARGIN, FLOOR, CollisionChecker, CollisionWorld, Contact,
                        Stance)
from .docking import Carry, Dock, Foot, reference_axis, sole_frame
from .ik import (IKBatch, IKResult, IKSolution, Unreachable, solve_ik, solve_ik_docks, solve_ik_frames,
                 solve_ik_many)
from .model import FRAME_NAMES, ChainPose, forward_kinematics, wrap_angle
from .pinocchio_model import PinocchioRobot, build_pinocchio_model
from .reachability import (CANONICAL_ANCHOR, ReachabilityMap, ReachableStep, RelativeFace, StepKind,
                           reachability_map, reachable_faces, to_absolute, to_absolute_dock, to_relative,
                           to_relative_dock)

__all__ = [
    "CANONICAL_ANCHOR", "CONTACT_TOL", "DEFAULT_MARGIN", "FLOOR", "FRAME_NAMES",
    "Carry", "ChainPose", "CollisionChecker", "CollisionWorld", "Contact", "Dock", "Foot",
    "IKBatch", "IKResult", "IKSolution", "PinocchioRobot", "ReachabilityMap", "ReachableStep",
    "RelativeFace", "Stance", "StepKind", "Unreachable",
    "build_pinocchio_model", "forward_kinematics", "reachability_map", "reachable_faces", "reference_axis",
    "sole_frame", "solve_ik", "solve_ik_docks", "solve_ik_frames", "solve_ik_many", "to_absolute", "to_absolute_dock",
    "to_relative", "to_relative_dock", "wrap_angle",
]

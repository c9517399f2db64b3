"""A stance's validity test in C++: Pinocchio places the robot's parts, coal tests them.

`CollisionChecker.is_free` and its batch forms run here. One call of
``pinocchio.computeCollisions`` does the forward kinematics, places the
parts and tests every pair, with no Python in between (COOKBOOK §4.1):

* the parts are `collision.robot_parts`, the same shapes as the FCL model,
  each on the Pinocchio joint of its chain frame (`pinocchio_model`; the
  base foot and a block it holds on the universe). This robot is docked at
  the origin and shared by every stance (`CoalRobot`), so a stance costs
  only its octree;
* the blocks near the stance are one coal ``OcTree`` of voxels of side L
  (the lattice itself: a voxel is a cell), built from the cells with an
  exposed face, as the FCL world is, when a verdict needs it; it is dropped
  when a change falls within reach, or to keep only `OCTREES_KEPT` built
  (`CoalStance`); it is placed in the base sole's frame;
* the floor is a half-space z <= 0, present only when the robot can reach it;
* the pairs are the FCL model's: every moving part against the blocks and
  the floor, and the non-adjacent parts against each other.

Measured on pyramid-316 (2-core machine, 20,000 random poses): 14 µs a
verdict against 38 µs for the FCL model in Python, the same verdicts; the
pyramid-316 x 4 build with OMPL timing gives the same event log. The FCL
model stays as `CollisionChecker.contacts` (which part touches which block),
and the tests check the two against each other.
"""

from __future__ import annotations

import threading
from collections import OrderedDict
from collections.abc import Callable

import numpy as np

from ..design.geometry import InchwormGeometry
from .docking import Carry, Foot
from .model import BASE_ANKLE, J2, J3, J4, TIP_SOLE, rigid_inverse
from .pinocchio_model import build_pinocchio_model

_JOINT_OF_FRAME = {BASE_ANKLE: 1, J2: 2, J3: 3, J4: 4, TIP_SOLE: 5}
"""The Pinocchio joint (chain order) that carries each chain frame a moving part is placed in."""


class CoalRobot:
    """One robot in its base sole frame, shared by every stance with the same parts and pairs.

    A Pinocchio model docked at the origin, with the parts (`collision.PartShape` in chain order,
    ``shapes`` their coal shapes) on their joints, the (i, j) ``pairs`` of parts to test against
    each other, and a slot for the blocks (and the floor, with ``floor``) that each `CoalStance`
    fills with its own octree, placed in the base sole frame, when it asks for a verdict.
    """

    def __init__(self, geometry: InchwormGeometry, base_foot: Foot, carrying: Carry, parts, shapes, pairs, *,
                 floor: bool):
        import coal
        import pinocchio as pin

        self._pin = pin
        robot = build_pinocchio_model(geometry, base_foot=base_foot, carrying=carrying)
        self._model, self._data = robot.model, robot.model.createData()
        gm = self._gm = pin.GeometryModel()
        for p, shape in zip(parts, shapes):
            local = pin.SE3(np.eye(3), np.asarray(p.centre, dtype=float))
            gm.addGeometryObject(pin.GeometryObject(p.name, 0 if p.static else _JOINT_OF_FRAME[p.frame], local, shape))
        self._world = [gm.addGeometryObject(pin.GeometryObject(
            "blocks", 0, pin.SE3.Identity(), coal.makeOctree(np.zeros((0, 3)), geometry.block_side)))]
        if floor:
            self._world.append(gm.addGeometryObject(pin.GeometryObject(
                "floor", 0, pin.SE3.Identity(), coal.Halfspace(np.array([0.0, 0.0, 1.0]), 0.0))))
        for i, j in pairs:
            gm.addCollisionPair(pin.CollisionPair(i, j))
        for i, p in enumerate(parts):
            if not p.static:
                for k in self._world:
                    gm.addCollisionPair(pin.CollisionPair(i, k))
        self._gd = pin.GeometryData(gm)
        # Pinocchio's requests compute no contacts, and then coal's octree test is wrong: on a
        # pyramid-316 build it called 13 poses free with a link or foot 0.2 to 35 mm deep in a
        # block (coal on that block alone, FCL, and the same octree with contacts all find the
        # collision). With contacts it disagreed with FCL on 3 poses of that build, each within
        # a micrometre of touching.
        for request in self._gd.collisionRequests:
            request.enable_contact = True
        self._owner: CoalStance | None = None

    def free(self, stance: CoalStance, qc) -> bool:
        """True when no pair touches at the chain-ordered configuration ``qc`` (5,), with the blocks of
        ``stance`` (Pinocchio's collision functors read each object's current shape and placement)."""
        if self._owner is not stance:
            objects = self._gm.geometryObjects
            objects[self._world[0]].geometry = stance.octree()
            for k in self._world:
                objects[k].placement = stance.world_in_base
            self._owner = stance
        return not self._pin.computeCollisions(self._model, self._data, self._gm, self._gd, qc, True)

    def forget(self, stance: CoalStance) -> None:
        """``stance``'s blocks changed: fill the slot again at its next verdict."""
        if self._owner is stance:
            self._owner = None


OCTREES_KEPT = 256
"""Octrees kept built in each thread, the most recently used (about 60 kB each for 400 cells). A
stance whose octree was dropped builds it again, about 50 µs, at its next verdict. Measured on
pyramid-11324 x 16: peak memory 4.13 GiB keeping 2,048, 3.73 GiB keeping 256, with no time
lost (plan 217 and 199 s, simulation 227 and 198 s, another job beside both)."""

_THREAD = threading.local()
"""Each thread's C++ state: its robot models (`shared_robot`) and the octrees kept built."""


class CoalStance:
    """One stance: the base sole's world pose ``base`` (4x4, m) and the blocks near it, read from
    ``blocks()`` (cells (K, 3)) into an octree when a verdict needs it, tested with the shared
    ``robot``. `free` takes chain-ordered configurations (rad)."""

    def __init__(self, robot: CoalRobot, base: np.ndarray, blocks: Callable[[], np.ndarray], block_side: float):
        import coal
        import pinocchio as pin

        self.robot, self.block_side, self._coal = robot, block_side, coal
        self.world_in_base = pin.SE3(rigid_inverse(base))
        self._blocks = blocks       # kept instead of the cells: a stance holds no copy of them
        self._octree = None

    def free(self, qc) -> bool:
        """True when no tested pair touches at the chain-ordered configuration ``qc`` (5,)."""
        return self.robot.free(self, qc)

    def octree(self):
        """The blocks as a coal ``OcTree``, built now if it was not kept (`OCTREES_KEPT`)."""
        if self._octree is None:
            centres = (np.asarray(self._blocks(), dtype=float) + 0.5) * self.block_side
            self._octree = self._coal.makeOctree(centres.reshape(-1, 3), self.block_side)
        kept = _THREAD.__dict__.setdefault("octrees", OrderedDict())
        kept[self] = None
        kept.move_to_end(self)
        while len(kept) > OCTREES_KEPT:
            kept.popitem(last=False)[0].drop()
        return self._octree

    def drop(self) -> None:
        """Let the octree go; the next verdict reads ``blocks()`` again (they changed, or to save memory)."""
        self._octree = None
        self.robot.forget(self)


def shared_robot(geometry: InchwormGeometry, base_foot: Foot, carrying: Carry, parts, pairs, *, floor: bool,
                 shape: Callable) -> CoalRobot:
    """This thread's `CoalRobot` for these arguments, built at the first call (``shape(part)``: a
    part's coal shape). The stances of a thread share it, swapping their blocks in, so threads must
    not."""
    robots = _THREAD.__dict__.setdefault("robots", {})
    key = (geometry, base_foot, carrying, parts, tuple(pairs), floor)
    if key not in robots:
        robots[key] = CoalRobot(geometry, base_foot, carrying, parts, [shape(p) for p in parts], pairs, floor=floor)
    return robots[key]

"""A stance's validity test in C++: Pinocchio places the robot's parts, coal tests them.

`CollisionChecker.is_free` and its batch forms run here. One call of
``pinocchio.computeCollisions`` does the forward kinematics, places the
parts and tests every pair, with no Python in between (COOKBOOK §4.1):

* the parts are `collision.robot_parts`, the same shapes as the FCL model,
  each on the Pinocchio joint of its chain frame (`pinocchio_model`; the
  base foot and a block it holds on the universe);
* the blocks near the stance are one coal ``OcTree`` of voxels of side L
  (the lattice itself: a voxel is a cell), built from the cells with an
  exposed face, as the FCL world is, and rebuilt only when those cells
  change;
* the floor is a half-space z <= 0, present only when the robot can reach it;
* the pairs are the FCL model's: every moving part against the blocks and
  the floor, and the non-adjacent parts against each other.

Measured on pyramid-316 (2-core machine, 20,000 random poses): 14 µs a
verdict against 38 µs for the FCL model in Python, the same verdicts. The FCL
model stays as `CollisionChecker.contacts` (which part touches which block),
and the tests check the two against each other.
"""

from __future__ import annotations

import numpy as np

from ..design.geometry import InchwormGeometry
from .docking import Carry, Foot
from .model import BASE_ANKLE, J2, J3, J4, TIP_SOLE
from .pinocchio_model import build_pinocchio_model

_JOINT_OF_FRAME = {BASE_ANKLE: 1, J2: 2, J3: 3, J4: 4, TIP_SOLE: 5}
"""The Pinocchio joint (chain order) that carries each chain frame a moving part is placed in."""


class CoalStance:
    """The parts of one stance and the blocks near it, as a Pinocchio `GeometryModel` over coal.

    ``parts``: `collision.PartShape` in chain order and ``shapes`` their coal shapes; ``pairs``:
    the (i, j) part pairs to test against each other; ``base`` (4x4, m): the base sole's world pose; ``floor``: test the
    half-space z <= 0 too. `free` takes chain-ordered configurations (rad).
    """

    def __init__(self, geometry: InchwormGeometry, base: np.ndarray, base_foot: Foot, carrying: Carry,
                 parts, shapes, pairs, *, floor: bool):
        import coal
        import pinocchio as pin

        self._pin, self._coal = pin, coal
        self.block_side = geometry.block_side
        robot = build_pinocchio_model(geometry, base_pose=base, base_foot=base_foot, carrying=carrying)
        self._model, self._data = robot.model, robot.model.createData()
        gm = pin.GeometryModel()
        base_se3 = pin.SE3(base)
        for p, shape in zip(parts, shapes):
            local = pin.SE3(np.eye(3), np.asarray(p.centre, dtype=float))
            joint, placement = (0, base_se3 * local) if p.static else (_JOINT_OF_FRAME[p.frame], local)
            gm.addGeometryObject(pin.GeometryObject(p.name, joint, placement, shape))
        self._cells = np.zeros((0, 3), dtype=np.int64)
        self._blocks = gm.addGeometryObject(pin.GeometryObject("blocks", 0, pin.SE3.Identity(), self._octree()))
        others = [self._blocks]
        if floor:
            others.append(gm.addGeometryObject(pin.GeometryObject(
                "floor", 0, pin.SE3.Identity(), coal.Halfspace(np.array([0.0, 0.0, 1.0]), 0.0))))
        for i, j in pairs:
            gm.addCollisionPair(pin.CollisionPair(i, j))
        for i, p in enumerate(parts):
            if not p.static:
                for k in others:
                    gm.addCollisionPair(pin.CollisionPair(i, k))
        self._gm = gm
        self._gd = self._data_of(gm)

    def set_blocks(self, cells: np.ndarray) -> None:
        """Test against the blocks at ``cells`` (K, 3) from now on; nothing is rebuilt if they are the same."""
        if np.array_equal(cells, self._cells):
            return
        self._cells = cells
        self._gm.geometryObjects[self._blocks].geometry = self._octree()
        self._gd = self._data_of(self._gm)

    def free(self, qc) -> bool:
        """True when no tested pair touches at the chain-ordered configuration ``qc`` (5,)."""
        return not self._pin.computeCollisions(self._model, self._data, self._gm, self._gd, qc, True)

    def _data_of(self, gm):
        """Fresh `GeometryData` whose queries compute contacts.

        Pinocchio's requests do not (``enable_contact`` False), and then coal's octree test
        is wrong: on a pyramid-316 build it called 13 poses free with a link or foot 0.2 to
        35 mm deep in a block (coal on that block alone, FCL, and the same octree with
        contacts all find the collision). With contacts, it disagreed with FCL on 3 poses
        of that build, each within a micrometre of touching."""
        gd = self._pin.GeometryData(gm)
        for request in gd.collisionRequests:
            request.enable_contact = True
        return gd

    def _octree(self):
        centres = (self._cells.astype(float) + 0.5) * self.block_side
        return self._coal.makeOctree(centres.reshape(-1, 3), self.block_side)


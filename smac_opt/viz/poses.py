"""Robot poses along a run's event log: closed-form IK of the logged faces, then FK (for `viz.scene`).

A robot's *track* is a list of samples: a time (s), the seven chain points
(foot 1 sole, foot 1 ankle offset, J2, J3, J4, foot 2 ankle offset, foot 2
sole, in block sides L, foot 1 first whichever foot is anchored) and each
sole's x and z axes. The points come from forward kinematics
(`kinematics.model.forward_kinematics`, the path `viz.robot.plot_robot`
draws), batched over all samples, of joint angles (rad) from the closed-form
IK (`kinematics.ik.solve_ik_docks`) of the faces the log names; the branches
of one relative pose are cached, as `sim.replay` caches reach.

Sampling: a step at its start, after the moving foot disengages
(``standoff`` above its face, at ``start + disengage_s``), at ``substeps``
joint-space points of the swing (the short way round each joint), above the
goal face (``engage_s`` before the end) and docked at the end; a failed step
swings toward the goal and back. A pick, placement, removal or return brings
the free foot above its target halfway through the action and docks it (its
sole on the block's far face, one L out) at the event's end. Renderers
interpolate linearly between samples.

Assumptions (the log is silent): the anchored foot's dowel yaw is 0 (J1
turns the leg plane, so the shape is the same for any yaw); of the IK
branches over the four yaws of the target, the one nearest the current
joint angles is taken (continuity); at the start the free foot hovers
``standoff`` above a face two cells from the anchor.
"""

from __future__ import annotations

import logging
from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from ..design.geometry import InchwormGeometry
from ..kinematics.docking import Carry, Dock, Foot, sole_frame
from ..kinematics.ik import solve_ik_docks
from ..kinematics.model import BASE_ANKLE, BASE_SOLE, J2, J3, J4, TIP_ANKLE, TIP_SOLE, forward_kinematics
from ..lattice import Direction, Face

log = logging.getLogger(__name__)

POINTS = 7
"""Chain points per robot sample: foot-1 sole, foot-1 ankle offset, J2, J3, J4, foot-2 ankle offset, foot-2 sole."""
DEFAULT_STANDOFF = 0.25
"""Height (L) of a disengaged foot above its face while it swings."""


@dataclass(frozen=True, eq=False)
class RobotTrack:
    """One robot's poses: ``t`` (n,) s; ``points`` (n, 7, 3) in L; ``axes`` (n, 2, 2, 3): per foot
    (1, 2) the sole's x and z unit vectors; ``stopped_at`` s (inf if never lifted off)."""

    id: int
    t: np.ndarray
    points: np.ndarray
    axes: np.ndarray
    stopped_at: float = float("inf")

    def at(self, time: float) -> tuple[np.ndarray, np.ndarray]:
        """(points (7, 3), axes (2, 2, 3)) at ``time`` (s), linearly interpolated between samples."""
        t = self.t
        k = int(np.searchsorted(t, time, side="right"))
        if k <= 0:
            return self.points[0], self.axes[0]
        if k >= len(t):
            return self.points[-1], self.axes[-1]
        span = t[k] - t[k - 1]
        w = 0.0 if span <= 0 else (time - t[k - 1]) / span
        return ((1 - w) * self.points[k - 1] + w * self.points[k],
                (1 - w) * self.axes[k - 1] + w * self.axes[k])


def fk_points(geometry: InchwormGeometry, anchor: Face, anchor_foot: int, q, base_carries: bool = False
              ) -> tuple[np.ndarray, np.ndarray]:
    """The robot docked by ``anchor_foot`` on ``anchor`` (yaw 0) at ``q`` (rad, J1..J5): chain points
    (7, 3) in L, foot 1 first, and each sole's (x, z) axes (2, 2, 3). ``base_carries``: the anchored
    foot holds a block docked on ``anchor`` (its sole one L out). The FK path of `viz.robot.plot_robot`."""
    pts, axes = fk_many(geometry, [anchor], [anchor_foot], np.asarray(q, dtype=float)[None], [base_carries])
    return pts[0], axes[0]


def fk_many(geometry: InchwormGeometry, anchors: Sequence[Face], feet: Sequence[int], q: np.ndarray,
            base_carries: Sequence[bool]) -> tuple[np.ndarray, np.ndarray]:
    """`fk_points` of N samples at once: (N, 7, 3) points in L and (N, 2, 2, 3) sole axes."""
    L, off = geometry.block_side, geometry.foot_offset
    n = len(anchors)
    pts, axes = np.zeros((n, POINTS, 3)), np.zeros((n, 2, 2, 3))
    if n == 0:
        return pts, axes
    bases: dict[tuple[Face, bool], np.ndarray] = {}
    for key in zip(anchors, (bool(c) for c in base_carries)):
        if key not in bases:
            bases[key] = sole_frame(Dock(key[0], 0), L, key[1])
    base = np.array([bases[key] for key in zip(anchors, (bool(c) for c in base_carries))])
    feet = np.asarray(feet, dtype=int)
    ankle = np.array([off, 0.0, 0.0, 1.0])
    for foot in (1, 2):
        sel = np.flatnonzero(feet == foot)
        if not len(sel):
            continue
        local = forward_kinematics(geometry, q[sel], base_foot=foot).frames       # (k, 7, 4, 4)
        F = np.einsum("kij,knjl->knil", base[sel], local)
        chain = np.stack([F[:, BASE_SOLE, :3, 3], (F[:, BASE_ANKLE] @ ankle)[:, :3], F[:, J2, :3, 3],
                          F[:, J3, :3, 3], F[:, J4, :3, 3], (F[:, TIP_ANKLE] @ ankle)[:, :3],
                          F[:, TIP_SOLE, :3, 3]], axis=1) / L
        ax = np.stack([np.stack([F[:, BASE_SOLE, :3, 0], F[:, BASE_SOLE, :3, 2]], axis=1),
                       np.stack([F[:, TIP_SOLE, :3, 0], F[:, TIP_SOLE, :3, 2]], axis=1)], axis=1)
        if foot == 2:  # foot 1 first
            chain, ax = chain[:, ::-1], ax[:, ::-1]
        pts[sel], axes[sel] = chain, ax
    return pts, axes


def _wrap(a: np.ndarray) -> np.ndarray:
    """Angles (rad) wrapped into [-pi, pi)."""
    return (a + np.pi) % (2 * np.pi) - np.pi


@lru_cache(maxsize=1 << 16)
def face_of(text: str) -> Face:
    """`Face.parse`, cached: a log names the same faces again and again."""
    return Face.parse(text)


class RobotPoser:
    """One robot's pose along the log: its anchor, joint angles and the FK samples so far."""

    def __init__(self, geometry: InchwormGeometry, anchor: Face, anchor_foot: int, standoff: float,
                 substeps: int, engage_s: float, disengage_s: float, cache: dict | None = None):
        self.g, self.L = geometry, geometry.block_side
        self.standoff, self.substeps = standoff * geometry.block_side, max(0, int(substeps))
        self.engage_s, self.disengage_s = engage_s, disengage_s
        self.anchor, self.anchor_foot = anchor, anchor_foot
        self.held: dict[int, int | None] = {1: None, 2: None}
        self.samples: list[tuple[float, Face, int, np.ndarray, bool]] = []
        self.cache: dict[tuple, np.ndarray] = {} if cache is None else cache
        self.q = self._initial_q()
        self._sample(0.0, self.q)

    # ---- IK / FK --------------------------------------------------------------------------------
    def carry(self) -> Carry:
        free = 3 - self.anchor_foot
        if self.held.get(free) is not None:
            return Carry.TIP
        if self.held.get(self.anchor_foot) is not None:
            return Carry.BASE
        return Carry.NONE

    def ik(self, target: Face, carry: Carry, standoff: float = 0.0, near=None) -> np.ndarray | None:
        """Joint angles (rad) putting the free foot on ``target`` (``standoff`` m above it), nearest ``near``.

        The branches depend only on the target relative to the anchor (the anchor's yaw is 0), so
        they are cached by that relative pose, as `sim.replay` does."""
        rel = tuple(t - a for t, a in zip(target.cell, self.anchor.cell))
        key = (self.anchor.direction, rel, target.direction, self.anchor_foot, carry, standoff)
        sols = self.cache.get(key)
        if sols is None:
            origin, goal = Face((0, 0, 0), self.anchor.direction), Face(rel, target.direction)
            res = solve_ik_docks(self.g, Dock(origin, 0), [Dock(goal, y) for y in range(4)],
                                 base_foot=Foot(self.anchor_foot), carrying=carry, standoff=standoff)
            sols = np.array([s.q for r in res for s in r.solutions], dtype=float).reshape(-1, 5)
            self.cache[key] = sols
        if not len(sols):
            return None
        ref = self.q if near is None else near
        d = np.abs(_wrap(sols - ref)).sum(axis=1)
        return sols[int(np.argmin(d))].copy()

    def _initial_q(self) -> np.ndarray:
        """A hover pose: the free foot ``standoff`` above a face 2 (else 1, 3) cells off in the anchor's plane."""
        a = self.anchor
        for d in Direction:
            if d.axis == a.direction.axis:
                continue
            for k in (2, 1, 3):
                far = Face(tuple(c + k * v for c, v in zip(a.cell, d.vector)), a.direction)
                res = solve_ik_docks(self.g, Dock(a, 0), [Dock(far, 0)], base_foot=Foot(self.anchor_foot),
                                     standoff=self.standoff)
                if res[0].solutions:
                    return np.asarray(res[0].solutions[0].q, dtype=float)
        return np.zeros(5)

    def _sample(self, t: float, q: np.ndarray) -> None:
        if self.samples and self.samples[-1][0] == t:  # the previous action ended in this pose
            return
        self.samples.append((float(t), self.anchor, self.anchor_foot, np.array(q, dtype=float),
                             self.carry() is Carry.BASE))

    def _move(self, times: Sequence[float], qs: Sequence[np.ndarray]) -> None:
        """Samples at ``times`` along joint-space segments through ``qs`` (the first is the current q)."""
        for k in range(1, len(qs)):
            t0, t1, q0, q1 = times[k - 1], times[k], qs[k - 1], qs[k]
            dq = _wrap(q1 - q0)  # the short way round
            n = self.substeps + 1 if k == len(qs) // 2 else 1
            for j in range(1, n + 1):
                w = j / n
                self._sample(t0 + w * (t1 - t0), q0 + w * dq)
        self.q = np.asarray(qs[-1], dtype=float)

    # ---- actions --------------------------------------------------------------------------------
    def step(self, ev: dict, failed: bool = False) -> None:
        start, t = float(ev["start"]), float(ev["t"])
        anchor, anchor_foot = face_of(ev["anchor"]), int(ev["anchor_foot"])
        src, to = (None if ev.get("from") is None else face_of(ev["from"])), face_of(ev["to"])
        if (anchor, anchor_foot) != (self.anchor, self.anchor_foot):
            self.anchor, self.anchor_foot = anchor, anchor_foot
            if src is not None and (q := self.ik(src, self.carry())) is not None:
                self.q = q
        carry = self.carry()
        self._sample(start, self.q)
        q_lift = self.ik(src, carry, self.standoff) if src is not None else None
        q_end = self.ik(to, carry)
        if q_end is None:
            log.warning("no IK pose for %s from %s: robot drawn still", to, anchor)
            self._sample(t, self.q)
            return
        q_above = self.ik(to, carry, self.standoff, near=q_end)
        t_lift = min(start + (self.disengage_s if src is not None else 0.0), t)
        t_above = max(t - self.engage_s, t_lift)
        qs, times = [self.q], [start]
        if q_lift is not None:
            qs.append(q_lift)
            times.append(t_lift)
        if failed:  # a slip: up toward the goal and back
            mid = q_above if q_above is not None else q_end
            self._move(times + [0.5 * (times[-1] + t), t], qs + [mid, qs[-1]])
            self.q = qs[0]
            self._sample(t, self.q)
            return
        if q_above is not None:
            qs.append(q_above)
            times.append(t_above)
        qs.append(q_end)
        times.append(t)
        self._move(times, qs)
        # both feet docked: the moved foot is the new anchor; re-express the pose from it
        old_anchor = self.anchor
        self.anchor, self.anchor_foot = to, int(ev["foot"])
        if (q := self.ik(old_anchor, self.carry())) is not None:
            self.q = q

    def lift(self, ev: dict) -> None:
        start, t, face = float(ev["start"]), float(ev["t"]), face_of(ev["face"])
        self._sample(start, self.q)
        q = self.ik(face, self.carry(), self.standoff)
        if q is not None:
            self._move([start, t], [self.q, q])

    def reach(self, ev: dict, target: Face, holding: bool) -> None:
        """A pick, placement, removal or return: the free foot (holding a block or not) goes above
        ``target`` by mid-action and docks on it (its block's male face on it) at the end."""
        start, t = float(ev["start"]), float(ev["t"])
        stance = face_of(ev["stance"]) if "stance" in ev else self.anchor
        if stance != self.anchor:
            self.anchor = stance
        carry = Carry.TIP  # held or about to be: the sole sits on the block's far face, one L out
        q_end = self.ik(target, carry)
        self._sample(start, self.q)
        if q_end is None:
            self._sample(t, self.q)
            return
        q_above = self.ik(target, carry, self.standoff, near=q_end)
        mid = 0.5 * (start + t)
        if q_above is not None:
            self._move([start, mid, t], [self.q, q_above, q_end])
        else:
            self._move([start, t], [self.q, q_end])

    def track(self, rid: int, t_end: float, stopped_at: float) -> RobotTrack:
        """The samples so far, through FK in one batch, as a `RobotTrack` (held still to ``t_end``)."""
        if self.samples[-1][0] < t_end:
            self._sample(t_end, self.q)
        t = np.array([s[0] for s in self.samples])
        order = np.argsort(t, kind="stable")
        pts, axes = fk_many(self.g, [s[1] for s in self.samples], [s[2] for s in self.samples],
                            np.array([s[3] for s in self.samples]), [s[4] for s in self.samples])
        return RobotTrack(rid, t[order], pts[order], axes[order], stopped_at)

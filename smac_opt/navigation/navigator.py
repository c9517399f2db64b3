"""Navigation: Face* footsteps, then a timed, collision-free joint motion for every step.

For each step of a `FacePath`:

1. *retreat*: the swinging foot lifts straight along its face normal to the
   disengaged pose (IK at a few stand-offs, the branch kept continuous);
2. *transfer*: from the disengaged pose to the pose above the goal, a
   straight line in joint space where the FCL model of the anchored stance
   finds it collision-free, else a path OMPL plans with that model as
   validity checker;
3. *approach*: straight down the goal's normal to the engaged pose;
4. the joint path is timed by the minimum-time QP (`timing`, Clarabel) at the
   paper's 30 deg/s and the sizing ramp; Pinocchio RNEA along it gives the
   peak joint torques.

Motions are cached like step checks: by the relative step and the
occupancy of the cells the motion passes near, so repeated geometry costs
nothing; where blocks near it changed, a cached motion is checked again and
reused if it is still collision-free. The time of a step adds the gripper's
engage and disengage times, 20 s and 10 s on average in the paper (§V-B).
"""

from __future__ import annotations

import dataclasses
import logging
import time
from collections.abc import Iterable
from dataclasses import dataclass, field

import numpy as np

from ..design.geometry import InchwormGeometry
from ..design.mass import MassBudget
from ..errors import NoPathError
from ..kinematics import Dock, Stance, build_pinocchio_model
from ..kinematics.docking import Foot
from ..kinematics.reachability import to_relative_dock
from ..lattice import Face, Structure
from .facegraph import FaceGraph
from .facestar import FacePath, FaceStar
from .motion import MotionConfig, densify, plan_joint_path
from ..site import FloorExtent
from .steps import StepPlan
from .timing import JointTrajectory, TimingLimits, time_parameterize

log = logging.getLogger(__name__)

PAPER_ENGAGE_S = 20.0
"""Average gripper engage time (paper §V-B, "Inching and gripping test")."""
PAPER_DISENGAGE_S = 10.0
"""Average gripper disengage time (paper §V-B)."""
LIFT_SAMPLES = 4
"""IK stand-offs per straight retreat or approach."""


@dataclass(frozen=True)
class StepMotion:
    """The timed motion of one step and the peak |torque| per joint along it (N*m, J1..J5)."""

    step: StepPlan
    trajectory: JointTrajectory
    peak_torque: tuple[float, ...]
    planned: bool
    """False when the motion came from the cache."""


@dataclass(frozen=True)
class Navigation:
    """Footsteps and motions from start to goal, with times (s) and planner statistics."""

    path: FacePath
    motions: tuple[StepMotion, ...]
    engage_s: float
    disengage_s: float
    ompl_calls: int
    motion_cache_hits: int
    wall_s: float = field(compare=False)
    replans: int = 0
    """Face* searches repeated because a step's checkpoints passed but OMPL found no motion."""

    @property
    def motion_time_s(self) -> float:
        return sum(m.trajectory.duration for m in self.motions)

    @property
    def total_time_s(self) -> float:
        """Motion time plus one engage per step and one disengage per step whose foot was docked
        (a foot that starts free, as after a pick or a place, has nothing to disengage)."""
        return self.motion_time_s + sum(self.step_overhead_s(s) for s in self.path.steps)

    def step_overhead_s(self, step: StepPlan) -> float:
        """Gripper time of one step (s): the engage, and the disengage if its foot was docked."""
        return self.engage_s + (self.disengage_s if step.source is not None else 0.0)

    @property
    def peak_torque(self) -> tuple[float, ...]:
        """Peak |torque| per joint over the whole navigation (N*m)."""
        if not self.motions:
            return (0.0,) * 5
        return tuple(np.max([m.peak_torque for m in self.motions], axis=0).tolist())


class Navigator:
    """Face* plus motion planning on one structure; caches persist across queries."""

    def __init__(self, structure: Structure | FaceGraph, geometry: InchwormGeometry | None = None, *,
                 masses: MassBudget | None = None, floor: FloorExtent | None = None,
                 motion: MotionConfig = MotionConfig(), limits: TimingLimits = TimingLimits(),
                 engage_s: float = PAPER_ENGAGE_S, disengage_s: float = PAPER_DISENGAGE_S,
                 cost: str = "inching", seed: int = 0, max_replans: int = 10):
        self.facestar = FaceStar(structure, geometry, floor=floor, cost=cost)
        self.geometry = self.facestar.geometry
        self.masses = masses or MassBudget()
        self.motion, self.limits, self.seed, self.max_replans = motion, limits, seed, max_replans
        self.engage_s, self.disengage_s = float(engage_s), float(disengage_s)
        self._motions: dict = {}
        self._models: dict = {}
        self._peaks: dict = {}              # (model key, id(trajectory)) -> (trajectory, peak torques)
        self.ompl_calls = 0
        self.motion_cache_hits = 0

    @property
    def checker(self):
        return self.facestar.checker

    def update(self, graph) -> None:
        """Navigate on ``graph`` from now on (a `FaceGraph` after blocks were placed); caches are kept,
        each entry being reused only where the blocks near it are unchanged."""
        self.facestar.update(graph)

    def navigate(self, start: Face, goal: Face, *, start_foot: Foot = Foot.ONE, carrying_foot: Foot | None = None,
                 occupied: Iterable[Face] = (), motions: bool = True, weight: float = 1.0,
                 start_source: Face | None = None, goal_foot: Foot | None = None,
                 max_expansions: int = 20_000) -> Navigation:
        """Footsteps from ``start`` (that foot docked, the other free or on ``start_source``) to
        ``goal``, with timed motions (``weight``, ``goal_foot``: see `FaceStar.path`)."""
        t0 = time.perf_counter()
        calls0, hits0 = self.ompl_calls, self.motion_cache_hits
        for replan in range(self.max_replans + 1):
            path = self.facestar.path(start, goal, start_foot=start_foot, carrying_foot=carrying_foot,
                                      occupied=occupied, weight=weight, start_source=start_source,
                                      goal_foot=goal_foot, max_expansions=max_expansions)
            if not motions:
                return Navigation(path, (), self.engage_s, self.disengage_s, 0, 0, time.perf_counter() - t0, replan)
            out, q_from = [], None
            try:
                for k, step in enumerate(path.steps):
                    out.append(self.step_motion(step, q_from, seed=self.seed + k))
                    q_from = np.asarray(step.q_engaged)
            except NoPathError as exc:  # the checkpoints passed but no motion joins them: search again without it
                log.info("replanning around %s -> %s: %s", step.anchor, step.target, exc)
                self.checker.forbid(step, q_from, "no collision-free motion")
                continue
            return Navigation(path, tuple(out), self.engage_s, self.disengage_s, self.ompl_calls - calls0,
                              self.motion_cache_hits - hits0, time.perf_counter() - t0, replan)
        raise NoPathError(f"no path from {start} to {goal} with feasible motions after {self.max_replans} replans")

    def step_motion(self, step: StepPlan, q_from: np.ndarray | None, *, seed: int = 0) -> StepMotion:
        """The timed motion of ``step`` starting from the engaged pose ``q_from`` (None: foot already free)."""
        anchor = Dock(step.anchor, 0)
        R, origin = anchor.rotation(), np.asarray(step.anchor.cell)
        rel_s = to_relative_dock(Dock(step.source, 0), anchor) if step.source is not None else None
        key = (step.base_foot, step.carrying, rel_s, to_relative_dock(Dock(step.target, 0), anchor),
               None if q_from is None else tuple(np.round(q_from, 6)), step.q_above, step.q_engaged)
        occupied = self.facestar.graph.occupied
        entries = self._motions.setdefault(key, [])
        nows = []                                              # each entry's region as it is now
        for offsets, occupancy, trajectory, _ in entries:
            nows.append(occupied(origin + offsets @ R.T))
            if np.array_equal(nows[-1], occupancy):
                self.motion_cache_hits += 1
                return StepMotion(step, trajectory, self._peak_torque(step, trajectory), False)
        checker = self.checker.stance_checker(step)
        tried = set()
        for (offsets, then, trajectory, waypoints), now in zip(entries, nows):   # blocks near it changed:
            if id(trajectory) in tried:                                       # is it still clear?
                continue
            tried.add(id(trajectory))
            filled = origin + offsets[now & ~then] @ R.T       # only these can be in its way now
            if self._clear(checker, waypoints, near=filled):
                self.motion_cache_hits += 1
                entries.append((offsets, now, trajectory, waypoints))
                return StepMotion(step, trajectory, self._peak_torque(step, trajectory), False)
        lift = [self._straight(step, step.source, q_from, lifting=True)] \
            if q_from is not None and step.q_disengaged is not None else []
        above = np.asarray(step.q_above)
        start = lift[-1][-1] if lift else above
        drop = self._straight(step, step.target, above, lifting=False)
        line = [] if np.allclose(start, above) else [np.stack([start, above])]
        waypoints = _joined([*lift, *line, drop])
        if not self._clear(checker, waypoints):
            if not line:
                self._collides(step, checker, waypoints)        # the lift or the approach
            coarse = dataclasses.replace(self.motion, resolution=max(self.motion.search_resolution,
                                                                     self.motion.resolution))
            limits = np.asarray(self.geometry.joint_limits)
            for config in dict.fromkeys([coarse, self.motion]):   # OMPL, coarse first, fine if that collides
                self.ompl_calls += 1
                path = plan_joint_path(checker.is_free, start, above, limits, config=config, seed=seed)
                waypoints = _joined([*lift, path.waypoints, drop])
                if self._clear(checker, waypoints):
                    break
            else:
                self._collides(step, checker, waypoints)
        trajectory = time_parameterize(waypoints, self.limits)
        offsets = self._region(step, waypoints)
        entries.append((offsets, occupied(origin + offsets @ R.T), trajectory, waypoints))
        return StepMotion(step, trajectory, self._peak_torque(step, trajectory), True)

    # ---- pieces --------------------------------------------------------------------------------
    def _straight(self, step: StepPlan, face: Face, q_start: np.ndarray, *, lifting: bool) -> np.ndarray:
        """Joint waypoints moving the swinging foot along ``face``'s normal: off it or onto it."""
        from ..kinematics import solve_ik_docks

        stand = self.checker.standoff
        ramp = np.linspace(0.0, stand, LIFT_SAMPLES + 1)
        heights = ramp[1:] if lifting else ramp[::-1][1:]
        anchor = Dock(step.anchor, 0)
        q = np.asarray(q_start, dtype=float)
        out = [q]
        for h in heights:
            res = solve_ik_docks(self.geometry, anchor, [Dock(face, 0)], base_foot=step.base_foot,
                                 carrying=step.carrying, standoff=float(h))[0]
            if not res.reachable:
                raise NoPathError(f"step {step.anchor} -> {step.target}: no IK {h * 1000:.0f} mm off {face}")
            q = res.nearest(q).array
            out.append(q)
        return np.array(out)

    def _clear(self, checker, waypoints: np.ndarray, near: np.ndarray | None = None) -> bool:
        """Every point of the dense path, but the engaged ends, is collision free (``near``: see
        `CollisionChecker.all_free`)."""
        dense = densify(waypoints, self.motion.resolution)
        return len(dense) <= 2 or checker.all_free(dense[1:-1], near=near)

    def _collides(self, step: StepPlan, checker, waypoints: np.ndarray) -> None:
        """Raise `NoPathError` naming the first colliding point of a path `_clear` refused."""
        dense = densify(waypoints, self.motion.resolution)
        k = int(np.argmin(checker.is_free_many(dense[1:-1]))) + 1
        raise NoPathError(f"step {step.anchor} -> {step.target}: motion collides at {np.round(dense[k], 3).tolist()}")

    def _region(self, step: StepPlan, waypoints: np.ndarray) -> np.ndarray:
        dense = densify(waypoints, self.motion.resolution)
        return self.checker.region(dense, step.base_foot, step.carrying)

    def _peak_torque(self, step: StepPlan, trajectory: JointTrajectory) -> tuple[float, ...]:
        """Peak |joint torque| (N m) along ``trajectory``, by RNEA on the model docked as ``step``'s
        anchor is (gravity along its face); kept per trajectory and model, as motions are reused."""
        key = (step.anchor.direction, step.base_foot, step.carrying)
        known = self._peaks.get((key, id(trajectory)))
        if known is None:
            known = self._peaks[key, id(trajectory)] = (trajectory, self._rnea_peak(key, trajectory))
        return known[1]

    def _rnea_peak(self, key, trajectory: JointTrajectory) -> tuple[float, ...]:
        _, base_foot, carrying = key
        if key not in self._models:
            base = Stance(Dock(Face((0, 0, 0), key[0]), 0), base_foot, carrying)
            self._models[key] = build_pinocchio_model(self.geometry, self.masses,
                                                      base_pose=base.base_sole(self.geometry.block_side),
                                                      base_foot=base_foot, carrying=carrying)
        robot = self._models[key]
        t, q, qd = trajectory.t, trajectory.q, trajectory.qd
        if len(t) < 2:
            return tuple(np.abs(robot.gravity_torque(q[0])).tolist())
        qdd = np.gradient(qd, t, axis=0)
        tau = robot.rnea_many(q, qd, qdd)
        return tuple(np.abs(tau).max(axis=0).tolist())


def _joined(pieces: list[np.ndarray]) -> np.ndarray:
    """Consecutive joint polylines as one (each starts where the one before ends)."""
    return np.concatenate([pieces[0]] + [p[1:] for p in pieces[1:]])

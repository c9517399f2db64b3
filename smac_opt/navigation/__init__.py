"""Navigation (paper §IV-B): the face graph, Face* footsteps checked at three
checkpoints, OMPL joint motions for each step, and their minimum-time timing (a QP)."""

from .facegraph import FaceGraph
from .facestar import FacePath, FaceStar, face_distance
from .motion import PLANNERS, JointPath, MotionConfig, plan_joint_path
from .navigator import Navigation, Navigator, StepMotion
from .steps import StepChecker, StepPlan
from .timing import JointTrajectory, TimingLimits, time_parameterize

__all__ = [
    "FaceGraph", "FacePath", "FaceStar", "face_distance", "PLANNERS", "JointPath", "MotionConfig",
    "plan_joint_path", "Navigation", "Navigator", "StepMotion", "StepChecker", "StepPlan",
    "JointTrajectory", "TimingLimits", "time_parameterize",
]

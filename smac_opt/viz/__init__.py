"""Figures (matplotlib): structures, robots, plans, navigations, simulation runs."""

from .figures import save_figure
from .navigation import plot_navigation
from .plan import plot_plan
from .robot import plot_robot
from .sim import plot_run
from .structure import plot_structure
from .study import plot_behaviours, plot_scalability, plot_speedup

__all__ = ["plot_navigation", "plot_plan", "plot_robot", "plot_run", "plot_structure", "save_figure",
           "plot_behaviours", "plot_scalability", "plot_speedup"]

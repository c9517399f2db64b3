"""Pictures of a scalability study or sweep (paper §V): makespan against robots with the least-squares
fit (the paper's quadratic from 3 robot counts on), each robot's time per behaviour, stacked, for
every run (the paper's behaviour figure), and the speed-up against the ideal, one panel per feed
configuration (issue 13). A run that did not complete is marked the same way in every figure."""

from __future__ import annotations

import textwrap
from collections.abc import Mapping, Sequence

import numpy as np

from ..sim.study import fit_description
from .sim import BEHAVIOUR_COLOURS, stack_behaviours

_HOUR = 3600.0


def _feeds(study) -> str:
    return getattr(study, "feeds", "corner")


def _label(study, with_feeds: bool = False) -> str:
    """``structure (N blocks)``, and the feed configuration when asked or not the default corner."""
    return f"{study.structure} ({study.blocks} blocks)" + (
        f", feeds {_feeds(study)}" if with_feeds or _feeds(study) != "corner" else "")


FEED_MARKERS = ("o", "s", "^", "D", "v", "P", "X", "*")
FEED_LINESTYLES = ("-", "--", ":", "-.")
"""Feed configurations are told apart by marker and line style (colours are structures'), so two
configurations whose lines lie on top of each other still show both."""
FAILED_STYLE = {"marker": "x", "color": "red", "ms": 9, "mew": 1.6, "linestyle": "none"}
FAILED_LABEL = "did not complete"
"""How every figure marks a run that did not complete: a red cross at the time it stopped, on the
robots axis (0) when it was refused at plan time and never started."""


def _styles(studies) -> tuple[dict[str, str], dict[str, tuple[str, str]]]:
    """Colour per structure, (marker, line style) per feed configuration, in order of appearance."""
    structures = list(dict.fromkeys(st.structure for st in studies))
    feeds = list(dict.fromkeys(_feeds(st) for st in studies))
    return ({name: f"C{k % 10}" for k, name in enumerate(structures)},
            {f: (FEED_MARKERS[k % len(FEED_MARKERS)], FEED_LINESTYLES[k % len(FEED_LINESTYLES)])
             for k, f in enumerate(feeds)})


def plot_scalability(studies, *, reference: Mapping[int, float] | None = None,
                     reference_label: str = "SMAC authors' simulator, pyramid (ticks)", title: str | None = None):
    """Makespan (h) against robot count for one `StudyResult` or several: a colour per structure, a
    marker and line style per feed configuration (`FEED_MARKERS`, `FEED_LINESTYLES`). Every completed
    run is a filled marker, the mean per count a ring around them, and the line the least-squares fit
    (`StudyResult.fit`: the paper's quadratic with 3 or more robot counts, else linear or constant;
    the title says which, and so does the legend when it is not the quadratic). Runs that did not
    complete are red crosses (`FAILED_STYLE`). ``reference`` (robots -> steps) is drawn on a second
    axis, e.g. `SMAC_PYRAMID_STEPS`. The legend sits below the axes, off the data. Returns the Figure."""
    import matplotlib.pyplot as plt
    from matplotlib.ticker import MaxNLocator
    from matplotlib.transforms import ScaledTranslation

    studies = [studies] if not isinstance(studies, Sequence) else list(studies)
    several_feeds = len({_feeds(st) for st in studies}) > 1
    colours, styles = _styles(studies)
    fig, ax = plt.subplots(figsize=(7, 4.6 + 0.19 * (2 * len(studies) + 2)), layout="constrained")
    failed_label = FAILED_LABEL
    for study in studies:
        colour, (marker, linestyle) = colours[study.structure], styles[_feeds(study)]
        done = [r for r in study.runs if r.success]
        ax.plot([r.robots for r in done], [r.makespan_s / _HOUR for r in done], marker, color=colour, alpha=0.5,
                label=_label(study, several_feeds) + ("" if done else ": no run completed"))
        counts = [n for n in study.robot_counts if study.makespan_s(n).size]
        ax.plot(counts, [study.makespan_s(n).mean() / _HOUR for n in counts], marker, color=colour, mfc="none",
                ms=11)
        fit = study.fit
        if fit is not None and counts:
            x = np.linspace(min(counts), max(counts), 200)
            kind = "" if fit.kind == "quadratic" else f"{fit.kind} "   # the title says when all are quadratic
            ax.plot(x, fit(x) / _HOUR, linestyle=linestyle, color=colour, lw=1.2,
                    label=f"{kind}fit: {fit.formula(_HOUR)} h")
        for r in (r for r in study.runs if not r.success):
            stopped = r.makespan_s / _HOUR if np.isfinite(r.makespan_s) else 0.0   # refused: on the axis
            ax.plot([r.robots], [stopped], clip_on=False, zorder=5, label=failed_label, **FAILED_STYLE)
            failed_label = None
    counts = sorted({n for st in studies for n in st.robot_counts} | set(reference or ()))
    if counts:   # the robot counts asked for (and the reference's), even when nothing completed
        ax.set_xlim(counts[0] - 0.3, counts[-1] + 0.3)
    ax.set_xlabel("robots")
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    ax.set_ylabel("makespan (simulated h)")
    ax.set_ylim(bottom=0)
    ax.grid(alpha=0.3)
    handles, labels = ax.get_legend_handles_labels()
    if reference:
        twin = ax.twinx()
        xs = sorted(reference)
        handles += twin.plot(xs, [reference[n] for n in xs], "D--", color="0.35", ms=5, lw=0.8)
        labels.append(reference_label)
        twin.set_ylabel("SMAC authors' simulator steps (ticks)")
        twin.set_ylim(bottom=0)
    below = ax.transAxes + ScaledTranslation(0, -0.62, fig.dpi_scale_trans)   # under the tick labels and x label
    ax.legend(handles, labels, fontsize=8, loc="upper center", bbox_to_anchor=(0.5, 0), bbox_transform=below,
              ncols=2 if len(labels) > 3 else 1)
    described = fit_description(st.fit for st in studies)
    ax.set_title(title or f"makespan against robots, {described}", fontsize=10 if title or len(described) < 50 else 8)
    return fig


def plot_behaviours(study, *, seeds: Sequence[int] | None = None, title: str | None = None):
    """Stacked simulated hours per behaviour for every robot of every run (of ``seeds``, default all),
    runs side by side with a gap, like the paper's behaviour-time figure. Several studies (a
    sequence): one panel each, one above the other. Returns the Figure."""
    import matplotlib.pyplot as plt

    studies = list(study) if isinstance(study, Sequence) else [study]
    picked = [[r for r in st.runs if seeds is None or r.seed in seeds] for st in studies]
    width = max(6.0, max(0.28 * sum(len(r.per_robot) + 1 for r in runs) for runs in picked))
    fig, axes = plt.subplots(len(studies), 1, figsize=(min(width, 22.0), 4.5 * len(studies)), squeeze=False)
    several_feeds = len({_feeds(st) for st in studies}) > 1
    for ax, st, runs in zip(axes[:, 0], studies, picked):
        _behaviour_panel(ax, st, runs)
        with_feeds = several_feeds or _feeds(st) != "corner"
        ax.set_title(title if title and len(studies) == 1 else
                     f"{st.structure}{', feeds ' + _feeds(st) if with_feeds else ''}: time per behaviour per robot")
    if title and len(studies) > 1:
        fig.suptitle(title)
    fig.tight_layout()
    return fig


def _behaviour_panel(ax, study, runs) -> None:
    x, ticks, groups, top = 0.0, [], [], 0.0
    refused = [r for r in runs if not r.per_robot]  # refused at plan time: no robot ever moved
    if refused and len(refused) == len(runs):
        reason = textwrap.fill(f"no run was planned: {refused[0].failure or 'refused'}", 80, max_lines=4)
        ax.text(0.5, 0.5, reason, transform=ax.transAxes, ha="center", va="center", fontsize=8, color="red")
        ax.set_xticks([])
    for run in (r for r in runs if r.per_robot):
        xs = x + np.arange(len(run.per_robot))
        bottom = stack_behaviours(ax, xs, run.per_robot, width=0.85, legend=not ticks)  # label the first bars
        top = max(top, float(bottom.max(initial=0.0)))
        ticks += [(xi, f"R{r.id}") for xi, r in zip(xs, run.per_robot)]
        mark = "" if run.success else " (failed)"
        groups.append((xs.mean(), f"{run.robots} robot{'s' * (run.robots > 1)}"
                       + (f", seed {run.seed}" if len({r.seed for r in runs}) > 1 else "") + mark))
        x = xs[-1] + 2.0
    ax.set_xticks([t for t, _ in ticks], [label for _, label in ticks],
                  fontsize=7 if len(ticks) < 20 else 5, rotation=0 if len(ticks) < 20 else 90)
    for centre, label in groups:
        ax.annotate(label, (centre, 0), xytext=(0, -24), textcoords="offset points", xycoords=("data", "axes fraction"),
                    ha="center", va="top", fontsize=8)
    ax.set_ylabel("time (simulated h)")
    ax.set_ylim(0, 1.15 * top or 1.0)  # headroom for the legend
    if groups and ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=8, ncols=len(BEHAVIOUR_COLOURS), loc="upper right")


def plot_speedup(studies, *, baseline: int | None = None, title: str | None = None):
    """Speed-up against the ideal, one panel per feed configuration: for each structure (one colour
    each), the mean makespan of the completed runs with ``baseline`` robots (default: the fewest that
    completed) over the mean with n robots, and the ideal n / baseline (grey dashed, one line per
    baseline). A robot count without a completed run is a red cross on the robots axis (`FAILED_STYLE`);
    a structure with none says so in the legend. ``studies``: one `StudyResult` or several (e.g.
    `SweepResult.studies`). Returns the Figure."""
    import matplotlib.pyplot as plt
    from matplotlib.ticker import MaxNLocator

    studies = [studies] if not isinstance(studies, Sequence) else list(studies)
    feeds = list(dict.fromkeys(_feeds(st) for st in studies))
    colours, _ = _styles(studies)
    fig, axes = plt.subplots(1, max(1, len(feeds)), figsize=(4.8 * max(1, len(feeds)) + 0.6, 4.3),
                             squeeze=False, sharey=True)
    for ax, feed in zip(axes[0], feeds):
        top, notes, ideals, failed = 1.0, [], {}, False
        panel = [st for st in studies if _feeds(st) == feed]
        for st in panel:
            colour = colours[st.structure]
            counts = [n for n in st.robot_counts if st.makespan_s(n).size]
            missing = [n for n in st.robot_counts if n not in counts]
            if missing:
                ax.plot(missing, [0.0] * len(missing), clip_on=False, zorder=5, **FAILED_STYLE)
                failed = True
            if not counts:
                ax.plot([], [], "o-", color=colour, label=f"{st.structure} ({st.blocks} blocks): no run completed")
                continue
            base = baseline if baseline in counts else counts[0]
            t0 = st.makespan_s(base).mean()
            xs = np.array(counts, dtype=float)
            ys = np.array([t0 / st.makespan_s(n).mean() for n in counts])
            ax.plot(xs, ys, "o-", color=colour, label=f"{st.structure} ({st.blocks} blocks), over {base}")
            notes += [(x, y, colour) for x, y in zip(xs, ys) if x != base]   # the baseline is 1 by definition
            ideals.setdefault(base, set()).update(st.robot_counts)
            top = max(top, float(ys.max()), max(st.robot_counts) / base)
        for k, (base, counts) in enumerate(sorted(ideals.items())):
            xs = np.array(sorted(n for n in counts if n >= base), dtype=float)
            ax.plot(xs, xs / base, "--", color="0.45", lw=0.9, zorder=1,
                    label="ideal: n / baseline robots" if k == 0 else None)
        if failed:
            ax.plot([], [], label=FAILED_LABEL, **FAILED_STYLE)
        ax.set_ylim(0, 1.12 * top)
        _annotate_apart(ax, notes, gap=0.06 * 1.12 * top)
        ax.set_title(f"feeds {feed}", fontsize=10)
        ax.set_xlabel("robots")
        counts = sorted({n for st in panel for n in st.robot_counts})
        if counts:
            ax.set_xlim(counts[0] - 0.3, counts[-1] + 0.5)
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="best")
    axes[0][0].set_ylabel("speed-up (makespan over baseline's)")
    fig.suptitle(title or "speed-up against ideal, per feed configuration")
    fig.tight_layout()
    return fig


def _annotate_apart(ax, notes, gap: float) -> None:
    """Write each (x, y, colour) value beside its point, nudged up or down so that no two labels at
    the same robot count are closer than ``gap`` (data units): none hides another."""
    by_x: dict[float, list] = {}
    for x, y, colour in notes:
        by_x.setdefault(float(x), []).append((float(y), colour))
    from matplotlib.transforms import offset_copy

    beside = offset_copy(ax.transData, fig=ax.figure, x=5, y=0, units="points")
    for x, points in by_x.items():
        points.sort()
        placed: list[float] = []
        for y, colour in points:
            at = y if not placed else max(y, placed[-1] + gap)
            placed.append(at)
            ax.annotate(f"{y:.2f}", (x, y), xytext=(x, at), textcoords=beside, fontsize=7, color=colour,
                        ha="left", va="center", xycoords="data",
                        bbox={"boxstyle": "square,pad=0.05", "fc": "white", "ec": "none", "alpha": 0.8})
